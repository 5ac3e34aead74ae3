#!/usr/bin/env bash
# The engine's overhead over the evaluation floor and the speed-up of a
# second core (issue: performance, goals 1 and 2) on
#  1. SingleRobotRangeOnly seed1, whole file (14-D, rwalk),
#  2. the paper's 30-D pose graph (PoseGraphs/test_0, slice),
#  3. Plaza1, all 29 poses (95-D, slice, nlive 250 to keep it short),
# each solved with NSFG's defaults (the Gaussian space) at --threads 1 and 2.
# The floor is calls x (likelihood + Gaussian-space prior transform), the
# per-call costs from nsfg_micro_benchmarks (BM_NsfgLikelihood_*,
# BM_NsfgTransformFromNormals_*); overhead = the 1-thread solve's CPU
# seconds / floor (the issue's targets: <= 1.5 at 14-D and 30-D, <= 1.25 at
# 95-D); speed-up = 1-thread wall / 2-thread wall (target >= 1.8), and the
# two runs' samples must be identical. One run per cell: the machines are
# noisy, so repeat or use farm-bench for a ratio you quote.
# Usage: bench/scripts/cores_and_overhead.sh [BUILD_DIR] [DATA_DIR]
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
nsfg="$build/bench/nsfg"
micro="$build/bench/nsfg_micro_benchmarks"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

NSFG_SHARED_DATA="$data" "$micro" \
  --benchmark_filter='BM_Nsfg(Likelihood|TransformFromNormals)_(RangeOnly14|PoseGraph30|Plaza1_95)$' \
  --benchmark_format=json --benchmark_min_time=0.3 >"$out/micro.json" 2>/dev/null

pose="$data/PoseGraphs/test_0/simEnvironment_grid2x2_rowCorner1_colCorner1_cellScale200_rangeProb05_rangeRadius40_falseRangeProb00_outlierProb00_loopClosureProb10_loopClosureRadius9999_falseLoopClosureProb00_timestep9.fg"
echo "$(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| case | dim | sampler | calls | floor us/call | floor s | CPU s, 1 thread | overhead | wall s, 1 / 2 threads | speed-up | identical |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
run() {  # label micro_suffix file [extra args...]
  local label="$1" suffix="$2" file="$3"
  shift 3
  for t in 1 2; do
    /usr/bin/time -f "%U %S" -o "$out/$label.$t.time" \
      "$nsfg" solve "$file" --threads "$t" --seed 1 --quiet --out "$out/$label.$t" "$@" >/dev/null
  done
  local same=no
  cmp -s "$out/$label.1/samples.csv" "$out/$label.2/samples.csv" && same=yes
  python3 - "$label" "$suffix" "$out" "$same" <<'PY'
import json, sys
label, suffix, out, same = sys.argv[1:5]
micro = {b["name"]: b["cpu_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3}[b["time_unit"]]
         for b in json.load(open(out + "/micro.json"))["benchmarks"]}
per_call = micro["BM_NsfgLikelihood_" + suffix] + micro["BM_NsfgTransformFromNormals_" + suffix]
r1 = json.load(open(f"{out}/{label}.1/result.json"))
r2 = json.load(open(f"{out}/{label}.2/result.json"))
s1, s2 = r1["statistics"], r2["statistics"]
cpu1 = sum(float(x) for x in open(f"{out}/{label}.1.time").read().split())
floor = s1["num_calls"] * per_call
sampler = r1["diagnostics"]["nested_sampling"]["sampler"]
print(f"| {label} | {s1['dimension']} | {sampler} | {s1['num_calls']} | {per_call * 1e6:.3f} | "
      f"{floor:.2f} | {cpu1:.2f} | {cpu1 / floor:.2f}x | {s1['wall_seconds']:.2f} / "
      f"{s2['wall_seconds']:.2f} | {s1['wall_seconds'] / s2['wall_seconds']:.2f}x | {same} |")
PY
}
run seed1-14d RangeOnly14 "$data/SingleRobotRangeOnly/seed1/factor_graph.fg"
run pose-graph-30d PoseGraph30 "$pose"
run plaza1-95d Plaza1_95 "$data/Plaza1/Plaza1EFG/factor_graph_trim.fg" --nlive 250
