# nsfg::solvers — the Solver interface and every solver (nested sampling,
# NSFG, NS with uniform priors, map-laplace, smc, nuts). The only Ceres user.
add_library(nsfg_solvers
  # --- nested-sampling engine (unit hypercube) ---
  nested_sampler.cc
  internal/ellipsoid.cc
  internal/lrps.cc
  internal/worker_pool.cc
  internal/ziggurat.cc
  # --- end nested-sampling engine ---
  tree_split.cc
  types.cc
  solver.cc
  registry.cc
  nsfg_solver.cc
  map_laplace.cc
  smc.cc
  mcmc_diagnostics.cc
  ns_runs.cc
  nuts.cc
  bridge_sampling.cc
)
add_library(nsfg::solvers ALIAS nsfg_solvers)
target_include_directories(nsfg_solvers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg_solvers
  PUBLIC nsfg::problems Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  # metrics (which depends on problems only) for the insertion-index test
  # in the nested-sampling diagnostics of solver.cc.
  PRIVATE Ceres::ceres nsfg::metrics
  # CLI11 (header-only) for the registry entries' `nsfg solve` flags; the
  # public headers only forward-declare CLI::App.
  CLI11::CLI11)
target_compile_features(nsfg_solvers PUBLIC cxx_std_20)
nsfg_warnings(nsfg_solvers)
nsfg_pch(nsfg_solvers <CLI/CLI.hpp>)
# The suite reader checks solver names and options through the registry, so
# the suite and reference-store fuzzers get its coverage (the rest of the
# solvers does without: nsfg_fuzz_coverage in the top CMakeLists.txt).
if(NSFG_BUILD_FUZZERS)
  # (clang refuses a precompiled header built without the flag)
  set_source_files_properties(registry.cc PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link
                                                     SKIP_PRECOMPILE_HEADERS ON)
endif()
