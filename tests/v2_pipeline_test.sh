#!/usr/bin/env bash
# The v2 study's three stages as docs/protocol.md runs them, on --quick budgets (a pipeline
# test, not results): the tuning sweep, scripts/select_tuned.py writing the per-model choices,
# and the evaluation sweep reading them as cell_overrides - each run's resolved config.yaml
# must carry the learning rate chosen for its model.
set -uo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d /tmp/chdqn-v2-test.XXXXXX)
trap 'rm -rf "$out"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
cells=(--envs cartpole --models mlp,cheb4)

experiments/run_sweep.sh experiments/sweeps/v2_tune.yaml --quick "${cells[@]}" --seeds 2 \
  --jobs 2 --no-report --out "$out" > "$out/tune.log" 2>&1 || { cat "$out/tune.log"; fail "tuning sweep"; }
tune="$out/v2_tune-quick"
[ "$(find "$tune/cartpole" -name summary.json | wc -l)" = 12 ] || fail "tuning: not 2 models x 3 points x 2 seeds"

$py scripts/select_tuned.py "$tune" --out "$out/tuned.yaml" > "$out/select.log" 2>&1 \
  || { cat "$out/select.log"; fail "select_tuned.py"; }
for cell in cartpole/mlp cartpole/cheb4; do
  grep -q "^$cell: {dqn.learning_rate: " "$out/tuned.yaml" || fail "no choice for $cell: $(cat "$out/tuned.yaml")"
done

sed "s|^cell_overrides: .*|cell_overrides: $out/tuned.yaml|" experiments/sweeps/v2.yaml > "$out/v2.yaml"
experiments/run_sweep.sh "$out/v2.yaml" --quick "${cells[@]}" --seeds 2 --jobs 2 --no-report \
  --out "$out" > "$out/eval.log" 2>&1 || { cat "$out/eval.log"; fail "evaluation sweep"; }
for model in mlp cheb4; do
  chosen=$(sed -n "s|^cartpole/$model: {dqn.learning_rate: \(.*\)}$|\1|p" "$out/tuned.yaml")
  for seed in 0 1; do
    cfg="$out/v2-quick/cartpole/$model/seed$seed/config.yaml"
    used=$(awk '$1 == "learning_rate:" {print $2}' "$cfg")
    $py -c "import sys; sys.exit(float('$chosen') != float('$used'))" \
      || fail "$model seed $seed trained with learning_rate $used, not the chosen $chosen"
    grep -q '"status": "completed"' "$out/v2-quick/cartpole/$model/seed$seed/summary.json" \
      || fail "$model seed $seed did not complete"
  done
done
echo "v2 pipeline: ok"
