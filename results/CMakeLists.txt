# nsfg::results — record schema, context block, .npy/.csv output, tables.
add_library(nsfg_results
  context.cc
  npy.cc
  table.cc
  report.cc
  record.cc
)
add_library(nsfg::results ALIAS nsfg_results)
target_include_directories(nsfg_results PUBLIC ${PROJECT_SOURCE_DIR}
                                               ${CMAKE_BINARY_DIR}/generated)
# Only the core (errors, the build facts): results never see a factor graph.
target_link_libraries(nsfg_results PUBLIC nsfg::core nlohmann_json::nlohmann_json)
target_compile_features(nsfg_results PUBLIC cxx_std_20)
nsfg_warnings(nsfg_results)
nsfg_pch(nsfg_results)
nsfg_fuzz_coverage(nsfg_results)
