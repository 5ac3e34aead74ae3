#!/usr/bin/env bash
# Convergence of nested sampling in the work per new point (issue 16 item 3):
# log Z of NSFG at 1x, 2x and 4x the default (adaptive) work per point, and
# the old fixed rule (dynesty's walks 25 / slices dim + 3), on the project's
# generators and Plaza1, beside independent values: bridge sampling
# (`nsfg evidence`, normal proposal) from the 1x run's samples, map-laplace's
# Laplace evidence and, for the linear-Gaussian graph, the exact log Z.
# Per run: log Z +- reported error, wall time, calls per iteration, mean
# moves per point, the walks' measured lag-1 autocorrelation rho, and the
# insertion-index KS p-value (Fowlie et al. 2020) that `nsfg solve` puts in
# result.json's diagnostics.
# Usage: bench/scripts/work_convergence.sh [BUILD_DIR] [DATA_DIR] > table.md
# Environment: NSFG_THREADS (2), NLIVE (500), NLIVE_BIG (nlive of lg90, pg90
#   and plaza95; default NLIVE), DLOGZ (0.1), SEED (1), FACTORS ("1 2 4"),
#   CASES ("ro14 pg30 mr54 lg90 pg90 plaza95"), BIG_FACTORS (factors for
#   lg90/pg90/plaza95, default FACTORS), FIXED (1: also the fixed rule),
#   STEPOUT (1: also 1x with the slice window stepped out, dynesty's rslice,
#   instead of the default shrink-only window; slice cases only).
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
nlive="${NLIVE:-500}"
nlive_big="${NLIVE_BIG:-$nlive}"
fixed="${FIXED:-1}"
stepout="${STEPOUT:-1}"
dlogz="${DLOGZ:-0.1}"
seed="${SEED:-1}"
factors="${FACTORS:-1 2 4}"
big_factors="${BIG_FACTORS:-$factors}"
cases="${CASES:-ro14 pg30 mr54 lg90 pg90 plaza95}"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"

"$nsfg" generate range-only --seed 1 --out "$out/ro14.fg" >/dev/null
"$nsfg" generate pose-graph --seed 3 --out "$out/pg30.fg" >/dev/null
"$nsfg" generate multi-robot-range --seed 1 --out "$out/mr54.fg" >/dev/null
"$nsfg" generate pose-graph --num-poses 30 --grid-size 4 --seed 3 --out "$out/pg90.fg" >/dev/null
"$nsfg" generate linear-gaussian --num-poses 45 --seed 5 --out "$out/lg90.fg" >/dev/null
plaza="$data/Plaza1/Plaza1EFG/factor_graph_trim.fg"

graph_of() {
  case "$1" in
    plaza95) echo "$plaza" ;;
    *) echo "$out/$1.fg" ;;
  esac
}

row() {  # case label dir
  python3 - "$@" <<'PY'
import json, sys
import os
case, label, d = sys.argv[1:4]
if not os.path.exists(d + "/result.json"):
    print(f"| {case} | | | {label} | no result (failed or interrupted) | | | | | | | |")
    sys.exit(0)
r = json.load(open(d + "/result.json"))
s = r["statistics"]
ns = r["diagnostics"]["nested_sampling"]
ii = ns.get("insertion_index", {})
it, calls = s["num_iterations"], s["num_calls"]
print(f"| {case} | {s['dimension']} | {ns['sampler']} | {label} | {s['status']} | "
      f"{s['log_evidence']:.3f} +- {s['log_evidence_error']:.3f} | {s['wall_seconds']:.1f} | "
      f"{calls / max(it, 1):.0f} | {ns['mean_moves']:.0f} | {ns['lag1_correlation']:.4f} | "
      f"{ii.get('p_value', float('nan')):.3g} | {ii.get('window_p_value', float('nan')):.3g} |")
PY
}

# Independent values of a case: exact (linear-Gaussian), Laplace, and bridge
# sampling from the samples in DIR.
independent() {  # case graph dir
  local c="$1" g="$2" d="$3" exact="" laplace="" bridge=""
  if [ "$c" = lg90 ]; then
    exact="$("$nsfg" info "$g" --json | python3 -c 'import json,sys; print("%.3f" % json.load(sys.stdin)["exact_log_evidence"])')"
  fi
  if "$nsfg" solve "$g" --solver map-laplace --quiet --out "$out/${c}_laplace" >/dev/null 2>&1 ||
     [ -f "$out/${c}_laplace/result.json" ]; then
    laplace="$(python3 -c 'import json,sys; print("%.3f" % json.load(open(sys.argv[1]))["statistics"]["log_evidence"])' "$out/${c}_laplace/result.json" 2>/dev/null || true)"
  fi
  if [ -f "$d/result.json" ]; then
    bridge="$("$nsfg" evidence --problem "$g" --samples "$d" --json 2>/dev/null |
      python3 -c 'import json,sys; j=json.load(sys.stdin); j=j.get("bridge_sampling", j); print("%.3f +- %.3f" % (j["log_evidence"], j["log_evidence_error"]))' 2>/dev/null || true)"
  fi
  echo "| $c | independent | exact ${exact:--} / Laplace ${laplace:--} / bridge from the 1x samples ${bridge:--} | | | | | | | | | |"
}

echo "nsfg solve --nlive $nlive (lg90, pg90, plaza95: $nlive_big) --dlogz $dlogz --seed $seed --threads $threads (sampler auto);"
echo "$(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ), $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo
echo "| problem | dim | sampler | work | status | log Z | wall s | calls/iter | moves/point | rho | II p | II window p |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for c in $cases; do
  g="$(graph_of "$c")"
  fs="$factors"
  n="$nlive"
  case "$c" in lg90|pg90|plaza95) fs="$big_factors"; n="$nlive_big" ;; esac
  if [ "$fixed" = 1 ]; then
    d="$out/${c}_fixed"
    "$nsfg" solve "$g" --nlive "$n" --dlogz "$dlogz" --seed "$seed" --threads "$threads" \
      --fixed-work --quiet --out "$d" >/dev/null || true
    row "$c" "fixed (old rule), nlive $n" "$d"
  fi
  for f in $fs; do
    d="$out/${c}_x$f"
    "$nsfg" solve "$g" --nlive "$n" --dlogz "$dlogz" --seed "$seed" --threads "$threads" \
      --work-factor "$f" --quiet --out "$d" >/dev/null || true
    row "$c" "adaptive ${f}x, nlive $n" "$d"
  done
  if [ "$stepout" = 1 ] && [ "$c" != ro14 ]; then
    d="$out/${c}_stepout"
    "$nsfg" solve "$g" --nlive "$n" --dlogz "$dlogz" --seed "$seed" --threads "$threads" \
      --slice-step-out --quiet --out "$d" >/dev/null || true
    row "$c" "adaptive 1x, window stepped out, nlive $n" "$d"
  fi
  independent "$c" "$g" "$out/${c}_x1"
done
