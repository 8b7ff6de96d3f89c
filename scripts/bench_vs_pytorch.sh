#!/usr/bin/env bash
# scripts/bench_vs_pytorch.sh: training speed of chdqn beside the Python + PyTorch DQN a
# researcher would otherwise run (scripts/bench/dqn_reference.py, CleanRL-style, part of this
# repository), on the same settings, in the same invocation, one thread each:
#   CartPole-v1, 20,000 env steps, one gradient step per env step, batch 64, replay 50,000,
#   target copy every 500 steps, learning starts at 1,000, lr 2.5e-4, epsilon 1 -> 0.05 over
#   the first 10,000 steps, MLP 4-64-64-2 and Ch-DQN N=4 (chdqn's normaliser bounds).
# The runs are interleaved (each repeat runs Python, then chdqn, for every model in turn), so
# the machine's drift hits both sides alike; each side's SPS is the median of its R runs.
# Output, one result per line (other tools parse these):
#   SPS pytorch mlp 1927.5
#   SPS chdqn mlp 5414.1
#   RATIO mlp 2.81                 median chdqn SPS / median Python SPS
#   PAIRS mlp 2.70 2.81 3.02       chdqn / Python within each interleaved pair
# (and the same for cheb4). SPS = env steps per second of the training loop (acting, env step,
# replay, training), excluding process start-up, as both programs measure it. chdqn runs with
# the config's network.implementation (fast); --chdqn-set network.implementation=reference
# measures the reference implementation (the same curves, bit for bit).
# --fast-path also runs `chdqn bench --network-e2e` after each pair and reports, per model,
#   SPS chdqn-fast-trainer <model> <sps>   train() with network.implementation fast
#   SPS chdqn-fast-loop <model> <sps>      a bare training loop (no run folder, logging or
#                                          evaluation) making the same per-step network calls
#                                          (features_into, greedy_actions, max_q, regress);
#                                          RATIO_FAST_LOOP <model> against Python (medians),
#                                          PAIRS_FAST_LOOP within each repeat
# Optional cross-check: another Python reference, run beside the first and reported as
# "SPS shared <model> <sps>" (not in RATIO). It is --cross-check PATH, by default
# ../shared/bench/pytorch_dqn_reference.py, an older reference in a sibling directory of the
# checkout: outside this repository, so in a clone it is absent and skipped.
#
#   scripts/bench_vs_pytorch.sh [--steps N] [--repeats R] [--models "mlp cheb4"] [--fast-path]
#                               [--reference PATH] [--cross-check PATH | --no-cross-check]
#                               [--chdqn-set KEY=VALUE]...   (extra `chdqn train --set`s)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=20000
repeats=1
models="mlp cheb4"
fast_path=0
reference=scripts/bench/dqn_reference.py
cross_check=../shared/bench/pytorch_dqn_reference.py
chdqn_sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --steps) steps="$2"; shift ;;
    --repeats) repeats="$2"; shift ;;
    --models) models="$2"; shift ;;
    --fast-path) fast_path=1 ;;
    --reference) reference="$2"; shift ;;
    --cross-check) cross_check="$2"; shift ;;
    --no-cross-check) cross_check="" ;;
    --chdqn-set) chdqn_sets+=(--set "$2"); shift ;;
    -h|--help) sed -n '2,33p' "$0"; exit 0 ;;
    *) echo "bench_vs_pytorch.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
[ -f "$reference" ] || { echo "bench_vs_pytorch.sh: reference not found: $reference" >&2; exit 2; }
/usr/bin/python3 -c 'import torch, numpy' 2>/dev/null || {
  echo "bench_vs_pytorch.sh: /usr/bin/python3 needs torch and numpy (scripts/setup.sh installs" \
    "python3-torch)" >&2
  exit 2
}
for model in $models; do
  case "$model" in
    mlp|cheb[0-9]*) ;;
    *) echo "bench_vs_pytorch.sh: unknown model '$model' (mlp, cheb<N>)" >&2; exit 2 ;;
  esac
done
[ -n "$cross_check" ] && [ ! -f "$cross_check" ] && cross_check=""
[ -x build/chdqn ] || scripts/setup.sh >/dev/null
# One thread each. OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are left as the machine sets them.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
tmp=$(mktemp -d /tmp/chdqn-vs-pytorch.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
python_sps() { /usr/bin/python3 "$@" | awk '/^SPS:/ {print $2}'; }

declare -A py cx sh pairs fast_trainer fast_loop fast_pairs
for r in $(seq "$repeats"); do
  for model in $models; do
    py_args=(--total-timesteps "$steps" --threads 1)
    basis=none
    degree=4
    if [ "$model" != mlp ]; then
      degree=${model#cheb}
      basis=chebyshev
      py_args+=(--cheb "$degree")
    fi
    p=$(python_sps "$reference" "${py_args[@]}")
    build/chdqn train --config experiments/configs/cartpole.yaml --out "$tmp/r$r" --quiet \
      --overwrite --set budget.episodes=0 --set budget.steps="$steps" \
      --set dqn.learning_rate=2.5e-4 --set dqn.learning_starts=1000 \
      --set exploration.decay_steps=$((steps / 2)) --set evaluation.episodes=0 \
      --set checkpoint.every_episodes=0 --set threads=1 --set network.model="$model" \
      --set network.basis=$basis --set network.degree="$degree" "${chdqn_sets[@]}" > /dev/null
    c=$(grep '"steps_per_s"' "$tmp/r$r/cartpole/$model/seed0/summary.json" | tr -dc '0-9.')
    py[$model]+="$p "
    cx[$model]+="$c "
    pairs[$model]+="$(awk -v c="$c" -v p="$p" 'BEGIN {printf "%.2f", c / p}') "
    if [ -n "$cross_check" ]; then sh[$model]+="$(python_sps "$cross_check" "${py_args[@]}") "; fi
    if [ "$fast_path" = 1 ]; then
      build/chdqn bench --network-e2e --models "$model" --network-repeats 1 --e2e-steps "$steps" \
        > "$tmp/bench.txt"
      ft=$(awk -v m="$model/fast" '$1 == "train_sps" && $3 == m {print $5}' "$tmp/bench.txt")
      fl=$(awk -v m="$model/fast_pointer_calls" '$1 == "loop_sps" && $3 == m {print $5}' "$tmp/bench.txt")
      fast_trainer[$model]+="$ft "
      fast_loop[$model]+="$fl "
      fast_pairs[$model]+="$(awk -v c="$fl" -v p="$p" 'BEGIN {printf "%.2f", c / p}') "
    fi
  done
done

for model in $models; do
  p=$(printf '%s\n' ${py[$model]} | median)
  c=$(printf '%s\n' ${cx[$model]} | median)
  printf 'SPS pytorch %s %.1f\n' "$model" "$p"
  printf 'SPS chdqn %s %.1f\n' "$model" "$c"
  awk -v c="$c" -v p="$p" -v m="$model" 'BEGIN {printf "RATIO %s %.2f\n", m, c / p}'
  echo "PAIRS $model ${pairs[$model]% }"
  if [ -n "${fast_trainer[$model]:-}" ] && [ -n "${fast_trainer[$model]// /}" ]; then
    ft=$(printf '%s\n' ${fast_trainer[$model]} | median)
    fl=$(printf '%s\n' ${fast_loop[$model]} | median)
    printf 'SPS chdqn-fast-trainer %s %.1f\n' "$model" "$ft"
    printf 'SPS chdqn-fast-loop %s %.1f\n' "$model" "$fl"
    awk -v c="$fl" -v p="$p" -v m="$model" 'BEGIN {printf "RATIO_FAST_LOOP %s %.2f\n", m, c / p}'
    echo "PAIRS_FAST_LOOP $model ${fast_pairs[$model]% }"
  fi
  if [ -n "${sh[$model]:-}" ]; then
    printf 'SPS shared %s %.1f\n' "$model" "$(printf '%s\n' ${sh[$model]} | median)"
  fi
done
