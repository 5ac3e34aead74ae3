# Reader fuzz targets (issue 12; README "Sanitizers and fuzzing").
#
# Every target is one source file NAME_fuzz.cc (tests/fuzz/fuzz_target.h):
#  * with NSFG_BUILD_FUZZERS (clang): a libFuzzer program fuzz_NAME;
#  * always: part of nsfg_fuzz_replay, which the ctest tests
#    fuzz_replay.NAME run on the committed regression inputs
#    (regressions/NAME/: every finding of the fuzzers) and seeds
#    (seeds/NAME/), so plain Release ctest replays them too.
set(NSFG_FUZZ_TARGETS fg g2o toro tum csv npy gaussian_json g2o_estimate suite bench_records
    reference_store)
set(NSFG_FUZZ_TARGETS ${NSFG_FUZZ_TARGETS} PARENT_SCOPE)

# The estimate readers are their own library (nsfg::estimate_io, which the
# nsfg program links too).
add_library(nsfg_fuzz_support STATIC fuzz_support.cc)
target_include_directories(nsfg_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nsfg_fuzz_support PUBLIC nsfg::problems nsfg::results nsfg::estimate_io)
# The suite and reference-store readers live in nsfg::bench (and so pull in
# the solvers); the other targets need only problems and results.
set(NSFG_FUZZ_NEED_BENCH suite reference_store)
nsfg_warnings(nsfg_fuzz_support)
nsfg_fuzz_coverage(nsfg_fuzz_support)

set(sources)
foreach(t ${NSFG_FUZZ_TARGETS})
  list(APPEND sources ${t}_fuzz.cc)
endforeach()
add_executable(nsfg_fuzz_replay replay_main.cc ${sources})
target_link_libraries(nsfg_fuzz_replay PRIVATE nsfg_fuzz_support nsfg::bench)
nsfg_warnings(nsfg_fuzz_replay)
# One translation unit for all targets (they only define uniquely named
# statics): the replay costs one compile in the Release build of CI.
set_target_properties(nsfg_fuzz_replay PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)

foreach(t ${NSFG_FUZZ_TARGETS})
  set(inputs)
  foreach(d regressions seeds)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/${d}/${t})
    endif()
  endforeach()
  if(NOT inputs)
    message(FATAL_ERROR "tests/fuzz: target ${t} has neither seeds/${t} nor regressions/${t}")
  endif()
  add_test(NAME fuzz_replay.${t} COMMAND nsfg_fuzz_replay ${t} ${inputs})
  set_tests_properties(fuzz_replay.${t} PROPERTIES TIMEOUT 120 LABELS fuzz)
endforeach()

if(NSFG_BUILD_FUZZERS)
  foreach(t ${NSFG_FUZZ_TARGETS})
    add_executable(fuzz_${t} ${t}_fuzz.cc)
    target_compile_definitions(fuzz_${t} PRIVATE NSFG_LIBFUZZER=1)
    target_link_libraries(fuzz_${t} PRIVATE nsfg_fuzz_support)
    if(t IN_LIST NSFG_FUZZ_NEED_BENCH)
      target_link_libraries(fuzz_${t} PRIVATE nsfg::bench)
    endif()
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    nsfg_warnings(fuzz_${t})
    nsfg_fuzz_coverage(fuzz_${t})
  endforeach()
  list(TRANSFORM NSFG_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE fuzzers)
  add_custom_target(nsfg_fuzzers DEPENDS ${fuzzers})
endif()
