#!/usr/bin/env bash
# NSFG at its defaults against the exact evidence of linear-Gaussian graphs
# (issue 16): `nsfg generate linear-gaussian` (R2 points, odometry + one loop
# closure per pose) at 30, 90, 150 and 300 dimensions, `nsfg info --json` for
# the exact log Z (problems/linear_gaussian.h), `nsfg solve` at the defaults
# (nlive 1000, dlogz 0.01, sampler auto) with --threads 2, and a Markdown
# table: deviation = (NSFG - exact) / max(log_evidence_error,
# log_evidence_error_simulated), with the cost: iterations, likelihood
# calls per iteration and the process's CPU microseconds per call.
# Usage: bench/scripts/closed_form_scaling.sh BUILD_DIR [DIMS...] > table.md
#        (DIMS default: 30 90 150 300; NSFG_SEED (default 1) seeds solve and
#        generate; NSFG_THREADS (default 2); NSFG_SOLVE_ARGS, e.g.
#        "--max-calls 2000000000", is appended to `nsfg solve`, and the
#        status column says whether a run converged or hit its budget.)
set -euo pipefail
build="${1:?usage: closed_form_scaling.sh BUILD_DIR [DIMS...]}"
shift
dims=("$@")
[ ${#dims[@]} -eq 0 ] && dims=(30 90 150 300)
nsfg="$build/bench/nsfg"
seed="${NSFG_SEED:-1}"
threads="${NSFG_THREADS:-2}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "seed $seed, threads $threads, $(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo
echo "| dim | exact log Z | NSFG log Z +- err | deviation | status | calls | iterations | calls/iteration | CPU us/call | wall s |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for d in "${dims[@]}"; do
  if [ $((d % 2)) -ne 0 ]; then echo "dimension $d is odd (R2: 2 per pose)" >&2; exit 2; fi
  fg="$out/lg$d.fg"
  "$nsfg" generate linear-gaussian --num-poses $((d / 2)) --space r2 --seed "$seed" \
    --out "$fg" >/dev/null
  "$nsfg" info --json "$fg" > "$out/info$d.json"
  # shellcheck disable=SC2086  # NSFG_SOLVE_ARGS is a list of words
  /usr/bin/time -f "%U %S" -o "$out/time$d" \
    "$nsfg" solve "$fg" --seed "$seed" --threads "$threads" --quiet --out "$out/run$d" \
    ${NSFG_SOLVE_ARGS:-} >/dev/null || [ $? -eq 3 ]
  python3 - "$out/info$d.json" "$out/run$d/result.json" "$out/time$d" <<'PY'
import json, sys
info = json.load(open(sys.argv[1]))
s = json.load(open(sys.argv[2]))["statistics"]
cpu = sum(float(x) for x in open(sys.argv[3]).read().split())
exact = info["exact_log_evidence"]
err = max(s["log_evidence_error"], s["log_evidence_error_simulated"])
dev = (s["log_evidence"] - exact) / err
print(f"| {info['dimension']} | {exact:.3f} | {s['log_evidence']:.3f} +- {err:.3f} | "
      f"{dev:+.1f} sigma | {s['status']} | {s['num_calls']} | {s['num_iterations']} | "
      f"{s['num_calls'] / s['num_iterations']:.0f} | {cpu / s['num_calls'] * 1e6:.2f} | "
      f"{s['wall_seconds']:.1f} |")
PY
done
