#!/usr/bin/env bash
# The Slurm job-array test of `nsfg bench`: starts a real one-node Slurm
# cluster on localhost (munged, slurmctld, slurmd from a temporary folder;
# /work/shared/notes/slurm-single-node.md), runs the smoke suite and a suite
# with two external estimators (bench/external_solver.h) each as a
# 3-task array with bench/slurm/nsfg_bench_array.sbatch, and checks that the
# merged records hold exactly the job set of a local run with the same
# per-job numbers. Stops everything it started (trap), by PID file.
#
#   tests/slurm/slurm_array_test.sh NSFG_BINARY SBATCH_TEMPLATE
# Exit 0 pass, 1 fail, 77 skipped (not root, Slurm/munge/python3 missing).
set -euo pipefail

nsfg="$(readlink -f "${1:?usage: slurm_array_test.sh NSFG_BINARY SBATCH_TEMPLATE}")"
template="$(readlink -f "${2:?usage: slurm_array_test.sh NSFG_BINARY SBATCH_TEMPLATE}")"

if [[ $(id -u) -ne 0 ]]; then
  echo "SKIP: needs root (starts munged, slurmctld and slurmd)"
  exit 77
fi
for cmd in munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel python3; do
  if ! command -v "$cmd" >/dev/null 2>&1; then
    echo "SKIP: $cmd not installed (apt-get install slurmctld slurmd slurm-client munge python3)"
    exit 77
  fi
done
if [[ ! -r /etc/munge/munge.key ]]; then
  echo "SKIP: /etc/munge/munge.key missing (the munge package creates it)"
  exit 77
fi

T="$(mktemp -d /tmp/nsfg_slurm.XXXXXX)"
started_munged=0
jobid=""

stop_pid_file() {  # stop the daemon whose PID is in $1, wait for it to exit
  local f="$1" pid
  [[ -s "$f" ]] || return 0
  pid="$(cat "$f")"
  kill "$pid" 2>/dev/null || return 0
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
  local rc=$?
  set +e
  if [[ -n "$jobid" ]]; then scancel "$jobid" 2>/dev/null; fi
  stop_pid_file "$T/slurmd.pid"
  stop_pid_file "$T/slurmctld.pid"
  if ((started_munged)); then stop_pid_file /run/munge/munged.pid; fi
  if ((rc != 0 && rc != 77)); then
    echo "--- logs ($T/log) ---"
    tail -n 20 "$T"/log/*.log "$T"/slurm-*.out 2>/dev/null
  fi
  rm -rf "$T"
  exit "$rc"
}
trap cleanup EXIT

mkdir -p "$T/state" "$T/spool" "$T/log"
cpus="$(nproc)"
mem="$(free -m | awk '/^Mem:/ {print $2 - 1024}')"
cat > "$T/slurm.conf" <<CONF
ClusterName=ci
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ReturnToService=2
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$T/slurm.conf"

# 1. munged (reuse one that is already running; stop only our own).
install -d -o munge -g munge -m 0755 /run/munge
if [[ -s /run/munge/munged.pid ]] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; then
  echo "munged already running (pid $(cat /run/munge/munged.pid)); using it"
else
  runuser -u munge -- /usr/sbin/munged
  started_munged=1
fi
munge -n | unmunge >/dev/null
# 2. slurmctld, then slurmd.
slurmctld
slurmd -N localhost
# 3. Wait for the node.
state=""
for _ in $(seq 60); do
  state="$(sinfo -h -N -o %T 2>/dev/null | head -n1)"
  [[ "$state" == idle ]] && break
  sleep 0.5
done
if [[ "$state" != idle ]]; then
  echo "FAIL: the node never became idle (state '$state')"
  exit 1
fi

# A second suite with two external estimators (issue 11) beside a built-in
# solver: `nsfg solve` run as an external program (samples) and the input
# g2o copied back (a g2o point estimate), on 3 tiny pose graphs (one per
# shard), no references.
cat > "$T/external.json" <<JSON
{"name": "external-slurm", "seed": 5,
 "solvers": {"map-laplace": {},
             "ext-map": {"command": ["sh", "-c", "$nsfg solve {problem} --solver map-laplace --seed {seed} --quiet --out {out}/run && cp {out}/run/samples.csv {out}/samples.csv"],
                         "input": "fg", "output": "samples"},
             "ext-g2o": {"command": ["cp", "{problem}", "{out}/estimate.g2o"], "input": "g2o", "output": "g2o"}},
 "problems": [
   {"generator": {"kind": "pose-graph", "seed": 1, "params": {"num_poses": 3}}, "reference": null},
   {"generator": {"kind": "pose-graph", "seed": 2, "params": {"num_poses": 3}}, "reference": null},
   {"generator": {"kind": "pose-graph", "seed": 3, "params": {"num_poses": 3}}, "reference": null}]}
JSON

# The local runs (same solver threads per job as each array task: 1).
"$nsfg" bench smoke --out "$T/local" --threads 2 --quiet >/dev/null
"$nsfg" bench "$T/external.json" --out "$T/local-external" --threads 2 --quiet >/dev/null

run_array() {  # run_array SUITE OUT: a 3-task array; prints the job id
  local id
  id="$(sbatch --parsable --array=0-2 --cpus-per-task=1 --chdir="$T" \
    --output="$T/slurm-%A_%a.out" --export="ALL,NSFG=$nsfg" "$template" "$1" "$2")"
  echo "${id%%;*}"
}

# The external suite's array first (its tasks are seconds), then the smoke suite's.
ext_jobid="$(run_array "$T/external.json" "$T/array-external")"
echo "submitted array job $ext_jobid (external estimators)"
for _ in $(seq 600); do
  [[ -z "$(squeue -h -j "$ext_jobid" 2>/dev/null)" ]] && break
  sleep 0.5
done
if [[ "$(scontrol show job "$ext_jobid" | grep -c 'JobState=COMPLETED' || true)" -ne 3 ]]; then
  echo "FAIL: expected 3 COMPLETED array tasks for the external suite"
  exit 1
fi

# The array: 3 tasks of one CPU each, all into one suite directory.
jobid="$(run_array smoke "$T/array")"
echo "submitted array job $jobid"
for _ in $(seq 600); do
  [[ -z "$(squeue -h -j "$jobid" 2>/dev/null)" ]] && break
  sleep 0.5
done
if [[ -n "$(squeue -h -j "$jobid" 2>/dev/null)" ]]; then
  echo "FAIL: the array did not finish in 300 s"
  exit 1
fi
states="$(scontrol show job "$jobid" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)"
echo "task states: $(echo $states)"
ntasks="$(scontrol show job "$jobid" | grep -c 'JobState=COMPLETED' || true)"
if [[ "$ntasks" -ne 3 ]]; then
  echo "FAIL: expected 3 COMPLETED array tasks"
  exit 1
fi
for i in 0 1 2; do
  grep -q "array task $i of 3" "$T/slurm-${jobid}_$i.out" || {
    echo "FAIL: task $i did not run as an array task"; exit 1; }
done

# Merged records == the local run's job set, with the same numbers.
for pair in "local array" "local-external array-external"; do
set -- $pair
python3 - "$T/$1" "$T/$2" <<'PY'
import glob, json, os, sys

def load(d):
    out = {}
    for p in glob.glob(os.path.join(d, "records", "*.json")):
        with open(p) as f:
            r = json.load(f)
        s = dict(r["statistics"])
        for k in ("solve_seconds", "likelihood_seconds", "command_wall_seconds"):
            s.pop(k, None)
        out[r["job_id"]] = {"status": r["status"], "seed": r["seed"], "threads": r["threads"],
                            "statistics": s, "metrics": r["metrics"]}
    return out

local, array = load(sys.argv[1]), load(sys.argv[2])
tmp = glob.glob(os.path.join(sys.argv[2], "**", "*.tmp"), recursive=True)
if not local:
    sys.exit("FAIL: the local run wrote no records")
if set(local) != set(array):
    sys.exit("FAIL: job sets differ: only local %s, only array %s"
             % (sorted(set(local) - set(array)), sorted(set(array) - set(local))))
bad = [j for j in local if local[j] != array[j]]
if bad:
    sys.exit("FAIL: records differ for %s" % bad)
if any(r["status"] != "ok" for r in array.values()):
    sys.exit("FAIL: not every array job is ok")
if tmp:
    sys.exit("FAIL: temporary files left: %s" % tmp)
print("PASS: %d jobs of %s, merged array records equal the local run"
      % (len(local), os.path.basename(sys.argv[2])))
PY
done
