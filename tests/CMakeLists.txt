# One test executable per library folder (cf. Ceres' ceres_test()).
# Tests that need ../shared/data find it through NSFG_SHARED_DATA.
set(NSFG_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the authors' data sets (tests that need it skip without it)")

function(nsfg_test name)
  cmake_parse_arguments(ARG "" "PREFIX" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    NSFG_SHARED_DATA="${NSFG_SHARED_DATA}"
    NSFG_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    NSFG_BINARY="$<TARGET_FILE:nsfg>")
  nsfg_warnings(${name})
  nsfg_pch(${name} <gtest/gtest.h> <gmock/gmock.h>)
  # Labelled by program, so that a build holding only some of them (the
  # sanitizer subset, tests/harden.sh) can select what it built.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${ARG_PREFIX}"
                       PROPERTIES LABELS ${name})
endfunction()

# With tests/harden.sh in the same run (bench/quickstart.sh test with
# NSFG_HARDEN=1), the Release build leaves out the tests that the sanitized
# build runs in full: problems_test, results_test and five solvers test files
# (NSFG_SANITIZED_SOLVERS_TESTS). Nothing is dropped: metrics_test and the
# eval tests stay, because harden skips their C2ST-heavy tests.
option(NSFG_SKIP_SANITIZED_TESTS
       "Leave out the tests that tests/harden.sh runs under the sanitizers" OFF)
set(NSFG_SANITIZED_SOLVERS_TESTS
    solvers/tree_split_test.cc
    solvers/solve_cli_test.cc
    solvers/mcmc_diagnostics_test.cc
    solvers/ns_runs_test.cc
    solvers/solve_memory_test.cc)
set(solvers_release_only)  # added to solvers_test below
if(NOT NSFG_SKIP_SANITIZED_TESTS)
  set(solvers_release_only ${NSFG_SANITIZED_SOLVERS_TESTS})
  nsfg_test(problems_test
    SOURCES
      problems/pose2_test.cc
      problems/factors_test.cc
      problems/sampling_rule_test.cc
      problems/fg_io_test.cc
      problems/malformed_test.cc
      problems/g2o_io_test.cc
      problems/steps_test.cc
      problems/shared_data_test.cc
      problems/generators_test.cc
      problems/cli_test.cc
      problems/gradient_test.cc
      problems/analytic_gradient_test.cc
      problems/sha256_test.cc
      problems/linear_gaussian_test.cc
      problems/numeric_safety_test.cc
      problems/problem_file_test.cc
      problems/factor_class_test.cc
    LIBS nsfg::problems)
  add_dependencies(problems_test nsfg)  # its CLI tests run the nsfg program
endif()

nsfg_test(solvers_test
  SOURCES
    solvers/nested_sampler_test.cc
    solvers/work_per_point_test.cc
    solvers/hybrid_prior_test.cc
    solvers/nsfg_test.cc
    solvers/eval_cli_test.cc
    solvers/eval_tum_test.cc
    solvers/map_laplace_test.cc
    solvers/smc_test.cc
    solvers/nuts_test.cc
    solvers/bridge_sampling_test.cc
    solvers/closed_form_test.cc
    solvers/registry_test.cc
    ${solvers_release_only}
    solvers/factor_cost_test.cc
  # Ceres for the factor-cost adapter's ceres::CostFunction.
  LIBS nsfg::solvers nsfg::results nsfg::metrics Ceres::ceres)

# The sanitizer build (NSFG_SANITIZE, tests/harden.sh) runs the solvers only
# on small problems: this program holds the solvers tests of that subset
# (the spanning-tree split, merged runs, MCMC diagnostics and the nsfg
# solve / eval command line on 3-8 dimensional graphs), so CI compiles 6
# test files instead of 14 under the sanitizers. Its tests are named
# small.<Suite>.<Test>.
if(NSFG_SANITIZE)
  nsfg_test(solvers_small_test
    SOURCES
      ${NSFG_SANITIZED_SOLVERS_TESTS}
      solvers/eval_cli_test.cc
      solvers/eval_tum_test.cc
    LIBS nsfg::solvers nsfg::results nsfg::metrics
    PREFIX small.)
  add_dependencies(solvers_small_test nsfg)
endif()

# The CLI tests run the nsfg program.
add_dependencies(solvers_test nsfg)

nsfg_test(metrics_test
  SOURCES
    metrics/rmse_test.cc
    metrics/distances_test.cc
    metrics/gaussian_test.cc
    metrics/c2st_test.cc
    metrics/stein_test.cc
    metrics/association_test.cc
  LIBS nsfg::metrics)

# Tables and plots of suite directories (`nsfg table`, `nsfg plot`).
if(NOT NSFG_SKIP_SANITIZED_TESTS)
  nsfg_test(results_test
    SOURCES
      results/table_test.cc
      results/report_test.cc
    LIBS nsfg::results)
endif()

# nsfg bench (suites library, the runner end to end), nsfg table, nsfg
# plot and nsfg report (in headless Chromium when installed) through the
# nsfg program.
find_package(ZLIB REQUIRED)  # tests/common/png.h decodes the rendered plots
nsfg_test(bench_test
  SOURCES
    bench/suite_test.cc
    bench/bench_cli_test.cc
    bench/table_cli_test.cc
    bench/plot_cli_test.cc
    bench/report_cli_test.cc
    bench/reference_test.cc
    bench/suite_names_test.cc
    bench/bench_faults_test.cc
    bench/external_solver_test.cc
  LIBS nsfg::bench ZLIB::ZLIB)
target_compile_definitions(bench_test PRIVATE NSFG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_test nsfg)

# The Slurm job-array test: a real single-node Slurm on localhost (skipped,
# exit 77, without root or Slurm).
add_test(NAME slurm_array_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/slurm/slurm_array_test.sh $<TARGET_FILE:nsfg>
                 ${PROJECT_SOURCE_DIR}/bench/slurm/nsfg_bench_array.sbatch)
set_tests_properties(slurm_array_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)

# Fuzz targets (libFuzzer, NSFG_BUILD_FUZZERS) and, in every build, the
# replay of their committed regression inputs and seeds (tests/fuzz).
add_subdirectory(fuzz)
