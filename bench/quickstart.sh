#!/usr/bin/env bash
# nsfg quick start: install what is missing, build in Release, then
#   bench/quickstart.sh        run the main job (writes into out/)
#   bench/quickstart.sh test   run the whole test suite
# Works as root on a fresh Debian 12 machine (apt-get is quiet when all is
# present). Environment: NSFG_BUILD_DIR (default build), NSFG_JOBS (nproc).
set -euo pipefail

mode="${1:-main}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${NSFG_BUILD_DIR:-$root/build}"
jobs="${NSFG_JOBS:-$(nproc)}"

packages=(build-essential cmake git libeigen3-dev libceres-dev nlohmann-json3-dev
          libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev)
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

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs"

case "$mode" in
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs"
    ;;
  main)
    out="$root/out"
    mkdir -p "$out"
    nsfg="$build/bench/nsfg"
    fg="$out/range_only_seed1.fg"
    "$nsfg" generate range-only --seed 1 --out "$fg"
    "$nsfg" info "$fg"
    # The NSFG reference posterior of the last step, a MAP + Laplace baseline,
    # and the baseline scored against the reference.
    "$nsfg" solve "$fg" --step 3 --threads "$jobs" --seed 1 --out "$out/nsfg"
    "$nsfg" solve "$fg" --step 3 --solver map-laplace --seed 1 --quiet --out "$out/map_laplace"
    "$nsfg" eval --problem "$fg" --step 3 --reference "$out/nsfg" \
      --candidate "$out/map_laplace" --out "$out/eval_map_laplace.json"
    ;;
  *)
    echo "usage: bench/quickstart.sh [main|test]" >&2
    exit 2
    ;;
esac
