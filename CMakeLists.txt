cmake_minimum_required(VERSION 3.22)
project(nsfg VERSION 0.1.0 LANGUAGES CXX)

option(NSFG_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NSFG_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(NSFG_WERROR "Treat compiler warnings as errors" OFF)
# Hardening builds (README "Sanitizers and fuzzing"): ASan + UBSan on every
# target, and the libFuzzer targets of tests/fuzz (clang only; implies the
# sanitizers, and adds -fsanitize=fuzzer-no-link coverage to the code the
# fuzzers run: nsfg_fuzz_coverage below).
option(NSFG_SANITIZE "Build everything with ASan + UBSan (-fno-sanitize-recover=all)" OFF)
option(NSFG_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang; implies NSFG_SANITIZE)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NSFG_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "NSFG_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(NSFG_SANITIZE ON)
endif()
# libFuzzer's coverage (edge counters and a callback on every comparison,
# -fsanitize=fuzzer-no-link) only where it guides the fuzzers: the readers'
# libraries and the fuzz targets. Not the solvers, the metrics, the nsfg
# program or the test programs: there it only slowed the sanitizer tests
# (their numeric loops call the comparison hook on every branch).
function(nsfg_fuzz_coverage target)
  if(NSFG_BUILD_FUZZERS)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()
if(NSFG_SANITIZE)
  # Applied to every target (libraries, tests, the nsfg program), so a
  # sanitized test also runs a sanitized `nsfg`. Any report aborts the
  # process (no recovery), so a test that trips one fails.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
  add_compile_definitions(NSFG_SANITIZE=1)
endif()

# The sanitized build compiles the nsfg program's command-line files (option
# parsing and output; the work is in the libraries) without optimisation: a
# clang -O1 ASan compile of cli_solve.cc takes 20 s, at -O0 11 s. Not the
# test programs or fuzz targets: their own code evaluates factors and
# metrics through header templates, and at -O0 some sanitized tests ran
# 5-25x longer (LinearGaussian.ExactMatchesBruteForceIntegrationIn2DAnd4D
# 12.6 s -> 329 s) and the fg fuzzer made a third of the executions.
# Release builds are unaffected.
function(nsfg_driver target)
  if(NSFG_SANITIZE)
    target_compile_options(${target} PRIVATE -O0)
  endif()
endfunction()

# Precompiled headers (compile time, issue 12: CI builds the project twice,
# in Release and sanitized). The third-party headers nearly every file
# includes are parsed once per target instead of once per file: in a
# sanitized build, clang spent 42 % of its time in the front end, most of it
# in Eigen/Core (1.3 s a file), nlohmann/json.hpp (1.2 s), Ceres's Jet and
# the standard library; CLI11 costs 2-7 s in each file of the nsfg program.
# Targets of one or two files (fuzz targets, the replay) do without.
option(NSFG_PCH "Precompile the common third-party headers once per target" ON)
set(NSFG_PCH_COMMON <algorithm> <cmath> <cstdint> <filesystem> <functional> <limits> <map>
    <memory> <sstream> <stdexcept> <string> <unordered_map> <utility> <vector>
    <Eigen/Core> <nlohmann/json.hpp> <ceres/jet.h>)
function(nsfg_pch target)
  if(NSFG_PCH)
    target_precompile_headers(${target} PRIVATE ${NSFG_PCH_COMMON} ${ARGN})
  endif()
endfunction()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)

# Warnings are set per target through this helper.
function(nsfg_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                         -Wno-sign-compare)
  if(NSFG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Build facts recorded in every result's context block.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE NSFG_GIT_COMMIT
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT NSFG_GIT_COMMIT)
  set(NSFG_GIT_COMMIT "unknown")
endif()
configure_file(problems/build_info.h.in
               ${CMAKE_BINARY_DIR}/generated/nsfg/build_info.h @ONLY)

add_subdirectory(problems)
add_subdirectory(solvers)
add_subdirectory(metrics)
add_subdirectory(results)
add_subdirectory(bench)

if(NSFG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
