# nsfg::bench — the `nsfg` command line and the micro-benchmarks.
add_executable(nsfg nsfg_main.cc cli_info.cc cli_generate.cc cli_solve.cc
                    cli_eval.cc cli_evidence.cc estimate_io.cc
                    cli_table.cc cli_plot.cc plots.cc cli_reference.cc
                    cli_report.cc)
target_include_directories(nsfg PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg PRIVATE nsfg::problems nsfg::solvers nsfg::metrics
                                   nsfg::results CLI11::CLI11)
nsfg_warnings(nsfg)

# nsfg::bench — suites, the bench runner and the solve-output writer (also
# linked by the tests).
add_library(nsfg_bench suite.cc builtin_suites.cc bench_runner.cc solve_output.cc reference.cc reference_store.cc
                       sample_metrics.cc)
add_library(nsfg::bench ALIAS nsfg_bench)
target_include_directories(nsfg_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg_bench PUBLIC nsfg::problems nsfg::solvers nsfg::metrics nsfg::results)
nsfg_warnings(nsfg_bench)
target_sources(nsfg PRIVATE cli_bench.cc)
target_link_libraries(nsfg PRIVATE nsfg::bench)

if(NSFG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(nsfg_micro_benchmarks
    micro/factor_benchmark.cc
    micro/nested_sampler_benchmark.cc
  )
  target_link_libraries(nsfg_micro_benchmarks PRIVATE nsfg::problems nsfg::solvers
                                                    benchmark::benchmark_main)
endif()
