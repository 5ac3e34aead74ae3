#!/usr/bin/env bash
# Issue 12 in CI: the reader fuzzers and the sanitizer subset of the tests.
#
#   tests/harden.sh RELEASE_BUILD_DIR
#
# Run by `bench/quickstart.sh test` after the Release tests (so by .ci/run;
# NSFG_HARDEN=0 leaves it out); fails when clang++ is missing. Steps:
#  1. configure build-asan (clang, ASan + UBSan, -fno-sanitize-recover=all,
#     -O1, libFuzzer coverage: NSFG_BUILD_FUZZERS=ON) and build only what runs
#     below: the eleven fuzz_* targets, nsfg_fuzz_replay, the nsfg program (the
#     CLI tests run it) and the test programs of the subset;
#  2. seed one corpus per target from tests/fuzz/seeds, tests/fuzz/regressions,
#     tests/data, the shared data folder (when present) and files the Release
#     nsfg writes (generated problems, g2o exports, a solve's result folder);
#  3. run every fuzzer for NSFG_FUZZ_SECONDS (default 10) seconds, two at a
#     time, -timeout=10 s per input, -rss_limit_mb=2048; any finding (crash,
#     sanitizer report, leak, timeout, OOM) fails the script, and its input is
#     left in build-asan/fuzz/findings/<target>/ to be committed to
#     tests/fuzz/regressions/<target>/;
#  4. ctest in build-asan on the subset (README "Sanitizers and fuzzing"):
#     every test of problems_test, metrics_test, results_test,
#     solvers_small_test (tests/CMakeLists.txt: the solvers tests on small
#     problems and the solve / eval CLI) and the fuzz replay tests.
# Environment: NSFG_ASAN_BUILD_DIR (default <root>/build-asan), NSFG_JOBS,
# NSFG_FUZZ_SECONDS, NSFG_SHARED_DATA (default <root>/../shared/data).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
release="${1:?usage: tests/harden.sh RELEASE_BUILD_DIR}"
asan="${NSFG_ASAN_BUILD_DIR:-$root/build-asan}"
jobs="${NSFG_JOBS:-$(nproc)}"
seconds="${NSFG_FUZZ_SECONDS:-10}"
shared="${NSFG_SHARED_DATA:-$root/../shared/data}"
targets=(fg g2o toro tum csv npy gaussian_json g2o_estimate suite bench_records reference_store)

if ! command -v clang++ >/dev/null; then
  # bench/quickstart.sh test installs it; a missing clang must not pass for
  # a clean sanitizer run.
  echo "harden: clang++ not found: install clang and libclang-rt-14-dev (bench/quickstart.sh test does), or run the tests with NSFG_HARDEN=0" >&2
  exit 1
fi

t0=$SECONDS
stamp() { echo "harden: $1 ($((SECONDS - t0)) s)" >&2; }

generator=()  # Ninja for a new folder, as bench/quickstart.sh
if [[ ! -f "$asan/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake "${generator[@]}" -S "$root" -B "$asan" -DCMAKE_CXX_COMPILER=clang++ -DNSFG_BUILD_FUZZERS=ON \
  -DNSFG_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
  -DNSFG_SHARED_DATA="$shared" >/dev/null
fuzzers=()
for t in "${targets[@]}"; do fuzzers+=("fuzz_$t"); done
cmake --build "$asan" -j "$jobs" --target "${fuzzers[@]}" nsfg_fuzz_replay nsfg \
  problems_test metrics_test results_test solvers_small_test
stamp "sanitized build done"

# --- corpora ---
work="$asan/fuzz"
rm -rf "$work/corpus" "$work/findings"
mkdir -p "$work/corpus" "$work/findings" "$work/gen"
nsfg="$release/bench/nsfg"
gen="$work/gen"
# Files the Release program writes: generated problems of every kind it
# offers and one small solve's result folder.
for kind in range-only pose-graph multi-robot-range sensor-network ambiguous-range; do
  "$nsfg" generate "$kind" --seed 1 --out "$gen/$kind.fg" >/dev/null 2>&1 || true
done
"$nsfg" solve "$gen/range-only.fg" --step 1 --nlive 50 --dlogz 0.5 --quiet \
  --out "$gen/solve" >/dev/null 2>&1 || true
corpus() {  # corpus TARGET FILE...: copy the existing regular files in
  local t="$1"
  shift
  mkdir -p "$work/corpus/$t"
  local f
  for f in "$@"; do [[ -f "$f" ]] && cp "$f" "$work/corpus/$t/$(echo "$f" | sha1sum | cut -c1-16)"; done
  return 0
}
for t in "${targets[@]}"; do
  corpus "$t" "$root/tests/fuzz/seeds/$t"/* "$root/tests/fuzz/regressions/$t"/*
done
shopt -s nullglob globstar
corpus fg "$root"/tests/data/malformed/*.fg "$gen"/*.fg "$shared"/**/*.fg
corpus csv "$gen/solve/samples.csv" "$shared"/SingleRobotRangeOnly/seed1/reference_runs/*/step1.sample
corpus bench_records "$root"/tests/data/bench_records/records/*.json
corpus reference_store "$gen/solve/result.json"
corpus npy "$gen/solve"/*.npy
# Shared data that is not .fg (Plaza1 raw text, reference-run samples) still
# exercises the text readers' number parsing.
corpus tum "$shared"/Plaza1/raw/Plaza1_GT.txt
shopt -u nullglob globstar
stamp "corpora seeded"

# --- fuzzing: two targets at a time ---
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=()
run_one() {
  local t="$1"
  mkdir -p "$work/findings/$t"
  (cd "$work/findings/$t" && "$asan/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 -artifact_prefix="$work/findings/$t/" \
    "$work/corpus/$t" >"$work/$t.log" 2>&1)
}
pids=()
names=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if ((${#pids[@]} >= jobs)); then
    wait "${pids[0]}" || failed+=("${names[0]}")
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for i in "${!pids[@]}"; do wait "${pids[$i]}" || failed+=("${names[$i]}"); done
for t in "${targets[@]}"; do
  stats=$(grep -E "^#[0-9]+.*(DONE|cov:)" "$work/$t.log" | tail -1 || true)
  echo "harden: fuzz_$t: $stats" >&2
done
if ((${#failed[@]})); then
  for t in "${failed[@]}"; do
    echo "harden: fuzz_$t found a problem; log $work/$t.log, inputs in $work/findings/$t/:" >&2
    grep -E "ERROR|fuzz finding|SUMMARY|runtime error" "$work/$t.log" | head -5 >&2 || true
  done
  exit 1
fi
stamp "fuzzing done (${seconds} s per target)"

# --- the sanitizer subset of the tests ---
# Left out (they run in the Release ctest): five tests that train C2ST
# classifiers on thousands of samples, 56-157 s each under ASan, 405 of the
# subset's 590 CPU-seconds (commit 3ca6ced). The same code runs here in the
# smaller C2ST and eval tests (C2st.ShiftedGaussianIn5dReachesBayesAccuracy,
# EvalCli.GaussianCandidateGetsNeesAndLogDensity, ...).
slow='^(small\.EvalCliAuthors\.ScoresTheAuthorsNutsAndGtsamAgainstNsfg'
slow+='|small\.EvalTum\.SamplesGetC2stUnlessSkipped'
slow+='|small\.EvalCli\.ReorderedColumnsAreAlignedByName'
slow+='|small\.EvalCli\.ResultDirectoryAndCsvGiveTheSameScores'
slow+='|C2st\.FourteenDimensionalSameDistribution)$'
ctest --test-dir "$asan" --output-on-failure -j "$jobs" \
  -L '^(problems_test|metrics_test|results_test|solvers_small_test|fuzz)$' -E "$slow"
stamp "sanitizer tests done"
