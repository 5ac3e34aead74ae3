# nsfg::core — what every library depends on: errors and always-on checks
# (core.h), math and angles (math.h), random numbers (random.h), text
# parsing and number formatting (internal/text_parse.h, internal/format.h),
# typed JSON fields (json_fields.h), SHA-256 (sha256.h) and the build facts
# (the generated nsfg/build_info.h). The headers stay in problems/ so that
# their include paths are the same for every library.
add_library(nsfg_core
  math.cc
  json_fields.cc
  sha256.cc
)
add_library(nsfg::core ALIAS nsfg_core)
target_include_directories(nsfg_core PUBLIC ${PROJECT_SOURCE_DIR}
                                            ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(nsfg_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(nsfg_core PUBLIC cxx_std_20)
nsfg_warnings(nsfg_core)
nsfg_fuzz_coverage(nsfg_core)

# nsfg::problems — the factor-graph model, files and problem generators.
add_library(nsfg_problems
  pose2.cc
  values.cc
  sample_set.cc
  factor.cc
  gaussian_noise.cc
  # --- factor classes: one family per header (problems/factors.h) ---
  factors/factor_class.cc
  factors/priors.cc
  factors/between.cc
  factors/range.cc
  factors/sensor_network.cc
  factors/bearing.cc
  factors/mixtures.cc
  # --- end factor classes ---
  factor_graph.cc
  steps.cc
  fg_io.cc
  g2o_io.cc
  generators.cc
  linear_gaussian.cc
  plaza1.cc
  problem_file.cc
)
add_library(nsfg::problems ALIAS nsfg_problems)
target_include_directories(nsfg_problems PUBLIC ${PROJECT_SOURCE_DIR}
                                                ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(nsfg_problems PUBLIC nsfg::core Eigen3::Eigen nlohmann_json::nlohmann_json)
# Header-only use of ceres/jet.h (forward-mode AD of the factors' gradients
# and MAP costs, problems/factors/factor_impl.h): include paths only, no Ceres
# library link (docs/ARCHITECTURE.md, "The factor seam").
target_include_directories(nsfg_problems SYSTEM PUBLIC
                           $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_features(nsfg_problems PUBLIC cxx_std_20)
nsfg_warnings(nsfg_problems)
nsfg_pch(nsfg_problems)
nsfg_fuzz_coverage(nsfg_problems)
