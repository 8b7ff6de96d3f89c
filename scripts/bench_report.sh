#!/usr/bin/env bash
# scripts/bench_report.sh: time scripts/report.py on synthetic sweeps (scripts/synth_runs.py).
#
#   scripts/bench_report.sh [--seeds "10 100 1000"] [--dir DIR] [--repeats N] [--jobs N]
#                           [--baseline REV] [--weights] [--shape paper|v2]
#
# --shape v2: sweeps shaped like the v2 study (synth_runs.py --shape v2: 4 envs x 7-8 models,
# 31 cells, step budgets, 10 fixed-step evaluation points), judged by
# experiments/protocol_v2.yaml; default paper (experiments/paper_results.yaml).
# For each size (seeds per cell; 3 envs x 4 models, so 120 / 1,200 / 12,000 runs by default) the
# sweep is generated once into DIR (default /tmp/chdqn-bench-report; kept for the next call),
# then, N times in a row (--repeats, default 1):
#   cold        no .cell_cache.json, no .stats_cache.json, no report: every file read and
#               parsed, every bootstrap computed, every figure drawn
#   warm        the same command again, nothing changed
#   new-runs    5 runs of one cell added since the last report (moved aside, reported, moved
#               back): that cell is re-read, its bootstraps and its env's figures redone
#   aggregate   scripts/aggregate.py (from the caches), then report.py --from-aggregates with
#               --no-cache (its statistics computed afresh)
#   baseline    with --baseline REV: the report of commit REV's scripts, run before `cold` in
#               each repeat (paired, interleaved) under `ulimit -v 8 GB`, so that a report that
#               cannot fit (REV's exact p-values at 1,000 runs per cell ask for 22 GiB) fails
#               with a MemoryError instead of taking the machine down
# Each line: size, case, wall s, CPU s (user + sys, workers included), peak RSS (the largest
# process), exit status; the load average before each repeat. No speed target is asserted
# here or in any test: docs/performance.md ("Report at scale") records what was measured.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
seeds="10 100 1000"
dir=/tmp/chdqn-bench-report
repeats=1
jobs=""                      # report.py's default unless --jobs N
baseline=""
weights=""
shape=paper
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --dir) dir="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --baseline) baseline="$2"; shift 2 ;;
    --weights) weights="--weights"; shift ;;
    --shape) shape="$2"; shift 2 ;;
    *) echo "bench_report.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
py=/usr/bin/python3
case "$shape" in
  paper) paper="$repo/experiments/paper_results.yaml"; cells=12; prefix=synth ;;
  v2) paper="$repo/experiments/protocol_v2.yaml"; cells=31; prefix=synthv2- ;;
  *) echo "bench_report.sh: --shape paper or v2, not $shape" >&2; exit 2 ;;
esac
mkdir -p "$dir"
if [ -n "$baseline" ]; then
  base="$dir/baseline-$baseline"
  mkdir -p "$base"
  # the whole scripts/ folder of REV: its report.py imports whatever modules it had then
  git archive "$baseline" scripts | tar -x -C "$base" --strip-components=1
fi

# measure LABEL CMD...: runs CMD under /usr/bin/time, prints one line
measure() {
  local size=$1 label=$2; shift 2
  local t="$dir/time.txt" rc=0
  /usr/bin/time -f "%e %U %S %M" -o "$t" "$@" > "$dir/last.log" 2>&1 || rc=$?
  read -r wall user sys rss < <(tail -n 1 "$t")
  local cpu
  cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.1f", u + s }')
  printf "%-7s %-10s wall %7.1f s  CPU %7s s  peak RSS %5d MB  exit %d\n" \
    "$size" "$label" "$wall" "$cpu" $((rss / 1024)) "$rc"
  if [ "$rc" != 0 ]; then grep -m1 -E "Error|error" "$dir/last.log" | sed 's/^/        /' || true; fi
}

clear_caches() {
  find "$1" \( -name .cell_cache.json -o -name .stats_cache.json \) -delete
  rm -rf "$1/report" "$1/aggregate" "$1/report-aggregate" "$1/report-baseline"
}

echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), $(uname -sr); python $($py -c 'import sys, numpy, scipy; print(sys.version.split()[0], "numpy", numpy.__version__, "scipy", scipy.__version__)')"
echo "report: $(git log -1 --format='%h %s' | cut -c1-70); ${jobs:+--jobs $jobs}"
for n in $seeds; do
  root="$dir/$prefix$n"
  size=$((n * cells))
  if [ ! -f "$root/plan.tsv" ]; then
    echo "generating $size synthetic runs into $root"
    $py scripts/synth_runs.py "$root" --seeds "$n" --shape "$shape" --jobs "$(nproc)" $weights > /dev/null
  fi
  find "$root" -name "*.csv" -exec cat {} + > /dev/null   # the page cache warm for every measurement
  echo "$size runs: $(du -sh "$root" | cut -f1), $(find "$root" -type f | wc -l) files"
  for ((rep = 1; rep <= repeats; rep++)); do
    echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
    clear_caches "$root"
    if [ -n "$baseline" ]; then
      measure "$size" baseline bash -c "ulimit -v 8000000; exec $py $base/report.py $root --out $root/report-baseline --paper $paper"
    fi
    measure "$size" cold $py scripts/report.py "$root" --paper "$paper" ${jobs:+--jobs "$jobs"}
    measure "$size" warm $py scripts/report.py "$root" --paper "$paper" ${jobs:+--jobs "$jobs"}
    aside="$dir/aside"
    rm -rf "$aside" && mkdir -p "$aside"
    for s in 1 2 3 4 5; do mv "$root/cartpole/mlp/seed$s" "$aside/"; done
    $py scripts/report.py "$root" --paper "$paper" ${jobs:+--jobs "$jobs"} > /dev/null
    for s in 1 2 3 4 5; do mv "$aside/seed$s" "$root/cartpole/mlp/"; done
    measure "$size" new-runs $py scripts/report.py "$root" --paper "$paper" ${jobs:+--jobs "$jobs"}
    measure "$size" aggregate $py scripts/aggregate.py "$root" ${jobs:+--jobs "$jobs"}
    measure "$size" from-agg $py scripts/report.py "$root" --paper "$paper" --from-aggregates --no-cache \
      --out "$root/report-aggregate" ${jobs:+--jobs "$jobs"}
    if diff -rq "$root/report" "$root/report-aggregate" > /dev/null; then
      echo "        report from the aggregates: byte-identical to the report from the run folders"
    else
      echo "        report from the aggregates DIFFERS from the report from the run folders" >&2
    fi
  done
done
