# nsfg::metrics — pure metric functions (RMSE, distribution distances,
# Gaussian consistency). Depends on nsfg::problems only, never on solvers.
add_library(nsfg_metrics
  rmse.cc
  distances.cc
  gaussian.cc
  c2st.cc
  stein.cc
  association.cc
  insertion_index.cc
)
add_library(nsfg::metrics ALIAS nsfg_metrics)
target_link_libraries(nsfg_metrics PUBLIC nsfg::problems Eigen3::Eigen)
target_compile_features(nsfg_metrics PUBLIC cxx_std_20)
nsfg_warnings(nsfg_metrics)
nsfg_pch(nsfg_metrics)
