#!/usr/bin/env bash
# experiments/run_sweep.sh: run a sweep end to end - set up and build if needed, plan the grid
# (`chdqn sweep plan`), run the jobs in parallel with progress and an ETA, then make the
# figures and tables (scripts/report.py).
#
#   experiments/run_sweep.sh [SWEEP.yaml] [--jobs N] [--seeds K] [--envs a,b] [--models a,b]
#                            [--quick] [--out DIR] [--pack N] [--no-report]
#                            [--backend local|slurm] [slurm options, see docs/slurm.md]
#
# SWEEP.yaml defaults to experiments/sweeps/paper.yaml. Each job is one `chdqn train` process
# training the seeds of one (env, model) cell as a population (--pack N: at most N seeds per
# job). Resumable: rerunning skips completed runs and resumes interrupted ones from their
# checkpoints. A failed job is reported with its log and the others go on; the exit status is
# non-zero if any job failed. Output: <out>/<sweep>/<env>/<model>/seed<k>/ and
# <out>/<sweep>/report/.
set -uo pipefail
# The whole script is one function, read completely before it runs, so editing this file
# while a sweep is running cannot change what the running sweep does.
main() {
cd "$(dirname "$0")/.."

sweep=experiments/sweeps/paper.yaml
jobs=$(nproc 2>/dev/null || echo 2)
out=results
backend=local
report=1
plan_args=()
slurm_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) jobs="$2"; shift ;;
    --seeds|--envs|--models|--pack) plan_args+=("$1" "$2"); shift ;;
    --quick) plan_args+=("--quick") ;;
    --out) out="$2"; shift ;;
    --backend) backend="$2"; shift ;;
    --no-report) report=0 ;;
    --partition|--time|--cpus-per-task|--mem|--array-parallel|--sbatch-arg|--grace)
      slurm_args+=("$1" "$2"); shift ;;
    --no-wait|--dry-run) slurm_args+=("$1") ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "run_sweep.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) sweep="$1" ;;
  esac
  shift
done
[ -f "$sweep" ] || { echo "run_sweep.sh: no such sweep file: $sweep" >&2; exit 2; }
case "$jobs" in ''|*[!0-9]*|0) echo "run_sweep.sh: --jobs needs a positive integer" >&2; exit 2 ;; esac

# 1. Dependencies and build (no-op when up to date).
# CHDQN_BIN=/path/to/chdqn runs a fixed binary instead (e.g. a copy, so rebuilding build/
# during a long sweep cannot change the code its remaining jobs run).
scripts/setup.sh >/dev/null || { echo "run_sweep.sh: setup/build failed (run scripts/setup.sh)" >&2; exit 1; }
chdqn=${CHDQN_BIN:-build/chdqn}

# 2. Plan: one line per job (chdqn sweep plan documents the columns).
plan=$("$chdqn" sweep plan "$sweep" --out "$out" --write "${plan_args[@]}") || exit 2
root=$(printf '%s\n' "$plan" | awk 'NR == 1 {print $4}')   # "# sweep NAME ROOT"
mkdir -p "$root/logs"
printf '%s\n' "$plan" > "$root/plan.tsv"
plan=$(printf '%s\n' "$plan" | tail -n +2)                  # header + one line per job

if [ "$backend" = slurm ]; then
  exec scripts/slurm_sweep.sh --plan "$root/plan.tsv" --root "$root" --report "$report" "${slurm_args[@]}"
elif [ "$backend" != local ]; then
  echo "run_sweep.sh: unknown backend '$backend' (local or slurm)" >&2; exit 2
fi

# 3. Run the jobs that are not done, longest first, at most $jobs at a time.
mapfile -t todo < <(printf '%s\n' "$plan" | awk -F'\t' 'NR > 1 && $2 != "done"' | sort -t$'\t' -k6,6nr)
total=$(printf '%s\n' "$plan" | awk 'NR > 1' | wc -l)
already=$((total - ${#todo[@]}))
echo "sweep $(basename "$root"): $total jobs, $already already done, ${#todo[@]} to run, $jobs at a time -> $root"

declare -A pid_job=()   # pid -> job line
failed=()
done_count=$already
start=$(date +%s)

job_field() { printf '%s' "$1" | cut -f"$2"; }
log_of() { printf '%s/logs/%s.log' "$root" "$(job_field "$1" 1 | tr '/#' '__')"; }

# Progress line; the ETA (scripts/sweep_eta.awk) follows each unfinished run's own pace and
# recent episode length, and the number of parallel slots.
show_progress() {
  local now elapsed eta
  now=$(date +%s); elapsed=$((now - start))
  eta=$(printf '%s\n' "${todo[@]}" | awk -F'\t' -v slots="$jobs" -v human=1 -f scripts/sweep_eta.awk)
  printf '[%s] jobs: %d done, %d running, %d failed, %d total | elapsed %dm%02ds | ETA %s\n' \
    "$(date +%H:%M:%S)" "$done_count" "${#pid_job[@]}" "${#failed[@]}" "$total" \
    $((elapsed / 60)) $((elapsed % 60)) "$eta"
}

reap() {  # collect finished jobs
  local pid rc line
  for pid in "${!pid_job[@]}"; do
    if ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid"; rc=$?
      line=${pid_job[$pid]}
      unset "pid_job[$pid]"
      if [ "$rc" -eq 0 ]; then
        done_count=$((done_count + 1))
      elif [ "$rc" -eq 3 ]; then
        echo "job $(job_field "$line" 1) interrupted (resume by rerunning this command)"
      else
        failed+=("$(job_field "$line" 1) (exit $rc, log $(log_of "$line"))")
        echo "job $(job_field "$line" 1) FAILED with exit $rc: see $(log_of "$line")"
      fi
    fi
  done
}

stop_all() {
  echo "run_sweep.sh: stopping; running jobs checkpoint and can be resumed by rerunning"
  for pid in "${!pid_job[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  wait
  exit 130
}
trap stop_all INT TERM

last_report=0
for line in "${todo[@]}"; do
  while [ "${#pid_job[@]}" -ge "$jobs" ]; do
    sleep 1; reap
    now=$(date +%s)
    if [ $((now - last_report)) -ge 15 ]; then show_progress; last_report=$now; fi
  done
  "$chdqn" train --config "$(job_field "$line" 7)" --seeds "$(job_field "$line" 5)" --resume --quiet \
    > "$(log_of "$line")" 2>&1 &
  pid_job[$!]=$line
done
while [ "${#pid_job[@]}" -gt 0 ]; do
  sleep 1; reap
  now=$(date +%s)
  if [ $((now - last_report)) -ge 15 ]; then show_progress; last_report=$now; fi
done
show_progress
elapsed=$(( $(date +%s) - start ))
echo "sweep $(basename "$root"): finished in $((elapsed / 60))m$((elapsed % 60))s"

# 4. Figures and tables.
status=0
if [ "$report" = 1 ]; then
  /usr/bin/python3 scripts/report.py "$root" || { echo "run_sweep.sh: report failed" >&2; status=1; }
fi
if [ ${#failed[@]} -gt 0 ]; then
  echo "run_sweep.sh: ${#failed[@]} job(s) failed:"
  printf '  %s\n' "${failed[@]}"
  exit 1
fi
exit $status
}
main "$@"
