#!/usr/bin/env bash
# Hybrid NSFG against NS(UnifPr) on sensor networks (issue 15) at the
# authors' settings (nlive 1000, dlogz 0.01), box [-1.2, 1.8]^2: the
# authors' SensorNetworkLocalization file and generated sensor networks
# seeds 0-9. Prints a Markdown table of log Z + log volume (hybrid: the box's
# log volume over the unreached variables; NS(UnifPr): over all variables),
# both the log of the integral of prod_f f over the box on the unreached
# variables, their difference in combined sigmas, and the C2ST of the hybrid
# samples against the NS(UnifPr) samples (nsfg eval, 1000 rows per class)
# beside eval's noise floor (two halves of the NS(UnifPr) samples, which
# share its run's mode weights, so it is lower than a floor between runs). The unit test (tests/solvers/hybrid_prior_test.cc)
# checks the same at nlive 300.
# Usage: bench/scripts/hybrid_vs_uniform.sh [BUILD_DIR] [DATA_DIR] > table.md
set -euo pipefail
build="${1:-build}"
data="${2:-../shared/data}"
nsfg="$build/bench/nsfg"
threads="${NSFG_THREADS:-2}"
box=-1.2,1.8,-1.2,1.8
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "| problem | unreached | hybrid log Z + log V | NS(UnifPr) log Z + log V | sigmas | hybrid s | NS(UnifPr) s | C2ST (floor) |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
one() {  # label file seed
  local label="$1" file="$2" seed="$3"
  "$nsfg" solve "$file" --box "$box" --seed "$seed" --threads "$threads" --quiet --out "$out/h" >/dev/null
  "$nsfg" solve "$file" --solver ns-uniform --box "$box" --seed "$((seed + 1000))" --threads "$threads" \
    --quiet --out "$out/u" >/dev/null
  "$nsfg" eval --problem "$file" --reference "$out/u" --candidate "$out/h" --json --seed "$seed" \
    --out "$out/eval.json" >/dev/null
  python3 - "$label" "$out" <<'PY'
import json, math, sys
label, d = sys.argv[1], sys.argv[2]
h = json.load(open(d + "/h/result.json"))
u = json.load(open(d + "/u/result.json"))
e = json.load(open(d + "/eval.json"))
prior = h["diagnostics"]["prior"]
vh = prior["unreached_prior"]["log_volume"] if prior["hybrid"] else 0.0
vu = u["diagnostics"]["box_log_volume"]
def err(s):
    return max(s["log_evidence_error"], s.get("log_evidence_error_simulated") or 0.0)
zh, eh = h["statistics"]["log_evidence"] + vh, err(h["statistics"])
zu, eu = u["statistics"]["log_evidence"] + vu, err(u["statistics"])
def find(j):  # eval's {"c2st": {"accuracy", "noise_floor", ...}}
    if isinstance(j, dict):
        if isinstance(j.get("c2st"), dict) and "accuracy" in j["c2st"]:
            return j["c2st"]
        for v in j.values():
            r = find(v)
            if r is not None:
                return r
    return None
c = find(e) or {}
c2st, floor = c.get("accuracy"), c.get("noise_floor")
unreached = ", ".join(prior["unreached_variables"]) or "-"
c = f"{c2st:.3f} ({floor:.3f})" if c2st is not None and floor is not None else "-"
print(f"| {label} | {unreached} | {zh:.3f} +- {eh:.3f} | {zu:.3f} +- {eu:.3f} | "
      f"{abs(zh - zu) / math.hypot(eh, eu):.2f} | {h['statistics']['wall_seconds']:.2f} | "
      f"{u['statistics']['wall_seconds']:.2f} | {c} |")
PY
}

authors="$data/SensorNetworkLocalization/factor_graph.fg"
if [[ -f "$authors" ]]; then
  one "authors' file" "$authors" 41
else
  echo "| authors' file | not found at $authors | | | | | | |"
fi
for s in 0 1 2 3 4 5 6 7 8 9; do
  "$nsfg" generate sensor-network --seed "$s" --out "$out/sn$s.fg" >/dev/null
  one "generated seed $s" "$out/sn$s.fg" "$((101 + 7 * s))"
done
