#!/usr/bin/env bash
# Whole-solve performance of the baselines (issue: baselines behind the same
# solver interface): nuts (the paper's settings: 12 chains, tune 2000, draws
# 500, target_accept 0.9), smc (defaults) and map-laplace (defaults) on
# SingleRobotRangeOnly seed1 steps 1-3 and the pose graph PoseGraphs/test_0,
# against the paper's recorded times (docs/MODEL.md §12.2, 32 cores: NUTS
# 106.55 / 431.00 / 869.34 s, SMC 56.48 / 150.04 / 271.87 s, GTSAM
# 0.00148 / 0.00096 / 0.00165 s for steps 1-3; none for the pose graph).
# map-laplace's wall time includes the Laplace covariance and 5000 samples
# (the GTSAM timing excludes the marginals).
# Usage: bench/scripts/baselines_performance.sh [BUILD_DIR] [DATA_DIR] > table.md
# Environment: NSFG_THREADS (default 2), NUTS_CHAINS (default 12).
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
chains="${NUTS_CHAINS:-12}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

row() {  # label solver dir [paper_seconds]
  python3 - "$@" <<'PY'
import json, sys
label, solver, d = sys.argv[1], sys.argv[2], sys.argv[3]
ref = float(sys.argv[4]) if len(sys.argv) > 4 and sys.argv[4] != "-" else None
j = json.load(open(d + "/result.json"))
s, diag = j["statistics"], j["diagnostics"]
wall = s["wall_seconds"]
extra = ""
if solver == "nuts":
    n = diag["nuts"]
    c = n["convergence"]
    extra = (f"R-hat max {c['max_split_rhat']:.3f}, bulk ESS min {c['min_bulk_ess']:.0f}, "
             f"div {n['divergences']}, depth {n['mean_tree_depth']:.1f}")
elif solver == "smc":
    extra = f"log Z {s['log_evidence']:.2f} +- {s['log_evidence_error']:.2f}, stages {s['num_iterations']}"
else:
    extra = f"final cost {diag.get('final_cost', float('nan')):.4g}"
ratio = (f"{ref / wall:.0f}x" if ref / wall >= 10 else f"{ref / wall:.2g}x") if ref else ""
refs = f"{ref:g}" if ref else "-"
print(f"| {label} | {solver} | {s['dimension']} | {wall:.3f} | {s['num_calls']} | {refs} | {ratio} | {extra} |")
PY
}

echo "threads $threads, nuts chains $chains, $(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo
echo "| case | solver | dim | wall s | calls | paper s (32 cores) | faster | notes |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
seed1="$data/SingleRobotRangeOnly/seed1/factor_graph.fg"
nuts_paper=(42.23 106.55 431.00 869.34)
smc_paper=(22.64 56.48 150.04 271.87)
gtsam_paper=(0.00052 0.00148 0.00096 0.00165)
for step in 1 2 3; do
  d="$out/nuts_$step"
  "$nsfg" solve "$seed1" --step "$step" --solver nuts --chains "$chains" --threads "$threads" \
    --seed 1 --quiet --out "$d" >/dev/null
  row "seed1 step $step" nuts "$d" "${nuts_paper[$step]}"
  d="$out/smc_$step"
  "$nsfg" solve "$seed1" --step "$step" --solver smc --threads "$threads" --seed 1 --quiet \
    --out "$d" >/dev/null
  row "seed1 step $step" smc "$d" "${smc_paper[$step]}"
  d="$out/ml_$step"
  "$nsfg" solve "$seed1" --step "$step" --solver map-laplace --threads "$threads" --seed 1 \
    --quiet --out "$d" >/dev/null
  row "seed1 step $step" map-laplace "$d" "${gtsam_paper[$step]}"
done
pose="$(ls "$data"/PoseGraphs/test_0/*.fg | head -1)"
for solver in nuts smc map-laplace; do
  d="$out/pose_$solver"
  extra=()
  [[ $solver == nuts ]] && extra=(--chains "$chains")
  "$nsfg" solve "$pose" --solver "$solver" "${extra[@]}" --threads "$threads" --seed 1 --quiet \
    --out "$d" >/dev/null
  row "PoseGraphs test_0" "$solver" "$d" -
done
