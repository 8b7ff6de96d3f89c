#!/usr/bin/env bash
# experiments/run_sweep.sh as a lab uses it ([RUNS] item 5 and the sweep lock of item 1):
#   1. bad input - --jobs without a value, an unknown backend, --seeds 0 / -3, a slurm option
#      with the local backend - exits 2 before anything is written;
#   2. a relative sweep path is relative to the caller's directory;
#   3. a second runner on the same sweep folder is refused (exit 2, naming the holder's pid)
#      while the first finishes with correct curves;
#   4. a job interrupted by SIGTERM, or by SIGINT while the runner ignores SIGINT, makes the
#      runner exit 3 and name it; rerunning resumes it to the curve of an uninterrupted run;
#   5. (on 4a's interrupted sweep) `chdqn sweep status` and `chdqn sweep eta` run without
#      LibTorch (chdqn-follow) and print what chdqn-torch prints; a copy of the binary without
#      chdqn-follow runs them in chdqn-torch.
set -uo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
out=$(mktemp -d /tmp/chdqn-runner-test.XXXXXX)
trap 'pkill -TERM -f "$out" 2>/dev/null; sleep 1; rm -rf "$out" "$repo/tests/rel2"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
runner=experiments/run_sweep.sh
tiny=tests/data/sweeps/tiny.yaml

# 1. Bad input: exit 2, nothing written.
for args in "--jobs" "--backend foo" "--seeds 0" "--seeds -3" "--out" "--partition ci" "--pack 0"; do
  # shellcheck disable=SC2086
  $runner $tiny --out "$out/bad" --no-report $args > "$out/bad.log" 2>&1
  rc=$?
  [ "$rc" = 2 ] || { cat "$out/bad.log"; fail "'$args' exited $rc, not 2"; }
  [ ! -e "$out/bad" ] || fail "'$args' wrote $(find "$out/bad" | head -n 3)"
  grep -q -v "unbound variable" "$out/bad.log" || fail "'$args': $(cat "$out/bad.log")"
done
echo "bad input: ok"

# 2. A relative path from another directory.
(cd tests && "$repo/$runner" data/sweeps/tiny.yaml --out "$out/rel" --no-report --seeds 1 > "$out/rel.log" 2>&1) \
  || { cat "$out/rel.log"; fail "relative sweep path"; }
[ -f "$out/rel/tiny/cartpole/mlp/seed0/summary.json" ] || fail "relative sweep did not run"
(cd tests && "$repo/$runner" ../tests/data/sweeps/tiny.yaml --out rel2 --no-report --seeds 1 > "$out/rel2.log" 2>&1) \
  || { cat "$out/rel2.log"; fail "relative --out"; }
[ -f tests/rel2/tiny/plan.tsv ] || fail "--out was not taken relative to the caller"
rm -rf tests/rel2
echo "relative paths: ok"

# 3. Two runners, one sweep folder.
$runner tests/data/sweeps/preempt.yaml --out "$out/two" --no-report > "$out/first.log" 2>&1 &
first=$!
for _ in $(seq 600); do [ -f "$out/two/preempt/cartpole/cheb4/seed0/curve.csv" ] && break; sleep 0.1; done
$runner tests/data/sweeps/preempt.yaml --out "$out/two" --no-report > "$out/second.log" 2>&1
rc=$?
[ "$rc" = 2 ] || { cat "$out/second.log"; fail "the second runner exited $rc, not 2"; }
grep -q "is being run by another run_sweep.sh or its jobs (runner pid $first" "$out/second.log" || { cat "$out/second.log"; fail "no holder pid"; }

# 4a. SIGTERM to the first runner's trainer: the runner exits 3 and names the job.
pid=$(pgrep -f "chdqn train --config $out/two/preempt/cartpole/cheb4/job.yaml" | head -n 1)
[ -n "$pid" ] || fail "no trainer found"
for _ in $(seq 600); do [ -f "$out/two/preempt/cartpole/cheb4/seed0/checkpoint.pt" ] && break; sleep 0.1; done
kill -TERM "$pid"
wait "$first"; rc=$?
[ "$rc" = 3 ] || { cat "$out/first.log"; fail "an interrupted job must make the runner exit 3 (got $rc)"; }
grep -q "interrupted" "$out/first.log" && grep -q "cartpole/cheb4" "$out/first.log" || { cat "$out/first.log"; fail "the interrupted job is not named"; }

# 5. The runner's ETA and status commands: the launcher runs chdqn-follow, which does not load
# LibTorch (the dynamic loader's own log says which libraries a command loads), and its answers
# are chdqn-torch's.
bin=${CHDQN_BIN:-build/chdqn}
follow=$(dirname "$bin")/chdqn-follow
torch=$(dirname "$bin")/chdqn-torch
[ -x "$follow" ] || fail "no $follow next to $bin"
plan=$out/two/preempt/plan.tsv
loaded=$(LD_DEBUG=libs "$bin" sweep eta "$plan" 2>&1 >/dev/null)
! grep -q libtorch <<< "$loaded" || fail "chdqn sweep eta loads LibTorch"
loaded=$(LD_DEBUG=libs "$bin" sweep status "$plan" 2>&1 >/dev/null)
! grep -q libtorch <<< "$loaded" || fail "chdqn sweep status loads LibTorch"
loaded=$(LD_DEBUG=libs "$bin" --version 2>&1 >/dev/null)
grep -q libtorch <<< "$loaded" || fail "the loader's log does not show LibTorch for chdqn --version (check is blind)"
for cmd in "eta $plan --slots 2" "eta $plan --seconds" "status $plan"; do
  # shellcheck disable=SC2086
  a=$("$bin" sweep $cmd 2>&1); b=$("$torch" sweep $cmd 2>&1)
  [ -n "$a" ] && [ "$a" = "$b" ] || fail "chdqn sweep $cmd: '$a' vs chdqn-torch '$b'"
done
grep -q "interrupted" <<< "$("$bin" sweep status "$plan")" || fail "status does not show the interrupted run"
"$bin" sweep eta "$out/no-such-plan.tsv" > /dev/null 2>&1; rc=$?
[ "$rc" = 2 ] || fail "sweep eta on a missing plan exited $rc, not 2"
mkdir -p "$out/copy" && cp "$bin" "$out/copy/chdqn" && ln -s "$(cd "$(dirname "$torch")" && pwd)/chdqn-torch" "$out/copy/chdqn-torch"
[ "$("$out/copy/chdqn" sweep eta "$plan" --seconds 2>&1)" = "$("$torch" sweep eta "$plan" --seconds 2>&1)" ] \
  || fail "a copy without chdqn-follow: sweep eta"
echo "sweep status and eta without LibTorch: ok"

# 4b. The same with SIGINT, while the runner itself ignores SIGINT (as in a background job).
(trap '' INT; exec $runner tests/data/sweeps/preempt.yaml --out "$out/two" --no-report > "$out/third.log" 2>&1) &
third=$!
for _ in $(seq 300); do
  pid=$(pgrep -f "chdqn train --config $out/two/preempt/cartpole/cheb4/job.yaml" | head -n 1)
  [ -n "$pid" ] && break; sleep 0.1
done
[ -n "$pid" ] || fail "the resumed trainer did not start"
sleep 2
kill -INT "$pid"
wait "$third"; rc=$?
[ "$rc" = 3 ] || { cat "$out/third.log"; fail "SIGINT to a job while the runner ignores SIGINT: exit $rc, not 3"; }

# Resume to the end: the curve equals an uninterrupted run's.
$runner tests/data/sweeps/preempt.yaml --out "$out/two" --no-report > "$out/fourth.log" 2>&1 || { cat "$out/fourth.log"; fail "resume"; }
build/chdqn train --config "$out/two/preempt/cartpole/cheb4/job.yaml" --seeds 0 --out "$out/solo" --quiet > /dev/null 2>&1 \
  || fail "the reference run"
cmp -s <(sed 's/,[^,]*$//' "$out/two/preempt/cartpole/cheb4/seed0/curve.csv") \
       <(sed 's/,[^,]*$//' "$out/solo/cartpole/cheb4/seed0/curve.csv") || fail "the resumed curve differs from an uninterrupted run"
echo "runner lock, interrupts and resume: ok"

# 6. A sweep folder's .lock that is a link is refused and its target left alone; a
#    runner killed with SIGKILL leaves its job running, and the next runner is refused naming
#    that live job (not only the dead runner), then resumes once the job has ended; SIGHUP to a
#    runner stops it like SIGTERM (exit 3).
mkdir -p "$out/sym/tiny"; printf 'precious\n' > "$out/victim"; ln -s "$out/victim" "$out/sym/tiny/.lock"
$runner $tiny --out "$out/sym" --no-report > "$out/sym.log" 2>&1; rc=$?
[ "$rc" = 2 ] || { cat "$out/sym.log"; fail "a symlinked sweep lock: exit $rc, not 2"; }
[ "$(cat "$out/victim")" = precious ] || fail "the sweep lock's symlink target was overwritten"
grep -q "not a plain file of its own" "$out/sym.log" || { cat "$out/sym.log"; fail "the link is not named"; }

$runner tests/data/sweeps/preempt.yaml --out "$out/kill" --no-report > "$out/kill1.log" 2>&1 &
killed=$!
job=''
for _ in $(seq 600); do
  job=$(pgrep -f "chdqn train --config $out/kill/preempt/cartpole/cheb4/job.yaml" | head -n 1)
  [ -n "$job" ] && break; sleep 0.1
done
[ -n "$job" ] || fail "the job of the runner to kill did not start"
kill -KILL "$killed"; wait "$killed" 2>/dev/null
kill -0 "$job" 2>/dev/null || fail "the job ended with its runner (the test needs it alive)"
$runner tests/data/sweeps/preempt.yaml --out "$out/kill" --no-report > "$out/kill2.log" 2>&1; rc=$?
[ "$rc" = 2 ] || { cat "$out/kill2.log"; fail "a runner while a killed runner's job lives: exit $rc, not 2"; }
grep -q "runner pid $killed, which has ended; held by pid $job: .*chdqn train" "$out/kill2.log" \
  || { cat "$out/kill2.log"; fail "the live job is not named"; }
kill -TERM "$job"
for _ in $(seq 600); do kill -0 "$job" 2>/dev/null || break; sleep 0.1; done
! kill -0 "$job" 2>/dev/null || fail "the orphaned job did not stop on SIGTERM"
$runner tests/data/sweeps/preempt.yaml --out "$out/kill" --no-report > "$out/kill3.log" 2>&1 \
  || { cat "$out/kill3.log"; fail "the sweep did not resume after the orphaned job ended"; }
cmp -s <(sed 's/,[^,]*$//' "$out/kill/preempt/cartpole/cheb4/seed0/curve.csv") \
       <(sed 's/,[^,]*$//' "$out/solo/cartpole/cheb4/seed0/curve.csv") || fail "the resumed curve differs"

$runner tests/data/sweeps/preempt.yaml --out "$out/hup" --no-report > "$out/hup.log" 2>&1 &
hup=$!
for _ in $(seq 600); do [ -f "$out/hup/preempt/cartpole/cheb4/seed0/checkpoint.pt" ] && break; sleep 0.1; done
kill -HUP "$hup"
wait "$hup"; rc=$?
[ "$rc" = 3 ] || { cat "$out/hup.log"; fail "SIGHUP to the runner: exit $rc, not 3"; }
echo "sweep lock links, a killed runner's live job, SIGHUP: ok"
