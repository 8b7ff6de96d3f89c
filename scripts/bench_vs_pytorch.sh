#!/usr/bin/env bash
# scripts/bench_vs_pytorch.sh: training speed of chdqn beside the Python + PyTorch DQN a
# researcher would otherwise run (scripts/bench/dqn_reference.py, CleanRL-style, part of this
# repository), on the same settings, in the same invocation, one thread each:
#   CartPole-v1, 20,000 env steps, one gradient step per env step, batch 64, replay 50,000,
#   target copy every 500 steps, learning starts at 1,000, lr 2.5e-4, epsilon 1 -> 0.05 over
#   the first 10,000 steps, MLP 4-64-64-2 and Ch-DQN N=4 (chdqn's normaliser bounds).
# The runs are interleaved (Python, chdqn, Python, chdqn, ... per model), so the machine's
# drift hits both sides alike; each side's SPS is the median of its R runs.
# Output, one result per line (other tools parse these):
#   SPS pytorch mlp 1927.5
#   SPS chdqn mlp 5414.1
#   RATIO mlp 2.81                 median chdqn SPS / median Python SPS
#   PAIRS mlp 2.70 2.81 3.02       chdqn / Python within each interleaved pair
# (and the same for cheb4). SPS = env steps per second of the training loop (acting, env step,
# replay, training), excluding process start-up, as both programs measure it.
# If ../shared/bench/pytorch_dqn_reference.py exists (or --cross-check names a file), that
# older reference runs too, as a cross-check: "SPS shared <model> <sps>" (not in RATIO).
#
#   scripts/bench_vs_pytorch.sh [--steps N] [--repeats R] [--models "mlp cheb4"]
#                               [--reference PATH] [--cross-check PATH | --no-cross-check]
#                               [--chdqn-set KEY=VALUE]...   (extra `chdqn train --set`s)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=20000
repeats=1
models="mlp cheb4"
reference=scripts/bench/dqn_reference.py
cross_check=../shared/bench/pytorch_dqn_reference.py
chdqn_sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --steps) steps="$2"; shift ;;
    --repeats) repeats="$2"; shift ;;
    --models) models="$2"; shift ;;
    --reference) reference="$2"; shift ;;
    --cross-check) cross_check="$2"; shift ;;
    --no-cross-check) cross_check="" ;;
    --chdqn-set) chdqn_sets+=(--set "$2"); shift ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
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
[ -n "$cross_check" ] && [ ! -f "$cross_check" ] && cross_check=""
[ -x build/chdqn ] || scripts/setup.sh >/dev/null
# One thread each. OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are left as the machine sets them.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
tmp=$(mktemp -d /tmp/chdqn-vs-pytorch.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
python_sps() { /usr/bin/python3 "$@" | awk '/^SPS:/ {print $2}'; }

for model in $models; do
  case "$model" in
    mlp) py_args=(); basis=none ;;
    cheb*) py_args=(--cheb "${model#cheb}"); basis=chebyshev ;;
    *) echo "bench_vs_pytorch.sh: unknown model '$model' (mlp, cheb<N>)" >&2; exit 2 ;;
  esac
  degree=${model#cheb}
  [ "$model" = mlp ] && degree=4
  py=(); cx=(); sh=(); pairs=()
  for r in $(seq "$repeats"); do
    common=(--total-timesteps "$steps" --threads 1 "${py_args[@]}")
    p=$(python_sps "$reference" "${common[@]}")
    build/chdqn train --config experiments/configs/cartpole.yaml --out "$tmp/r$r" --quiet \
      --overwrite --set budget.episodes=0 --set budget.steps="$steps" \
      --set dqn.learning_rate=2.5e-4 --set dqn.learning_starts=1000 \
      --set exploration.decay_steps=$((steps / 2)) --set evaluation.episodes=0 \
      --set checkpoint.every_episodes=0 --set threads=1 --set network.model="$model" \
      --set network.basis=$basis --set network.degree="$degree" "${chdqn_sets[@]}" > /dev/null
    c=$(grep '"steps_per_s"' "$tmp/r$r/cartpole/$model/seed0/summary.json" | tr -dc '0-9.')
    py+=("$p"); cx+=("$c")
    pairs+=("$(awk -v c="$c" -v p="$p" 'BEGIN {printf "%.2f", c / p}')")
    if [ -n "$cross_check" ]; then sh+=("$(python_sps "$cross_check" "${common[@]}")"); fi
  done
  p=$(printf '%s\n' "${py[@]}" | median)
  c=$(printf '%s\n' "${cx[@]}" | median)
  printf 'SPS pytorch %s %.1f\n' "$model" "$p"
  printf 'SPS chdqn %s %.1f\n' "$model" "$c"
  awk -v c="$c" -v p="$p" -v m="$model" 'BEGIN {printf "RATIO %s %.2f\n", m, c / p}'
  echo "PAIRS $model ${pairs[*]}"
  if [ ${#sh[@]} -gt 0 ]; then
    printf 'SPS shared %s %.1f\n' "$model" "$(printf '%s\n' "${sh[@]}" | median)"
  fi
done
