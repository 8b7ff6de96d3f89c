#!/usr/bin/env bash
# scripts/slurm_sweep.sh: the Slurm backend of experiments/run_sweep.sh (docs/slurm.md).
#
#   experiments/run_sweep.sh SWEEP.yaml --backend slurm [--partition P] [--time HH:MM:SS]
#       [--cpus-per-task N] [--mem M] [--array-parallel N] [--sbatch-arg ARG ...] [--grace S]
#       [--max-array-size N] [--no-wait] [--dry-run]
#   scripts/slurm_sweep.sh --task-memory [the same options]    (prints a task's memory, bytes)
#
# Writes `sbatch --array` job scripts for the jobs of the plan that are not done (one array
# task per job = one population of seeds) under <root>/slurm/, submits them, and follows them
# by polling squeue (no accounting database needed) until every task has ended; then reports
# failed tasks with their Slurm logs and runs the report. A cluster limits an array's indices
# to MaxArraySize - 1 (1001 by default): the tasks are split into arrays of at most that many
# (MaxArraySize from `scontrol show config`, else --max-array-size, else 1001), one sbatch per
# chunk, followed and reported as one sweep. Rerunning submits only the jobs that are not done,
# and those resume from their checkpoints. Each task gets SIGTERM <grace> seconds before its
# time limit or on preemption (--signal=B:TERM@grace), checkpoints and exits; with --requeue a
# preempted task restarts and resumes by itself.
set -uo pipefail
main() {  # read completely before it runs: editing the file cannot change a running sweep
cd "$(dirname "$0")/.."
repo=$(pwd)
die() { echo "slurm_sweep.sh: $*" >&2; exit 2; }

plan=""; root=""; report=1; task_memory=0
partition=""; time_limit="24:00:00"; cpus=1; mem=""; parallel=""; grace=120; max_array=""
sbatch_args=(); wait_for_it=1; dry_run=0
while [ $# -gt 0 ]; do
  case "$1" in
    --plan) plan="$2"; shift ;;
    --root) root="$2"; shift ;;
    --report) report="$2"; shift ;;
    --task-memory) task_memory=1 ;;
    --partition) partition="$2"; shift ;;
    --time) time_limit="$2"; shift ;;
    --cpus-per-task) cpus="$2"; shift ;;
    --mem) mem="$2"; shift ;;
    --array-parallel) parallel="$2"; shift ;;
    --sbatch-arg) sbatch_args+=("$2"); shift ;;
    --grace) grace="$2"; shift ;;
    --max-array-size) max_array="$2"; shift ;;
    --no-wait) wait_for_it=0 ;;
    --dry-run) dry_run=1 ;;
    *) die "unknown option '$1'" ;;
  esac
  shift
done
case "$grace" in ''|*[!0-9]*) die "--grace needs seconds" ;; esac
case "$cpus" in ''|*[!0-9]*|0) die "--cpus-per-task needs a positive integer" ;; esac
[ -z "$max_array" ] || case "$max_array" in *[!0-9]*|0|1) die "--max-array-size needs an integer >= 2" ;; esac
[ -z "$parallel" ] || case "$parallel" in *[!0-9]*|0) die "--array-parallel needs a positive integer" ;; esac

# The memory one task may use, for the planner: --mem (Slurm's units; MB without one), else
# DefMemPerCPU x cpus, else the smallest node memory of the partition, else 4 GB.
if [ "$task_memory" = 1 ]; then
  if [ -n "$mem" ]; then
    case "$mem" in *[KMGTkmgt]) printf '%s\n' "${mem^^}" ;; *[!0-9]*) die "--mem '$mem' is not a size" ;; *) printf '%sM\n' "$mem" ;; esac
    exit 0
  fi
  per_cpu=$(scontrol show config 2>/dev/null | awk '$1 == "DefMemPerCPU" {print $3}')
  case "$per_cpu" in ''|*[!0-9]*|0) ;; *) printf '%sM\n' $((per_cpu * cpus)); exit 0 ;; esac
  node=$(sinfo -h ${partition:+-p "$partition"} -o '%m' 2>/dev/null | tr -d '+' | sort -n | head -n 1)
  case "$node" in ''|*[!0-9]*) printf '4G\n' ;; *) printf '%sM\n' "$node" ;; esac
  exit 0
fi
[ -f "$plan" ] && [ -n "$root" ] || die "needs --plan PLAN.tsv --root DIR (use experiments/run_sweep.sh --backend slurm)"

chdqn=$(readlink -f "${CHDQN_BIN:-build/chdqn}")
root_abs=$(readlink -f "$root")
name=$(basename "$root_abs")
stamp=$(date +%Y%m%d-%H%M%S)-$$
sub="$root_abs/slurm/$stamp"          # this submission: tasks, scripts, status files
mkdir -p "$root_abs/slurm/logs" "$sub/status"
tasks="$sub/tasks.tsv"
# Job lines not done, as job<TAB>seeds<TAB>config (plan columns read by name).
awk -F'\t' '/^#/ { next }
  !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
  $(c["status"]) != "done" { print $(c["job"]) "\t" $(c["seeds"]) "\t" $(c["config"]) }' "$plan" > "$tasks"
n=$(wc -l < "$tasks")
if [ "$n" -eq 0 ]; then
  echo "sweep $name: every job is done; nothing to submit"
  rm -rf "$sub"
  [ "$report" = 1 ] && [ "$dry_run" = 0 ] && /usr/bin/python3 scripts/report.py "$root_abs"
  exit 0
fi
if [ -z "$max_array" ]; then
  max_array=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" {print $3}')
  case "$max_array" in ''|*[!0-9]*) max_array=1001 ;; esac
fi
chunks=$(( (n + max_array - 1) / max_array ))

# One job script; each chunk's sbatch passes its first task's line number (CHDQN_TASK_OFFSET).
# Relative paths in the plan are relative to the repository; the task runs from there.
script="$sub/sweep.sbatch"
{
  echo "#!/bin/bash"
  echo "# chdqn sweep '$name': $n tasks in $chunks array(s), one population job each (written by scripts/slurm_sweep.sh)"
  echo "#SBATCH --job-name=chdqn-$name"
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
index=\$(( \${CHDQN_TASK_OFFSET:-0} + SLURM_ARRAY_TASK_ID ))
IFS=\$'\\t' read -r job seeds config < <(sed -n "\$((index + 1))p" "$tasks")
status="$sub/status/\$index"
echo "[\$(date -u +%FT%TZ)] task \$index (array \$SLURM_ARRAY_JOB_ID/\$SLURM_ARRAY_TASK_ID) on \$(hostname): \$job seeds \$seeds (restart \${SLURM_RESTART_COUNT:-0})"
echo "\${SLURM_ARRAY_JOB_ID}_\${SLURM_ARRAY_TASK_ID}" > "\$status.slurm"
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

# Chunk c: tasks [c * max, min(n, (c + 1) * max)), array indices from 0. With --array-parallel
# the chunks run one after the other, so the limit holds for the whole sweep.
chunk_args() {  # chunk_args C PREVIOUS_JOBID
  local first=$(( $1 * max_array )) count
  count=$(( n - first < max_array ? n - first : max_array ))
  printf '%s\n' "--array=0-$((count - 1))${parallel:+%$parallel}" "--export=ALL,CHDQN_TASK_OFFSET=$first"
  [ -n "$parallel" ] && [ -n "$2" ] && printf '%s\n' "--dependency=afterany:$2"
}

if [ "$dry_run" = 1 ]; then
  for ((c = 0; c < chunks; c++)); do
    mapfile -t args < <(chunk_args "$c" "${prev:-}")
    echo "# sbatch ${args[*]} $script"
    sed "s/^#SBATCH --job-name=.*/&\n#SBATCH ${args[0]}/" "$script"
    prev="<job of chunk $c>"
  done
  rm -rf "$sub"
  exit 0
fi
command -v sbatch >/dev/null || die "sbatch not found (is this a Slurm submit host?)"
jobids=()
prev=""
for ((c = 0; c < chunks; c++)); do
  mapfile -t args < <(chunk_args "$c" "$prev")
  out=$(sbatch --parsable "${args[@]}" "$script") || { echo "slurm_sweep.sh: sbatch failed: $out" >&2; exit 1; }
  prev=${out%%;*}
  jobids+=("$prev")
done
printf '%s\n' "${jobids[@]}" > "$root_abs/slurm/last_jobs"
echo "${jobids[0]}" > "$root_abs/slurm/last_job"
echo "sweep $name: submitted $n task(s) as ${#jobids[@]} array job(s) ${jobids[*]} - script $script, logs $root_abs/slurm/logs/<job>_<task>.out"
if [ "$wait_for_it" = 0 ]; then
  printf '%s\n' "${jobids[@]}"
  exit 0
fi

# Follow: squeue lists the tasks that have not ended (finished ones may linger for MinJobAge
# seconds in COMPLETED/FAILED states, which are not counted as active; after that squeue -j
# answers "Invalid job id specified": ended too). Any other squeue failure (a busy or
# restarting slurmctld: timeouts, refused connections) is not taken for "nothing left": the
# loop asks again, and gives up only after squeue_patience seconds of failures in a row.
ids=$(IFS=,; echo "${jobids[*]}")
start=$(date +%s)
last=""; last_print=0
squeue_patience=${CHDQN_SQUEUE_PATIENCE:-600}
squeue_err="$sub/squeue.err"
failing_since=""
while :; do
  if ! states=$(squeue -h -j "$ids" -o '%T' 2>"$squeue_err"); then
    if grep -q "Invalid job id" "$squeue_err"; then
      states=""  # every task ended and was purged
    else
      now=$(date +%s) err=$(tr '\n' ' ' < "$squeue_err")
      if [ -z "$failing_since" ]; then
        failing_since=$now
        echo "[$(date +%H:%M:%S)] squeue failed ($err); asking again" >&2
      fi
      if [ $((now - failing_since)) -ge "$squeue_patience" ]; then
        echo "slurm_sweep.sh: squeue has failed for ${squeue_patience} s ($err); the tasks may still be running: squeue -j $ids, and '$chdqn sweep status $plan' for the runs" >&2
        exit 1
      fi
      sleep 3
      continue
    fi
  fi
  failing_since=""
  running=$(printf '%s\n' "$states" | grep -c -E '^(RUNNING|COMPLETING|CONFIGURING)$')
  pending=$(printf '%s\n' "$states" | grep -c -E '^(PENDING|REQUEUED|REQUEUE_HOLD|SUSPENDED|RESIZING|PREEMPTED)$')
  finished=$(ls "$sub/status/"*.rc 2>/dev/null | wc -l)
  failed=0
  for f in "$sub/status/"*.rc; do
    [ -f "$f" ] || continue
    rc=$(cat "$f"); [ "$rc" = 0 ] || [ "$rc" = 3 ] || failed=$((failed + 1))
  done
  elapsed=$(( $(date +%s) - start ))
  msg=$(printf 'tasks: %d finished (%d failed), %d running, %d pending, %d total | elapsed %dm%02ds' \
    "$finished" "$failed" "$running" "$pending" "$n" $((elapsed / 60)) $((elapsed % 60)))
  state=${msg% | elapsed*}   # print when the counts change, else every 30 s
  if [ "$state" != "$last" ] || [ $((elapsed - last_print)) -ge 30 ]; then
    # The ETA follows the runs' own pace, with as many slots as tasks are running now (the
    # cluster decides how many run at once).
    eta=$("$chdqn" sweep eta "$plan" --slots "$((running > 0 ? running : 1))" 2>/dev/null) && msg="$msg | ETA $eta"
    echo "[$(date +%H:%M:%S)] $msg"
    last=$state; last_print=$elapsed
  fi
  [ $((running + pending)) -eq 0 ] && break
  sleep 3
done

# Report per task from the run folders (the source of truth: `chdqn sweep status`) and the
# task status files.
"$chdqn" sweep status "$plan" --update || echo "slurm_sweep.sh: cannot refresh $plan" >&2
declare -A job_status=()
while IFS=$'\t' read -r job st; do job_status[$job]=$st; done < <(
  awk -F'\t' '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
    { print $(c["job"]) "\t" $(c["status"]) }' "$plan")
bad=0; interrupted=0
i=0
while IFS=$'\t' read -r job _ _; do
  rcf="$sub/status/$i.rc"
  rc=$( [ -f "$rcf" ] && cat "$rcf" || echo "none")
  slurm_id=$( [ -f "$sub/status/$i.slurm" ] && cat "$sub/status/$i.slurm" || echo "?")
  log="$root_abs/slurm/logs/$slurm_id.out"
  if [ "${job_status[$job]:-}" != done ]; then
    if [ "$rc" = 3 ]; then
      echo "task $i ($job) was interrupted after checkpointing; rerun this command to resume it (log $log)"
      interrupted=$((interrupted + 1))
    else
      echo "task $i ($job) FAILED (exit $rc, status ${job_status[$job]:-unknown}): see $log"
      bad=$((bad + 1))
    fi
  fi
  i=$((i + 1))
done < "$tasks"

status=0
if [ "$report" = 1 ]; then
  /usr/bin/python3 scripts/report.py "$root_abs" || status=1
fi
if [ "$bad" -gt 0 ]; then
  echo "slurm_sweep.sh: $bad task(s) failed"
  exit 1
fi
if [ "$interrupted" -gt 0 ]; then
  echo "slurm_sweep.sh: $interrupted task(s) interrupted; rerun to resume"
  exit 3
fi
echo "sweep $name: all $n task(s) completed"
exit $status
}
main "$@"
