#!/usr/bin/env bash
# The run-to-run scatter of a mode's posterior weight (README, "Mode jumps"):
# `nsfg solve FILE` once per seed, and per run the fraction of the
# equal-weight samples with COLUMN > THRESHOLD (e.g. L0.x 80 for the two
# mirror positions of range-only s07's landmark), with their mean and
# sample sd, as a Markdown table. Compare samplers and jumps with
# NSFG_SOLVE_ARGS, e.g. "--sampler slice --mode-jumps 16" or "--sampler unif".
# Usage: bench/scripts/mode_weights.sh BUILD_DIR FILE COLUMN THRESHOLD [SEEDS...]
#        (SEEDS default 1..8; NSFG_THREADS default 2.)
set -euo pipefail
build="${1:?usage: mode_weights.sh BUILD_DIR FILE COLUMN THRESHOLD [SEEDS...]}"
file="${2:?FILE}"
column="${3:?COLUMN}"
threshold="${4:?THRESHOLD}"
shift 4
seeds=("$@")
[ ${#seeds[@]} -eq 0 ] && seeds=(1 2 3 4 5 6 7 8)
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "$file, $column > $threshold, args: ${NSFG_SOLVE_ARGS:-(defaults)}, threads $threads," \
  "$(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo
echo "| seed | weight | log Z +- err | mode jumps accepted / proposed | status |"
echo "| --- | --- | --- | --- | --- |"
for s in "${seeds[@]}"; do
  # shellcheck disable=SC2086
  "$nsfg" solve "$file" --seed "$s" --threads "$threads" --out "$out/run$s" --quiet \
    ${NSFG_SOLVE_ARGS:-} > /dev/null 2>&1 || true
  python3 - "$out/run$s" "$column" "$threshold" "$s" <<'PY'
import csv, json, sys
d, column, threshold, seed = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
try:
    r = json.load(open(d + "/result.json"))
except OSError:
    print(f"| {seed} | | | | no result |")
    sys.exit(0)
with open(d + "/samples.csv") as f:
    rows = csv.DictReader(f)
    if column not in rows.fieldnames:
        sys.exit(f"mode_weights.sh: no column {column} (columns: {', '.join(rows.fieldnames)})")
    values = [float(row[column]) for row in rows]
w = sum(v > threshold for v in values) / len(values)
s = r["statistics"]
ns = r["diagnostics"]["nested_sampling"]
print(f"| {seed} | {w:.4f} | {s['log_evidence']:.3f} +- {s['log_evidence_error']:.3f} | "
      f"{ns['mode_jump_accepts']} / {ns['mode_jump_proposals']} | {s['status']} |")
PY
done | tee "$out/table"
python3 - "$out/table" <<'PY'
import sys
w = [float(line.split("|")[2]) for line in open(sys.argv[1]) if line.split("|")[2].strip()]
if len(w) > 1:
    m = sum(w) / len(w)
    sd = (sum((x - m) ** 2 for x in w) / (len(w) - 1)) ** 0.5
    print(f"\nweight over {len(w)} runs: mean {m:.4f}, sd {sd:.4f}")
PY
