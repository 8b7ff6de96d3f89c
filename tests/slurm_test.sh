#!/usr/bin/env bash
# The Slurm backend against a real single-node Slurm (Debian's slurm-wlm, munge), started here
# without systemd and stopped by PID at the end:
#   1. a tiny sweep (CartPole, 2 models x 2 seeds) through --backend slurm: every run completes
#      and each curve.csv is identical to the local backend's;
#   1b. a failing squeue is asked again (the follow ends only when the tasks have), and one that
#      never answers ends the follow with exit 1 after CHDQN_SQUEUE_PATIENCE seconds;
#   2. preemption: a running task gets SIGTERM (scancel -b --signal=TERM), checkpoints, ends;
#      resubmitting resumes it and it finishes with the curve of an uninterrupted run;
#   3. a sweep larger than the cluster's MaxArraySize (5 here; Slurm's default is 1001) is
#      split into arrays the cluster accepts, followed and reported as one sweep.
# Needs root (munged runs as user munge, /run/munge); exits 77 (ctest: skipped) otherwise.
set -uo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -n 20 "$f"; done; exit 1; }
[ "$(id -u)" = 0 ] || { echo "SKIP: the Slurm test needs root"; exit 77; }
for c in munged slurmctld slurmd sbatch squeue scancel sinfo; do
  command -v "$c" >/dev/null || { echo "FAIL: $c not installed (scripts/setup.sh --slurm installs it)"; exit 1; }
done

work=$(mktemp -d /tmp/chdqn-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {  # every daemon we started, by PID: slurmd and slurmctld, then munged
  local p
  for p in "${pids[@]:1}"; do kill "$p" 2>/dev/null; done
  [ -f "$work/munge/munged.pid" ] && kill "$(cat "$work/munge/munged.pid")" 2>/dev/null
  kill "${pids[0]}" 2>/dev/null
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  rm -rf "$work"
}
trap cleanup EXIT

# munge: its own socket and key, as user munge.
mkdir -p "$work/munge" /run/munge
chown munge:munge "$work/munge" /run/munge
[ -f /etc/munge/munge.key ] || mungekey --create >/dev/null 2>&1 || fail "no munge key"
runuser -u munge -- munged -F --socket="$work/munge/munge.socket" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" > "$work/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$work/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$work/munge/munge.socket" ] || fail "munged did not start"

# Slurm: one node with the hardware slurmd reports, plugins that need no cgroups or database.
host=$(hostname -s)
node=$(slurmd -C | head -n 1)
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
# Two free ports (not fixed ones: another Slurm on this host, or a test left running, has them).
read -r ctld_port d_port < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
[ -n "$d_port" ] || fail "no free ports"
cat > "$SLURM_CONF" <<CONF
ClusterName=chdqnci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MailProg=/bin/true
MinJobAge=5
MaxArraySize=5
ReturnToService=2
$node State=UNKNOWN
PartitionName=ci Nodes=${node#NodeName=} Default=YES MaxTime=INFINITE State=UP
CONF
sed -i "s/^PartitionName=ci Nodes=\([^ ]*\).*/PartitionName=ci Nodes=\1 Default=YES MaxTime=INFINITE State=UP/" "$SLURM_CONF"
nodename=$(printf '%s' "$node" | sed 's/^NodeName=\([^ ]*\).*/\1/')
sed -i "s/^PartitionName=ci Nodes=[^ ]*/PartitionName=ci Nodes=$nodename/" "$SLURM_CONF"
slurmctld -D -f "$SLURM_CONF" > "$work/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$work/slurmd.out.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o '%T' 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o '%T' | grep -q idle || fail "the Slurm node did not come up"
echo "slurm: node $nodename idle"

same_curves() {  # $1, $2: sweep roots; every run's curve.csv without wall_s must be equal
  local n=0 f rel
  while IFS= read -r f; do
    rel=${f#"$1"/}
    [ -f "$2/$rel" ] || fail "$2/$rel missing"
    cmp -s <(sed 's/,[^,]*$//' "$f") <(sed 's/,[^,]*$//' "$2/$rel") || fail "$rel differs between $1 and $2"
    n=$((n + 1))
  done < <(find "$1" -name curve.csv | sort)
  [ "$n" -gt 0 ] || fail "no curves under $1"
  echo "  $n curves identical"
}

# 0. --dry-run prints the job script and submits nothing.
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/dry" --backend slurm --dry-run \
  --partition ci --time 00:05:00 > "$work/dry.log" 2>&1 || fail "dry run"
grep -q '^#SBATCH --array=0-1$' "$work/dry.log" || fail "dry run: no 2-task array"
grep -q '^#SBATCH --signal=B:TERM@120$' "$work/dry.log" || fail "dry run: no signal"
grep -q '^#SBATCH --requeue$' "$work/dry.log" || fail "dry run: no requeue"
[ -z "$(squeue -h 2>/dev/null)" ] || fail "dry run submitted something"

# 1. tiny sweep: local vs slurm.
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/local" --no-report > "$work/local_sweep.log" 2>&1 \
  || fail "local tiny sweep"
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/slurm" --backend slurm --time 00:10:00 \
  > "$work/slurm_sweep.log" 2>&1 || fail "slurm tiny sweep"
grep -q "all 2 task(s) completed" "$work/slurm_sweep.log" || fail "slurm sweep did not complete"
[ "$(find "$work/slurm/tiny" -name summary.json | xargs grep -l '"completed"' | wc -l)" = 4 ] || fail "not 4 completed runs"
same_curves "$work/local/tiny" "$work/slurm/tiny"
echo "slurm: tiny sweep ok"

# 1b. A failing squeue (a busy slurmctld) is asked again, not taken for "every task ended":
# a shim on PATH fails its first 3 calls the way squeue does on a timeout.
shim="$work/shim"
mkdir -p "$shim"
cat > "$shim/squeue" <<SHIM
#!/usr/bin/env bash
n=\$(( \$(cat "$shim/calls" 2>/dev/null || echo 0) + 1 )); echo "\$n" > "$shim/calls"
if [ -e "$shim/always" ] || [ "\$n" -le 3 ]; then
  echo "squeue: error: slurm_load_jobs error: Socket timed out on send/recv operation" >&2; exit 1
fi
exec $(command -v squeue) "\$@"
SHIM
chmod +x "$shim/squeue"
PATH="$shim:$PATH" experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/flaky" --backend slurm \
  --time 00:10:00 --no-report > "$work/flaky.log" 2>&1 || fail "slurm tiny sweep with a failing squeue"
grep -q "squeue failed (squeue: error: slurm_load_jobs error: Socket timed out" "$work/flaky.log" \
  || fail "the squeue failure was not reported"
grep -q "all 2 task(s) completed" "$work/flaky.log" || fail "a failing squeue ended the follow early"
[ "$(cat "$shim/calls")" -gt 3 ] || fail "the shim was not used"
same_curves "$work/local/tiny" "$work/flaky/tiny"
# ... and one that never answers: exit 1 after CHDQN_SQUEUE_PATIENCE seconds, naming squeue.
touch "$shim/always"
PATH="$shim:$PATH" CHDQN_SQUEUE_PATIENCE=4 experiments/run_sweep.sh tests/data/sweeps/tiny.yaml \
  --out "$work/down" --backend slurm --time 00:10:00 --no-report > "$work/down.log" 2>&1
rc=$?
[ "$rc" = 1 ] || fail "squeue never answering: exit $rc, not 1"
grep -q "squeue has failed for 4 s" "$work/down.log" || fail "squeue never answering: no message"
for _ in $(seq 300); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
echo "slurm: a failing squeue ok"

# 2. preemption.
experiments/run_sweep.sh tests/data/sweeps/preempt.yaml --out "$work/plocal" --no-report > "$work/plocal.log" 2>&1 \
  || fail "local preempt sweep"
run="$work/pslurm/preempt/cartpole/cheb4/seed0"
experiments/run_sweep.sh tests/data/sweeps/preempt.yaml --out "$work/pslurm" --backend slurm --no-wait \
  > "$work/psubmit.log" 2>&1 || fail "submit"
job=$(cat "$work/pslurm/preempt/slurm/last_job")
for _ in $(seq 600); do [ -f "$run/checkpoint.pt" ] && break; sleep 0.1; done
[ -f "$run/checkpoint.pt" ] || fail "the task never checkpointed"
scancel -b --signal=TERM "$job" || fail "scancel"
# The job script's last line, written once chdqn has exited (not squeue, which can fail or lag).
plog="$work/pslurm/preempt/slurm/logs/${job}_0.out"
for _ in $(seq 300); do grep -q "chdqn exited" "$plog" 2>/dev/null && break; sleep 0.2; done
grep -q '"status": "interrupted"' "$run/summary.json" || fail "the task did not stop as interrupted"
[ -f "$run/checkpoint.pt" ] || fail "no checkpoint after SIGTERM"
grep -q "SIGTERM: checkpointing" "$plog" || fail "the job script did not see SIGTERM"
grep -q "chdqn exited 3" "$plog" || fail "chdqn did not exit 3"
echo "slurm: task interrupted at $(tail -n 1 "$run/curve.csv" | cut -d, -f1-2) (episode, step)"
experiments/run_sweep.sh tests/data/sweeps/preempt.yaml --out "$work/pslurm" --backend slurm --no-report \
  > "$work/presume.log" 2>&1 || fail "resubmission"
grep -q '"status": "completed"' "$run/summary.json" || fail "the resumed run did not complete"
same_curves "$work/plocal/preempt" "$work/pslurm/preempt"
echo "slurm: preemption and resume ok"

# 3. More tasks than MaxArraySize: 2 models x 3 seeds, one seed per task = 6 tasks, 2 arrays.
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/big" --seeds 3 --pack 1 --backend slurm \
  --dry-run > "$work/bigdry.log" 2>&1 || fail "dry run of 6 tasks"
grep -q '^#SBATCH --array=0-4$' "$work/bigdry.log" && grep -q '^#SBATCH --array=0-0$' "$work/bigdry.log" \
  || { cat "$work/bigdry.log"; fail "6 tasks were not split into arrays of 5 and 1"; }
grep -q 'CHDQN_TASK_OFFSET=5' "$work/bigdry.log" || fail "the second array does not start at task 5"
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/big" --seeds 3 --pack 1 --backend slurm \
  --time 00:10:00 --no-report > "$work/big.log" 2>&1 || { cat "$work/big.log"; fail "the 6-task sweep"; }
grep -q "as 2 array job(s)" "$work/big.log" || fail "not submitted as 2 arrays"
grep -q "all 6 task(s) completed" "$work/big.log" || fail "the 6-task sweep did not complete"
experiments/run_sweep.sh tests/data/sweeps/tiny.yaml --out "$work/biglocal" --seeds 3 --no-report \
  > "$work/biglocal.log" 2>&1 || fail "local 3-seed tiny sweep"
same_curves "$work/biglocal/tiny" "$work/big/tiny"
echo "slurm: arrays split at MaxArraySize ok"
