#!/usr/bin/env bash
# scripts/bench_vs_pytorch.sh: training speed of chdqn beside the Python + PyTorch DQN a
# researcher would otherwise run (../shared/bench/pytorch_dqn_reference.py, CleanRL-style), on
# the same settings, in the same invocation, one thread each:
#   CartPole-v1, 20,000 env steps, one gradient step per env step, batch 64, replay 50,000,
#   target copy every 500 steps, learning starts at 1,000, lr 2.5e-4, epsilon 1 -> 0.05 over
#   the first 10,000 steps, MLP 4-64-64-2 and Ch-DQN N=4 (bounds 2.4, 3.0, 0.2095, 3.5).
# Output, one result per line (other tools parse these):
#   SPS pytorch mlp 767.0
#   SPS chdqn mlp 4100.5
#   RATIO mlp 5.35
# (and the same for cheb4). SPS = env steps per second of the training loop, including action
# selection, replay and training, excluding process start-up, as the reference measures it.
#
#   scripts/bench_vs_pytorch.sh [--steps N] [--reference PATH] [--repeats R]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=20000
repeats=1
reference=../shared/bench/pytorch_dqn_reference.py
while [ $# -gt 0 ]; do
  case "$1" in
    --steps) steps="$2"; shift ;;
    --reference) reference="$2"; shift ;;
    --repeats) repeats="$2"; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "bench_vs_pytorch.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
[ -f "$reference" ] || { echo "bench_vs_pytorch.sh: reference not found: $reference" >&2; exit 2; }
[ -x build/chdqn ] || scripts/setup.sh >/dev/null
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
tmp=$(mktemp -d /tmp/chdqn-vs-pytorch.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

for model in mlp cheb4; do
  cheb=0; basis=none; degree=4
  if [ "$model" = cheb4 ]; then cheb=4; basis=chebyshev; fi
  py=(); cx=()
  for r in $(seq "$repeats"); do
    args=(--total-timesteps "$steps" --threads 1)
    [ "$cheb" -gt 0 ] && args+=(--cheb "$cheb")
    sps=$(/usr/bin/python3 "$reference" "${args[@]}" | awk '/^SPS:/ {print $2}')
    py+=("$sps")
    build/chdqn train --config experiments/configs/cartpole.yaml --out "$tmp/r$r" --quiet --overwrite \
      --set budget.episodes=0 --set budget.steps="$steps" --set dqn.learning_rate=2.5e-4 \
      --set dqn.learning_starts=1000 --set exploration.decay_steps=$((steps / 2)) \
      --set evaluation.episodes=0 --set checkpoint.every_episodes=0 --set threads=1 \
      --set network.model=$model --set network.basis=$basis --set network.degree=$degree \
      --set 'normalizer.low=[-2.4, -3.0, -0.2095, -3.5]' --set 'normalizer.high=[2.4, 3.0, 0.2095, 3.5]' \
      > /dev/null
    cx+=("$(grep '"steps_per_s"' "$tmp/r$r/cartpole/$model/seed0/summary.json" | tr -dc '0-9.')")
  done
  p=$(printf '%s\n' "${py[@]}" | median)
  c=$(printf '%s\n' "${cx[@]}" | median)
  printf 'SPS pytorch %s %.1f\n' "$model" "$p"
  printf 'SPS chdqn %s %.1f\n' "$model" "$c"
  awk -v c="$c" -v p="$p" -v m="$model" 'BEGIN {printf "RATIO %s %.2f\n", m, c / p}'
done
