#!/bin/sh
# Replays one of the authors' shipped runs as an external estimator of a
# suite (bench/examples/authors_replay.json): copies RUN_DIR/step<K>.sample
# (or RUN_DIR/step<K>, GTSAM's Laplace samples) and its _ordering file to
# OUT/samples.sample and OUT/samples_ordering, which the runner reads as the
# authors' sample format (bench/external_solver.h, output "samples"), and
# the run's recorded time of that step (entry K of RUN_DIR/step_timing,
# ../shared/spec/REFERENCE.md; measured on the authors' machine) to
# OUT/timing.json, so the record's solve_seconds is the authors' time, not
# the copy's. A run without step_timing (the shipped GTSAM run) gets none.
#   replay_authors.sh RUN_DIR STEP OUT
set -eu
if [ $# -ne 3 ]; then
  echo "usage: replay_authors.sh RUN_DIR STEP OUT" >&2
  exit 2
fi
run=$1 step=$2 out=$3
if [ -f "$run/step$step.sample" ]; then
  samples=$run/step$step.sample
elif [ -f "$run/step$step" ]; then
  samples=$run/step$step
else
  echo "replay_authors.sh: $run has no step$step.sample or step$step" >&2
  exit 2
fi
ordering=$run/step${step}_ordering
[ -f "$ordering" ] || { echo "replay_authors.sh: $ordering: missing" >&2; exit 2; }
cp "$samples" "$out/samples.sample"
cp "$ordering" "$out/samples_ordering"
if [ -f "$run/step_timing" ]; then
  seconds=$(awk -v k="$step" '{ if (NF > k) print $(k + 1) }' "$run/step_timing")
  [ -n "$seconds" ] || { echo "replay_authors.sh: $run/step_timing has no step $step" >&2; exit 2; }
  printf '{"solve_seconds": %s}\n' "$seconds" > "$out/timing.json"
fi
