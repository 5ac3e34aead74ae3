# nsfg::problems — the factor-graph model, files and problem generators.
add_library(nsfg_problems
  math.cc
  pose2.cc
  values.cc
  sample_set.cc
  factors.cc
  factor_graph.cc
  steps.cc
  fg_io.cc
  g2o_io.cc
  generators.cc
  linear_gaussian.cc
  plaza1.cc
  sha256.cc
)
add_library(nsfg::problems ALIAS nsfg_problems)
target_include_directories(nsfg_problems PUBLIC ${PROJECT_SOURCE_DIR}
                                                ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(nsfg_problems PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
# Header-only use of ceres/jet.h (forward-mode AD of the factors): include
# paths only, no Ceres library link.
target_include_directories(nsfg_problems SYSTEM PUBLIC
                           $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_features(nsfg_problems PUBLIC cxx_std_20)
nsfg_warnings(nsfg_problems)
