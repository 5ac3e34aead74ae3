# nsfg::metrics — pure metric functions (RMSE, distribution distances).
add_library(nsfg_metrics INTERFACE)
add_library(nsfg::metrics ALIAS nsfg_metrics)
target_link_libraries(nsfg_metrics INTERFACE nsfg::problems)
