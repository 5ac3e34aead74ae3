#!/bin/bash
# A suite of `nsfg bench` as a Slurm job array: task i of an array of N runs
# shard i+1 of N (nsfg reads SLURM_ARRAY_TASK_ID / _COUNT / _MIN; problems
# are dealt round-robin, so each reference runs in the task that needs it).
# Every task writes into the same suite directory (a shared file system);
# `nsfg table OUT` merges the records afterwards.
#
#   sbatch --array=0-3 bench/slurm/nsfg_bench_array.sbatch paper results/runs/paper
#   sbatch --array=0-7 --cpus-per-task=4 bench/slurm/nsfg_bench_array.sbatch my_suite.json out/
#
# Arguments: SUITE (built-in name or suite JSON) OUT_DIR [more `nsfg bench`
# options, e.g. --data DIR]. Environment: NSFG = the nsfg program (default:
# `nsfg` on PATH). `--resume` is always passed, so a re-submitted or
# requeued array continues where it stopped (ok jobs are kept, failed and
# timed-out ones re-run). Adjust the #SBATCH lines to your cluster.
#SBATCH --job-name=nsfg-bench
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

suite="${1:?usage: sbatch [--array=0-N] nsfg_bench_array.sbatch SUITE OUT_DIR [nsfg bench options]}"
out="${2:?usage: sbatch [--array=0-N] nsfg_bench_array.sbatch SUITE OUT_DIR [nsfg bench options]}"
shift 2
nsfg="${NSFG:-nsfg}"
echo "nsfg bench ${suite}: array task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname)"
exec "$nsfg" bench "$suite" --out "$out" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume "$@"
