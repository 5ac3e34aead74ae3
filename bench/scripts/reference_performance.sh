#!/usr/bin/env bash
# Certified references (issue: certified reference posteriors): wall time
# and certificate of `nsfg reference` at the defaults (4 runs, rwalk/slice
# alternating, --threads 2) on
#  1. SingleRobotRangeOnly seed1 step 3 (14-D; target <= 1.5 s),
#  2. a generated 54-D multi-robot range problem, final step (<= 4 min),
#  3. Plaza1, all 29 poses (95-D), 0 % and 60 % ambiguous (<= 3 min each).
# Usage: bench/scripts/reference_performance.sh [BUILD_DIR] [DATA_DIR] [CASES]
#   CASES: any of seed1 multirobot plaza1 plaza1ada (default: all)
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
cases="${3:-seed1 multirobot plaza1 plaza1ada}"
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

row() {  # label dir exit_status
  python3 - "$@" <<'PY'
import json, sys
label, d, code = sys.argv[1], sys.argv[2], sys.argv[3]
c = json.load(open(d + "/certificate.json"))
failed = ", ".join(c["failed_checks"]) or "-"
runs = " / ".join(f"{r['log_evidence']:.3f}" for r in c["runs"])
print(f"| {label} | {c['provenance']['dimension']} | {'yes' if c['certified'] else 'no'} | {failed} | "
      f"{c['log_evidence']:.3f} +- {c['log_evidence_error']:.3f} | {runs} | {c['num_calls']} | "
      f"{c['wall_seconds']:.1f} | {code} |")
PY
}

echo "threads $threads, $(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| case | dim | certified | failed checks | log Z | runs' log Z | calls | wall s | exit |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
run() {  # label file [extra args...]
  local label="$1" file="$2"
  shift 2
  local code=0
  "$nsfg" reference "$file" --threads "$threads" --quiet --out "$out/$label" "$@" >/dev/null || code=$?
  row "$label" "$out/$label" "$code"
}
for c in $cases; do
  case "$c" in
    seed1) run seed1-step3 "$data/SingleRobotRangeOnly/seed1/factor_graph.fg" --step 3 ;;
    multirobot)
      "$nsfg" generate multi-robot-range --seed 1 --out "$out/mr.fg" >/dev/null
      last=$(( $("$nsfg" info --json "$out/mr.fg" | python3 -c 'import json,sys; print(json.load(sys.stdin)["num_steps"])') - 1 ))
      run multi-robot-54d "$out/mr.fg" --step "$last" ;;
    plaza1) run plaza1-95d "$data/Plaza1/Plaza1EFG/factor_graph_trim.fg" ;;
    plaza1ada) run plaza1-ada60-95d "$data/Plaza1/Plaza1ADA0.6EFG/factor_graph_trim.fg" ;;
  esac
done
