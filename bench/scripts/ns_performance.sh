#!/usr/bin/env bash
# Whole-solve performance of nested sampling (issue: NS engine, NSFG):
#  1. SingleRobotRangeOnly seed1 steps 1-3 at the authors' settings (nlive
#     1000, dlogz 0.01, rwalk) against the authors' 20.0 / 34.0 / 45.5 s;
#  2. calls per iteration of rwalk and slice as the dimension grows (Plaza1
#     steps), and the share of wall time spent inside factor evaluation;
#  3. Plaza1 (all 29 poses, 95-D) with NSFG, 0 % and 60 % ambiguous.
# Usage: bench/scripts/ns_performance.sh [BUILD_DIR] [DATA_DIR] > table.md
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

row() {  # label dir [authors_seconds]
  python3 - "$@" <<'PY'
import json, sys
label, d = sys.argv[1], sys.argv[2]
ref = float(sys.argv[3]) if len(sys.argv) > 3 else None
s = json.load(open(d + "/result.json"))["statistics"]
it, calls, wall = s["num_iterations"], s["num_calls"], s["wall_seconds"]
lik = s["likelihood_seconds"]
ratio = f"{ref / wall:.0f}x" if ref else ""
print(f"| {label} | {s['dimension']} | {s['log_evidence']:.3f} +- {s['log_evidence_error']:.3f} | "
      f"{it} | {calls} | {calls / max(it, 1):.1f} | {wall:.2f} | {100 * lik / max(wall, 1e-9):.0f} % | {ratio} |")
PY
}

echo "threads $threads, $(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo
echo "| case | dim | log Z | iterations | calls | calls/iter | wall s | in factors | vs authors |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
seed1="$data/SingleRobotRangeOnly/seed1/factor_graph.fg"
authors=(0 20.0 34.0 45.5)
for target in authors exact; do
  for step in 1 2 3; do
    d="$out/seed1_${target}_$step"
    "$nsfg" solve "$seed1" --step "$step" --target "$target" --threads "$threads" --seed 1 \
      --quiet --profile --out "$d" >/dev/null
    row "seed1 step $step ($target target)" "$d" "${authors[$step]}"
  done
done
plaza="$data/Plaza1/Plaza1EFG/factor_graph_trim.fg"
for step in 2 5 10 20 28; do
  for sampler in rwalk slice; do
    d="$out/plaza_${sampler}_$step"
    "$nsfg" solve "$plaza" --step "$step" --sampler "$sampler" --dlogz 0.05 --threads "$threads" \
      --seed 1 --quiet --profile --out "$d" >/dev/null
    row "Plaza1 step $step, $sampler" "$d"
  done
done
for variant in Plaza1EFG Plaza1ADA0.6EFG; do
  d="$out/full_$variant"
  "$nsfg" solve "$data/Plaza1/$variant/factor_graph_trim.fg" --sampler slice --dlogz 0.05 \
    --threads "$threads" --seed 1 --quiet --profile --out "$d" >/dev/null
  row "$variant, all 29 poses, slice" "$d"
done
