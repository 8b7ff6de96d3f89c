#!/usr/bin/env bash
# scripts/bench_memory.sh: peak resident memory (/usr/bin/time -v) of one training run and of a
# population of 8, CartPole Ch-DQN N=4, beside the replay memory's preallocated size.
#   scripts/bench_memory.sh [--steps N]
# Prints: PEAK_RSS_MB K=1 <MB> / PEAK_RSS_MB K=8 <MB> / REPLAY_MB per member <MB> (MB here: MiB,
# 2^20 bytes; summary.json's replay_bytes 8,650,000 prints as 8.2)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=5000
[ "${1:-}" = --steps ] && steps="$2"
[ -x build/chdqn ] || scripts/setup.sh >/dev/null
tmp=$(mktemp -d /tmp/chdqn-mem.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
for k in 1 8; do
  /usr/bin/time -v build/chdqn train --config experiments/configs/cartpole.yaml --out "$tmp/k$k" \
    --quiet --seeds "0-$((k - 1))" --set budget.episodes=0 --set budget.steps="$steps" \
    --set network.basis=chebyshev --set network.model=cheb4 --set evaluation.episodes=0 \
    > /dev/null 2> "$tmp/time$k.txt"
  kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp/time$k.txt")
  awk -v kb="$kb" -v k="$k" 'BEGIN {printf "PEAK_RSS_MB K=%d %.1f\n", k, kb / 1024}'
done
bytes=$(grep '"replay_bytes"' "$tmp/k1/cartpole/cheb4/seed0/summary.json" | tr -dc '0-9')
awk -v b="$bytes" 'BEGIN {printf "REPLAY_MB per member %.1f\n", b / 1048576}'
