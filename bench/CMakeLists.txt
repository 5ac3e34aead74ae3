# nsfg::estimate_io — the readers of estimates `nsfg eval` scores (sample
# CSV, .npy, the authors' .sample files, Gaussian JSON, TUM trajectories);
# also linked by the fuzz targets.
add_library(nsfg_estimate_io estimate_io.cc)
add_library(nsfg::estimate_io ALIAS nsfg_estimate_io)
target_include_directories(nsfg_estimate_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg_estimate_io PUBLIC nsfg::problems nsfg::results)
nsfg_warnings(nsfg_estimate_io)
nsfg_fuzz_coverage(nsfg_estimate_io)

# nsfg::bench — suites, the bench runner, references, the solve-output
# writer and the plots (also linked by the tests).
add_library(nsfg_bench suite.cc builtin_suites.cc bench_runner.cc solve_output.cc reference.cc
                       reference_store.cc sample_metrics.cc plots.cc external_solver.cc
                       problem_export.cc)
add_library(nsfg::bench ALIAS nsfg_bench)
target_include_directories(nsfg_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg_bench PUBLIC nsfg::problems nsfg::solvers nsfg::metrics nsfg::results
                                        nsfg::estimate_io)
nsfg_warnings(nsfg_bench)
nsfg_pch(nsfg_bench)
nsfg_fuzz_coverage(nsfg_bench)

# The `nsfg` program: bench/cli/ holds its only sources (nsfg_main.cc and
# one file per verb). Built here so that it stays at build/bench/nsfg.
add_executable(nsfg cli/nsfg_main.cc cli/cli_info.cc cli/cli_generate.cc cli/cli_solve.cc
                    cli/cli_eval.cc cli/cli_evidence.cc cli/cli_table.cc cli/cli_plot.cc
                    cli/cli_reference.cc cli/cli_report.cc cli/cli_bench.cc cli/cli_export.cc)
target_include_directories(nsfg PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg PRIVATE nsfg::bench nsfg::estimate_io CLI11::CLI11)
nsfg_warnings(nsfg)
nsfg_pch(nsfg <CLI/CLI.hpp>)
nsfg_driver(nsfg)

if(NSFG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(nsfg_micro_benchmarks
    micro/factor_benchmark.cc
    micro/nested_sampler_benchmark.cc
  )
  target_link_libraries(nsfg_micro_benchmarks PRIVATE nsfg::problems nsfg::solvers
                                                    benchmark::benchmark_main)
endif()
