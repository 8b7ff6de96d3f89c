#!/usr/bin/env bash
# scripts/slurm_sweep.sh: the Slurm backend of experiments/run_sweep.sh (docs/slurm.md).
#
#   experiments/run_sweep.sh SWEEP.yaml --backend slurm [--partition P] [--time HH:MM:SS]
#       [--cpus-per-task N] [--mem M] [--array-parallel N] [--sbatch-arg ARG ...] [--grace S]
#       [--no-wait] [--dry-run]
#
# Writes one `sbatch --array` job script for the jobs of the plan that are not done (one array
# task per job = one population of seeds) under <root>/slurm/, submits it, and follows it by
# polling squeue (no accounting database needed) until every task has ended; then reports
# failed tasks with their Slurm logs and runs the report. Rerunning submits only the runs that
# are not completed, and those resume from their checkpoints. Each task gets SIGTERM <grace>
# seconds before its time limit or on preemption (--signal=B:TERM@grace), checkpoints and exits;
# with --requeue a preempted task restarts and resumes by itself.
set -uo pipefail
main() {  # read completely before it runs: editing the file cannot change a running sweep
cd "$(dirname "$0")/.."
repo=$(pwd)

plan=""; root=""; report=1
partition=""; time_limit="24:00:00"; cpus=1; mem=""; parallel=""; grace=120
sbatch_args=(); wait_for_it=1; dry_run=0
while [ $# -gt 0 ]; do
  case "$1" in
    --plan) plan="$2"; shift ;;
    --root) root="$2"; shift ;;
    --report) report="$2"; shift ;;
    --partition) partition="$2"; shift ;;
    --time) time_limit="$2"; shift ;;
    --cpus-per-task) cpus="$2"; shift ;;
    --mem) mem="$2"; shift ;;
    --array-parallel) parallel="$2"; shift ;;
    --sbatch-arg) sbatch_args+=("$2"); shift ;;
    --grace) grace="$2"; shift ;;
    --no-wait) wait_for_it=0 ;;
    --dry-run) dry_run=1 ;;
    *) echo "slurm_sweep.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
[ -f "$plan" ] && [ -n "$root" ] || { echo "slurm_sweep.sh: needs --plan PLAN.tsv --root DIR (use experiments/run_sweep.sh --backend slurm)" >&2; exit 2; }
case "$grace" in ''|*[!0-9]*) echo "slurm_sweep.sh: --grace needs seconds" >&2; exit 2 ;; esac

chdqn=$(readlink -f "${CHDQN_BIN:-build/chdqn}")
root_abs=$(readlink -f "$root")
name=$(basename "$root_abs")
stamp=$(date +%Y%m%d-%H%M%S)-$$
mkdir -p "$root_abs/slurm/logs" "$root_abs/slurm/status"
tasks="$root_abs/slurm/tasks-$stamp.tsv"
awk -F'\t' '!/^#/ && $1 != "job" && $2 != "done"' "$plan" > "$tasks"   # job lines not done
n=$(wc -l < "$tasks")
if [ "$n" -eq 0 ]; then
  echo "sweep $name: every job is done; nothing to submit"
  rm -f "$tasks"
  [ "$report" = 1 ] && [ "$dry_run" = 0 ] && /usr/bin/python3 scripts/report.py "$root_abs"
  exit 0
fi

# Relative paths in the plan are relative to the repository; the task runs from there.
script="$root_abs/slurm/sweep-$stamp.sbatch"
{
  echo "#!/bin/bash"
  echo "# chdqn sweep '$name': $n array tasks, one population job each (written by scripts/slurm_sweep.sh)"
  echo "#SBATCH --job-name=chdqn-$name"
  echo "#SBATCH --array=0-$((n - 1))${parallel:+%$parallel}"
  echo "#SBATCH --ntasks=1"
  echo "#SBATCH --cpus-per-task=$cpus"
  echo "#SBATCH --time=$time_limit"
  [ -n "$mem" ] && echo "#SBATCH --mem=$mem"
  [ -n "$partition" ] && echo "#SBATCH --partition=$partition"
  echo "#SBATCH --output=$root_abs/slurm/logs/%A_%a.out"
  echo "#SBATCH --open-mode=append"
  echo "#SBATCH --signal=B:TERM@$grace"
  echo "#SBATCH --requeue"
  for a in "${sbatch_args[@]}"; do echo "#SBATCH $a"; done
  cat <<EOF
set -uo pipefail
cd "$repo"
line=\$(sed -n "\$((SLURM_ARRAY_TASK_ID + 1))p" "$tasks")
job=\$(printf '%s' "\$line" | cut -f1)
seeds=\$(printf '%s' "\$line" | cut -f5)
config=\$(printf '%s' "\$line" | cut -f7)
status="$root_abs/slurm/status/\${SLURM_ARRAY_JOB_ID}_\${SLURM_ARRAY_TASK_ID}"
echo "[\$(date -u +%FT%TZ)] task \$SLURM_ARRAY_TASK_ID on \$(hostname): \$job seeds \$seeds (restart \${SLURM_RESTART_COUNT:-0})"
echo "\$job" > "\$status.job"
# chdqn checkpoints and exits 3 on SIGTERM; bash only reacts to a signal between commands, so
# it waits on the background process and forwards the signal.
"$chdqn" train --config "\$config" --seeds "\$seeds" --resume --quiet &
pid=\$!
trap 'echo "[\$(date -u +%FT%TZ)] SIGTERM: checkpointing"; kill -TERM \$pid 2>/dev/null' TERM
wait \$pid; rc=\$?
while kill -0 \$pid 2>/dev/null; do wait \$pid; rc=\$?; done
echo "\$rc" > "\$status.rc"
echo "[\$(date -u +%FT%TZ)] chdqn exited \$rc"
# 0 done, 3 interrupted after a checkpoint (rerun or requeue resumes it): both end the task
# cleanly; anything else is a failure.
[ "\$rc" -eq 0 ] || [ "\$rc" -eq 3 ]
EOF
} > "$script"
chmod +x "$script"

if [ "$dry_run" = 1 ]; then
  cat "$script"
  rm -f "$script" "$tasks"
  exit 0
fi
command -v sbatch >/dev/null || { echo "slurm_sweep.sh: sbatch not found (is this a Slurm submit host?)" >&2; exit 2; }
out=$(sbatch --parsable "$script") || { echo "slurm_sweep.sh: sbatch failed: $out" >&2; exit 1; }
jobid=${out%%;*}
echo "$jobid" > "$root_abs/slurm/last_job"
echo "sweep $name: submitted array job $jobid ($n tasks) - script $script, logs $root_abs/slurm/logs/${jobid}_<task>.out"
if [ "$wait_for_it" = 0 ]; then
  echo "$jobid"
  exit 0
fi

# Follow: squeue lists the tasks that have not ended (finished ones may linger for MinJobAge
# seconds in COMPLETED/FAILED states, which are not counted as active).
start=$(date +%s)
last=""; last_print=0
while :; do
  states=$(squeue -h -j "$jobid" -o '%T' 2>/dev/null)
  running=$(printf '%s\n' "$states" | grep -c -E '^(RUNNING|COMPLETING|CONFIGURING)$')
  pending=$(printf '%s\n' "$states" | grep -c -E '^(PENDING|REQUEUED|REQUEUE_HOLD|SUSPENDED|RESIZING|PREEMPTED)$')
  finished=$(ls "$root_abs/slurm/status/${jobid}"_*.rc 2>/dev/null | wc -l)
  failed=0
  for f in "$root_abs/slurm/status/${jobid}"_*.rc; do
    [ -f "$f" ] || continue
    rc=$(cat "$f"); [ "$rc" = 0 ] || [ "$rc" = 3 ] || failed=$((failed + 1))
  done
  elapsed=$(( $(date +%s) - start ))
  msg=$(printf 'tasks: %d finished (%d failed), %d running, %d pending, %d total | elapsed %dm%02ds' \
    "$finished" "$failed" "$running" "$pending" "$n" $((elapsed / 60)) $((elapsed % 60)))
  state=${msg% | elapsed*}   # print when the counts change, else every 30 s
  if [ "$state" != "$last" ] || [ $((elapsed - last_print)) -ge 30 ]; then
    # The ETA follows the runs' own pace (scripts/sweep_eta.awk), with as many slots as tasks
    # are running now (the cluster decides how many run at once).
    eta=$(awk -F'\t' -v slots="$running" -v human=1 -f scripts/sweep_eta.awk "$tasks")
    [ "$eta" != "?" ] && msg="$msg | ETA $eta"
    echo "[$(date +%H:%M:%S)] $msg"
    last=$state; last_print=$elapsed
  fi
  [ $((running + pending)) -eq 0 ] && break
  sleep 3
done

# Report per task from the run folders (the source of truth) and the task status files.
bad=0
i=0
while IFS= read -r line; do
  job=$(printf '%s' "$line" | cut -f1)
  log="$root_abs/slurm/logs/${jobid}_${i}.out"
  rcf="$root_abs/slurm/status/${jobid}_${i}.rc"
  rc=$( [ -f "$rcf" ] && cat "$rcf" || echo "none")
  incomplete=0
  for dir in $(printf '%s' "$line" | cut -f8 | tr ',' ' '); do
    grep -q '"status": "\(completed\|diverged\)"' "$dir/summary.json" 2>/dev/null || incomplete=$((incomplete + 1))
  done
  if [ "$rc" = 3 ] && [ "$incomplete" -gt 0 ]; then
    echo "task $i ($job) was interrupted after checkpointing; rerun this command to resume it (log $log)"
    bad=$((bad + 1))
  elif [ "$rc" != 0 ] || [ "$incomplete" -gt 0 ]; then
    echo "task $i ($job) FAILED (exit $rc, $incomplete run(s) not completed): see $log"
    bad=$((bad + 1))
  fi
  i=$((i + 1))
done < "$tasks"

status=0
if [ "$report" = 1 ]; then
  /usr/bin/python3 scripts/report.py "$root_abs" || status=1
fi
if [ "$bad" -gt 0 ]; then
  echo "slurm_sweep.sh: $bad task(s) did not complete"
  exit 1
fi
echo "sweep $name: all $n task(s) completed"
exit $status
}
main "$@"
