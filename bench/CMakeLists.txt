# nsfg::bench — the `nsfg` command line and the micro-benchmarks.
add_executable(nsfg nsfg_main.cc cli_info.cc cli_generate.cc cli_solve.cc solve_output.cc
                    cli_eval.cc estimate_io.cc
                    cli_table.cc cli_plot.cc plots.cc)
target_include_directories(nsfg PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg PRIVATE nsfg::problems nsfg::solvers nsfg::metrics
                                   nsfg::results CLI11::CLI11)
nsfg_warnings(nsfg)

if(NSFG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(nsfg_micro_benchmarks
    micro/factor_benchmark.cc
    micro/nested_sampler_benchmark.cc
  )
  target_link_libraries(nsfg_micro_benchmarks PRIVATE nsfg::problems nsfg::solvers
                                                    benchmark::benchmark_main)
endif()
