#!/usr/bin/env bash
# nsfg quick start: install what is missing, build in Release, then
#   bench/quickstart.sh        run the main job: the paper suite into results/runs/paper,
#                              then its tables, plots and HTML report
#   bench/quickstart.sh test   run the whole test suite
# Works as root on a fresh Debian 12 machine (apt-get is quiet when all is
# present). Environment: NSFG_BUILD_DIR (default build), NSFG_JOBS (nproc),
# NSFG_HARDEN (test mode: 1, the default, also runs tests/harden.sh, the
# fuzzers and the sanitizer tests; 0 leaves them out).
set -euo pipefail

mode="${1:-main}"
harden="${NSFG_HARDEN:-1}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${NSFG_BUILD_DIR:-$root/build}"
jobs="${NSFG_JOBS:-$(nproc)}"

packages=(build-essential cmake ninja-build git libeigen3-dev libceres-dev nlohmann-json3-dev
          libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev
          gnuplot-nox fonts-dejavu-core)
# The Slurm job-array test (tests/slurm) starts a one-node Slurm cluster;
# the report test (tests/bench/report_cli_test.cc) opens the HTML report in
# headless Chromium; the example external estimator
# (bench/examples/sir_smoother.py, tests/bench/external_solver_test.cc)
# needs python3 with numpy; clang and libclang-rt-14-dev (libFuzzer and the
# sanitizer runtimes, only a Recommends of clang) build the fuzzers and the
# sanitizer test subset (tests/harden.sh).
if [[ "$mode" == test ]]; then
  packages+=(slurmctld slurmd slurm-client munge python3 python3-numpy chromium)
  # Not with NSFG_HARDEN=0 (see below): a large download otherwise unused.
  if [[ "$harden" == 1 ]]; then packages+=(clang libclang-rt-14-dev); fi
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "nsfg: installing ${missing[*]}" >&2
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq \
    --no-install-recommends "${missing[@]}" >/dev/null
fi

# With the sanitizer run (harden on and clang present), the tests it runs
# in full are not also built and run in Release (tests/CMakeLists.txt,
# NSFG_SKIP_SANITIZED_TESTS).
skip_sanitized=OFF
if [[ "$mode" == test && "$harden" == 1 ]] && command -v clang++ >/dev/null; then
  skip_sanitized=ON
fi
# Ninja for a new build folder: it compiles a library's dependants while the
# library links, where make waits target by target (a cold sanitized build
# on 2 cores kept 1.73 cores busy with make and 1.98 with Ninja). A folder
# configured before keeps its generator.
generator=()
if [[ ! -f "$build/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake "${generator[@]}" -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DNSFG_SKIP_SANITIZED_TESTS="$skip_sanitized" >/dev/null
# The main job builds only what it runs (the nsfg program); the test mode
# builds everything (the test programs too).
if [[ "$mode" == test ]]; then
  cmake --build "$build" -j "$jobs"
else
  cmake --build "$build" -j "$jobs" --target nsfg
fi

case "$mode" in
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs"
    # Fuzzers and ASan + UBSan tests (README "Sanitizers and fuzzing"), in
    # CI too; NSFG_HARDEN=0 leaves them out.
    if [[ "$harden" == 1 ]]; then
      bash "$root/tests/harden.sh" "$build"
    else
      echo "nsfg: fuzzers and sanitizer tests skipped (NSFG_HARDEN=0)" >&2
    fi
    ;;
  main)
    # The paper's benchmark suite (Fig. 6 and the sensor-network and
    # ambiguous-association problems): one JSON record per job in
    # results/runs/paper/records (bench/RECORDS.md). --resume continues an
    # interrupted run; a finished one is kept as it is.
    nsfg="$build/bench/nsfg"
    runs="$root/results/runs"
    mkdir -p "$runs"
    "$nsfg" bench paper --out "$runs/paper" --threads "$jobs" --resume
    # Tables (results/runs/paper/tables/summary.{md,csv,tex}) and figures
    # (results/runs/paper/plots/*.png, listed in plots/index.md).
    "$nsfg" table "$runs/paper" --format all
    "$nsfg" table "$runs/paper"
    "$nsfg" plot "$runs/paper"
    # One offline HTML page: tables, certificates, failed jobs and figures
    # (results/runs/paper/report/index.html, its figures in report/figures).
    "$nsfg" report "$runs/paper"
    echo "nsfg: the report is $runs/paper/report/index.html"
    ;;
  *)
    echo "usage: bench/quickstart.sh [main|test]" >&2
    exit 2
    ;;
esac
