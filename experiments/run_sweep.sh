#!/usr/bin/env bash
# experiments/run_sweep.sh: run a sweep end to end - set up and build if needed, plan the grid
# (`chdqn sweep plan`), run the jobs in parallel with progress and an ETA, then make the
# figures and tables (scripts/report.py).
#
#   experiments/run_sweep.sh [SWEEP.yaml ...] [--jobs N] [--seeds K|LIST] [--envs a,b]
#                            [--models a,b] [--quick] [--out DIR] [--pack N] [--mem-per-job SIZE]
#                            [--no-report] [--backend local|slurm] [slurm options, docs/slurm.md]
#
# SWEEP.yaml defaults to experiments/sweeps/paper.yaml; relative paths (the sweep, --out) are
# relative to the directory you run this from. Each job is one `chdqn train` process training
# the seeds of one (env, model) cell as a population - split to fit the memory a job may use
# (this machine's memory / --jobs, or --mem-per-job) and --pack - started longest first.
# Several sweeps (local backend) run as one queue: each keeps its own folder, plan, lock,
# sessions and report, and their jobs share the slots, longest first across all of them, so
# the slots finish together instead of idling at the end of each sweep.
# Resumable: rerunning skips completed runs and resumes interrupted ones from their checkpoints.
# One runner per sweep folder: a second one is refused (exit 2) while the first runs.
# Exit status: 0 every job completed; 1 a job failed (named, with its log; the others go on)
# or the report failed; 2 bad input (nothing written); 3 a job was interrupted (rerun to resume).
# Output: <out>/<sweep>/<env>/<model>/seed<k>/, <out>/<sweep>/plan.tsv, <out>/<sweep>/report/,
# <out>/<sweep>/sessions.tsv (one line per runner session: start, end, wall time, jobs done,
# and the queue: the sweeps that session ran together).
set -uo pipefail
# The whole script is one function, read completely before it runs, so editing this file
# while a sweep is running cannot change what the running sweep does.
main() {
caller=$(pwd)
cd "$(dirname "$0")/.." || exit 2
die() { echo "run_sweep.sh: $*" >&2; exit 2; }
value() {  # value OPTION ARGS...: the option's value, or a clear error
  [ $# -ge 2 ] && [ -n "$2" ] && [ "${2#--}" = "$2" ] || die "$1 needs a value (see --help)"
}
from_caller() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$caller" "$1" ;; esac; }

sweeps=()
jobs=$(nproc 2>/dev/null || echo 2)
out=results
backend=local
report=1
plan_args=()
slurm_args=()
mem_given=0
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) value "$@"; jobs="$2"; shift ;;
    --seeds|--envs|--models|--pack) value "$@"; plan_args+=("$1" "$2"); shift ;;
    --mem-per-job) value "$@"; plan_args+=("$1" "$2"); mem_given=1; shift ;;
    --quick) plan_args+=("--quick") ;;
    --out) value "$@"; out=$(from_caller "$2"); shift ;;
    --backend) value "$@"; backend="$2"; shift ;;
    --no-report) report=0 ;;
    --partition|--time|--cpus-per-task|--mem|--array-parallel|--sbatch-arg|--grace|--max-array-size)
      value "$@"; slurm_args+=("$1" "$2"); shift ;;
    --no-wait|--dry-run) slurm_args+=("$1") ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) sweeps+=("$(from_caller "$1")") ;;
  esac
  shift
done
[ ${#sweeps[@]} -gt 0 ] || sweeps=(experiments/sweeps/paper.yaml)
for sweep in "${sweeps[@]}"; do [ -f "$sweep" ] || die "no such sweep file: $sweep"; done
case "$jobs" in ''|*[!0-9]*|0) die "--jobs needs a positive integer (got '$jobs')" ;; esac
case "$backend" in local|slurm) ;; *) die "unknown backend '$backend' (local or slurm)" ;; esac
if [ "$backend" = local ] && [ ${#slurm_args[@]} -gt 0 ]; then
  die "${slurm_args[0]} is an option of --backend slurm"
fi
if [ "$backend" = slurm ] && [ ${#sweeps[@]} -gt 1 ]; then
  die "--backend slurm runs one sweep at a time (got ${#sweeps[@]}: ${sweeps[*]})"
fi

# 1. Dependencies and build (no-op when up to date).
# CHDQN_BIN=/path/to/chdqn runs that fixed binary as it is, with no setup and no build (e.g. a
# copy, so rebuilding build/ during a long sweep cannot change the code its remaining jobs run;
# the tests use it so that a sweep test never relinks the binary other tests are running).
if [ -n "${CHDQN_BIN:-}" ]; then
  [ -x "$CHDQN_BIN" ] || die "CHDQN_BIN=$CHDQN_BIN is not an executable file"
else
  scripts/setup.sh >/dev/null || { echo "run_sweep.sh: setup/build failed (run scripts/setup.sh)" >&2; exit 1; }
fi
chdqn=${CHDQN_BIN:-build/chdqn}

# 2. Plan: checked completely before anything is written.
if [ "$backend" = slurm ]; then
  [ "$mem_given" = 1 ] || plan_args+=(--mem-per-job "$(scripts/slurm_sweep.sh --task-memory "${slurm_args[@]}")")
elif [ "$mem_given" = 0 ]; then
  plan_args+=(--slots "$jobs")
fi
# Who holds a sweep folder's lock: the runner's pid it wrote, and every live process that has the
# lock file open - the runner, or the jobs of a runner that was killed (SIGKILL leaves its jobs
# running, and they hold the lock they inherited until they end).
lock_holders() {
  local lock=$1 want pid p seen=' ' out
  want=$(readlink -f "$lock")
  pid=$(head -c 32 "$lock" 2>/dev/null | tr -dc '0-9')
  out="runner pid ${pid:-unknown}"
  [ -n "$pid" ] && [ ! -d "/proc/$pid" ] && out="$out, which has ended"
  for p in $(find /proc/[0-9]*/fd -maxdepth 1 -lname "$want" 2>/dev/null | cut -d/ -f3); do
    case "$seen" in *" $p "*) continue ;; esac
    seen="$seen$p "
    [ "$p" = "$$" ] || [ "$p" = "$BASHPID" ] && continue
    out="$out; held by pid $p: $(tr '\0' ' ' < "/proc/$p/cmdline" 2>/dev/null | cut -c 1-160)"
  done
  printf '%s' "$out"
}

roots=()   # each sweep's folder, in the order given
lock_fds=()  # and its lock's descriptor
names=()   # and its name
for sweep in "${sweeps[@]}"; do
  plan=$("$chdqn" sweep plan "$sweep" --out "$out" "${plan_args[@]}") || exit 2
  root=$(printf '%s\n' "$plan" | sed -n '1s/^# sweep [^ ]* //p')
  for r in "${roots[@]}"; do [ "$r" != "$root" ] || die "$sweep: sweep folder $root is given twice"; done
  roots+=("$root"); names+=("$(basename "$root")")
done
for i in "${!roots[@]}"; do
  root=${roots[$i]}
  mkdir -p "$root" || die "cannot create $root"
  # One runner per sweep folder, for its whole life: flock is released by the kernel on any
  # exit. On NFS, Linux implements flock with fcntl locks (docs/slurm.md). The lock file gets
  # the runner's pid written into it, so it must be a plain file of its own, not a link to one.
  lock="$root/.lock"
  if [ -L "$lock" ] || { [ -e "$lock" ] && { [ ! -f "$lock" ] || [ "$(stat -c %h "$lock")" != 1 ]; }; }; then
    die "$lock is not a plain file of its own (a symbolic or hard link, or not a file); remove it"
  fi
  exec {lock_fd}>>"$lock" || die "cannot open $lock"
  lock_fds+=("$lock_fd")
  if ! flock -n "$lock_fd"; then
    die "$root is being run by another run_sweep.sh or its jobs ($(lock_holders "$lock")); wait for them or stop them"
  fi
done
for i in "${!roots[@]}"; do   # every lock is held
  root=${roots[$i]}
  # Through the open descriptor (/dev/fd), so the pid goes into the file that is locked.
  printf '%s\n' "$$" > "/dev/fd/${lock_fds[$i]}"
  "$chdqn" sweep plan "${sweeps[$i]}" --out "$out" --write "${plan_args[@]}" > "$root/plan.tsv.tmp" \
    && mv "$root/plan.tsv.tmp" "$root/plan.tsv" || { echo "run_sweep.sh: planning failed" >&2; exit 1; }
  mkdir -p "$root/logs"
done
root=${roots[0]}

if [ "$backend" = slurm ]; then
  exec scripts/slurm_sweep.sh --plan "$root/plan.tsv" --root "$root" --report "$report" "${slurm_args[@]}"
fi

# Columns of plan.tsv by name (chdqn sweep plan documents them): prints the named columns of
# every job line, tab separated.
columns() {
  awk -F'\t' -v want="$1" 'BEGIN { n = split(want, names, ",") }
    /^#/ { next }
    !header { for (i = 1; i <= NF; i++) col[$i] = i; header = 1
              for (j = 1; j <= n; j++) if (!(names[j] in col)) { print "no column " names[j] > "/dev/stderr"; exit 2 }
              next }
    { line = ""; for (j = 1; j <= n; j++) line = line (j > 1 ? "\t" : "") $(col[names[j]]); print line }' "$2"
}

# 3. Run the jobs that are not done, longest first (plan order; across the sweeps of a queue by
# est_seconds, a stable sort), at most $jobs at a time. Each todo line: est_seconds, the
# sweep's index, job, seeds, config. Messages name a job <job>, or <sweep>/<job> in a queue.
todo=()
total=0
for i in "${!roots[@]}"; do
  mapfile -t -O "${#todo[@]}" todo < <(columns est_seconds,job,status,seeds,config "${roots[$i]}/plan.tsv" |
    awk -F'\t' -v OFS='\t' -v i="$i" '$3 != "done" { print $1, i, $2, $4, $5 }')
  total=$((total + $(columns job "${roots[$i]}/plan.tsv" | wc -l)))
done
if [ ${#todo[@]} -gt 1 ]; then mapfile -t todo < <(printf '%s\n' "${todo[@]}" | LC_ALL=C sort -t $'\t' -k1,1gr -s); fi
queue=$(IFS=,; printf '%s' "${names[*]}")   # the sweeps this session runs together
already=$((total - ${#todo[@]}))
if [ ${#roots[@]} = 1 ]; then
  echo "sweep ${names[0]}: $total jobs, $already already done, ${#todo[@]} to run, $jobs at a time -> $root"
else
  echo "sweeps ${names[*]} as one queue: $total jobs, $already already done, ${#todo[@]} to run, $jobs at a time -> $(dirname "$root")"
fi
# The ETA of the whole queue: one plan with every sweep's jobs (`chdqn sweep eta` reads the run
# folders it names; the status columns it does not use).
eta_plan=${roots[0]}/plan.tsv
if [ ${#roots[@]} -gt 1 ]; then
  eta_plan=$(mktemp "${TMPDIR:-/tmp}/chdqn-queue-plan.XXXXXX") || die "cannot create a temporary file"
  trap 'rm -f "$eta_plan"' EXIT
  { head -n 2 "${roots[0]}/plan.tsv"; for r in "${roots[@]}"; do tail -n +3 "$r/plan.tsv"; done; } > "$eta_plan"
fi

declare -A pid_job=()   # pid -> job name
declare -A pid_log=()   # pid -> its log
declare -A pid_sweep=() # pid -> its sweep's index
sweep_todo=() sweep_ok=() sweep_failed=() sweep_interrupted=()   # job counts by sweep index
for i in "${!roots[@]}"; do sweep_todo[i]=0 sweep_ok[i]=0 sweep_failed[i]=0 sweep_interrupted[i]=0; done
for line in "${todo[@]}"; do IFS=$'\t' read -r _ i _ <<< "$line"; sweep_todo[$i]=$((sweep_todo[$i] + 1)); done
failed=()
interrupted=()
done_count=$already
start=$EPOCHSECONDS
stopping=0
log_of() { printf '%s/logs/%s.log' "$1" "$(printf '%s' "$2" | tr '/#' '__')"; }  # root, job

# The ETA comes from `chdqn sweep eta` (no LibTorch: 0.075 core-seconds a call on an 825-run
# plan, reading each run's curve, docs/performance.md; taken from the jobs it shares the cores
# with). It is recomputed when a job has ended (at most once a minute) or every 5 minutes, and
# counted down in between.
eta_s=''; eta_at=0; eta_ended=-1
format_eta() {  # seconds -> ~1h05m / ~4m07s, as format_eta in src/config/sweep_progress.cpp
  if [ "$1" -ge 3600 ]; then printf '~%dh%02dm' $(($1 / 3600)) $(($1 % 3600 / 60))
  else printf '~%dm%02ds' $(($1 / 60)) $(($1 % 60)); fi
}
show_progress() {  # show_progress [fresh]: one progress line; "fresh" recomputes the ETA
  local now=$EPOCHSECONDS eta='?' left
  local ended=$((done_count + ${#failed[@]} + ${#interrupted[@]})) elapsed=$((now - start))
  if [ "${1:-}" = fresh ] || [ $((now - eta_at)) -ge 300 ] ||
     { [ "$ended" != "$eta_ended" ] && [ $((now - eta_at)) -ge 60 ]; }; then
    eta_s=$("$chdqn" sweep eta "$eta_plan" --slots "$jobs" --seconds 2>/dev/null) || eta_s=''
    eta_at=$now; eta_ended=$ended
  fi
  case "$eta_s" in
    ''|*[!0-9]*) ;;
    *) left=$((eta_s - (now - eta_at))); eta=$(format_eta $((left > 0 ? left : 0))) ;;
  esac
  printf '[%(%H:%M:%S)T] jobs: %d done, %d running, %d failed, %d interrupted, %d total | elapsed %dm%02ds | ETA %s\n' \
    "$now" "$done_count" "${#pid_job[@]}" "${#failed[@]}" "${#interrupted[@]}" "$total" \
    $((elapsed / 60)) $((elapsed % 60)) "$eta"
}

reap() {  # collect finished jobs
  local pid rc job log i
  for pid in "${!pid_job[@]}"; do
    if ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid"; rc=$?
      job=${pid_job[$pid]}; log=${pid_log[$pid]}; i=${pid_sweep[$pid]}
      unset "pid_job[$pid]" "pid_log[$pid]" "pid_sweep[$pid]"
      case "$rc" in
        0) done_count=$((done_count + 1)); sweep_ok[$i]=$((sweep_ok[$i] + 1)) ;;
        3) interrupted+=("$job (log $log)"); sweep_interrupted[$i]=$((sweep_interrupted[$i] + 1))
           echo "job $job interrupted (resume by rerunning this command)" ;;
        *) failed+=("$job (exit $rc, log $log)"); sweep_failed[$i]=$((sweep_failed[$i] + 1))
           echo "job $job FAILED with exit $rc: see $log" ;;
      esac
    fi
  done
}

stop_all() {  # SIGINT/SIGTERM/SIGHUP: the jobs checkpoint and stop; no new job starts
  stopping=1
  echo "run_sweep.sh: stopping; running jobs checkpoint and can be resumed by rerunning"
  for pid in "${!pid_job[@]}"; do kill -TERM "$pid" 2>/dev/null; done
}
trap stop_all INT TERM HUP

last_progress=0
for line in "${todo[@]}"; do
  IFS=$'\t' read -r _ i job seeds config <<< "$line"
  while [ "${#pid_job[@]}" -ge "$jobs" ] && [ "$stopping" = 0 ]; do
    sleep 0.5; reap   # a slot is idle from a job's end to the next tick
    now=$EPOCHSECONDS
    if [ $((now - last_progress)) -ge 15 ]; then show_progress; last_progress=$now; fi
  done
  [ "$stopping" = 1 ] && break
  log=$(log_of "${roots[$i]}" "$job")
  [ ${#roots[@]} -gt 1 ] && job="${names[$i]}/$job"
  # The job inherits the sweep locks' descriptors: if this runner is killed (SIGKILL), its
  # jobs go on, and hold the sweep until they end; the next runner is refused naming them.
  "$chdqn" train --config "$config" --seeds "$seeds" --resume --quiet > "$log" 2>&1 &
  pid_job[$!]=$job; pid_log[$!]=$log; pid_sweep[$!]=$i
done
while [ "${#pid_job[@]}" -gt 0 ]; do
  sleep 0.5; reap
  now=$EPOCHSECONDS
  if [ $((now - last_progress)) -ge 15 ]; then show_progress; last_progress=$now; fi
done
trap - INT TERM HUP
for r in "${roots[@]}"; do
  "$chdqn" sweep status "$r/plan.tsv" --update || echo "run_sweep.sh: cannot refresh $r/plan.tsv" >&2
done
show_progress fresh
elapsed=$((EPOCHSECONDS - start))
not_run=$(( ${#todo[@]} - done_count + already - ${#failed[@]} - ${#interrupted[@]} ))
summary="$queue: $((done_count - already)) of ${#todo[@]} job(s) completed in $((elapsed / 60))m$((elapsed % 60))s"
[ ${#roots[@]} = 1 ] && summary="sweep $summary"
[ ${#failed[@]} -gt 0 ] && summary="$summary, ${#failed[@]} failed"
[ ${#interrupted[@]} -gt 0 ] && summary="$summary, ${#interrupted[@]} interrupted"
[ "$not_run" -gt 0 ] && summary="$summary, $not_run not started"
echo "$summary"
# Each sweep's compute record, one line per runner session (scripts/study_compute.py reads it):
# wall time here, core time from the runs' summary.json. The sweeps of one queue get the same
# session (start, end, wall time, queue) and each its own job counts; study_compute.py counts
# the session's wall time once.
header=$'started_utc\tended_utc\twall_s\tslots\tcompleted\tfailed\tinterrupted\tnot_started\tchdqn\tcpu\tqueue'
started=$(date -u -d "@$start" +%Y-%m-%dT%H:%M:%SZ)
ended=$(date -u +%Y-%m-%dT%H:%M:%SZ)
version=$("$chdqn" --version 2>/dev/null | tr '\t' ' ')
cpu="$(nproc) x $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1 | tr '\t' ' ')"
for i in "${!roots[@]}"; do
  history="${roots[$i]}/sessions.tsv"
  if [ -s "$history" ] && [ "$(head -n 1 "$history")" != "$header" ]; then
    # From before the queue column: each of those sessions ran this sweep alone.
    awk -v OFS='\t' -v h="$header" -v q="${names[$i]}" 'NR == 1 { print h; next } { print $0, q }' \
      "$history" > "$history.tmp" && mv "$history.tmp" "$history" \
      || echo "run_sweep.sh: cannot add the queue column to $history" >&2
  fi
  [ -s "$history" ] || printf '%s\n' "$header" > "$history"
  n_run=$(( sweep_todo[$i] - sweep_ok[$i] - sweep_failed[$i] - sweep_interrupted[$i] ))
  printf '%s\t%s\t%d\t%d\t%d\t%d\t%d\t%d\t%s\t%s\t%s\n' "$started" "$ended" "$elapsed" "$jobs" \
    "${sweep_ok[$i]}" "${sweep_failed[$i]}" "${sweep_interrupted[$i]}" "$n_run" "$version" "$cpu" \
    "$queue" >> "$history" || echo "run_sweep.sh: cannot append to $history" >&2
done

# 4. Figures and tables (also for a partial sweep: the report lists what is missing).
status=0
if [ "$report" = 1 ] && [ "$stopping" = 0 ]; then
  for r in "${roots[@]}"; do
    /usr/bin/python3 scripts/report.py "$r" || { echo "run_sweep.sh: report of $r failed" >&2; status=1; }
  done
fi
if [ ${#failed[@]} -gt 0 ]; then
  echo "run_sweep.sh: ${#failed[@]} job(s) failed:"
  printf '  %s\n' "${failed[@]}"
  exit 1
fi
if [ ${#interrupted[@]} -gt 0 ] || [ "$stopping" = 1 ]; then
  echo "run_sweep.sh: interrupted; rerun the same command to resume:"
  printf '  %s\n' "${interrupted[@]}"
  exit 3
fi
exit $status
}
main "$@"
