# The v2 study, stage 1: per-model tuning on seeds 100-104, disjoint from the evaluation seeds
# 0-29 (docs/protocol.md, "Seeds and hyperparameter selection"). Every (env, model) cell runs
# every grid point at the evaluation budgets; scripts/select_tuned.py then picks each cell's
# point by the primary metric and writes experiments/tuned/v2.yaml for stage 2 (v2.yaml).
#   experiments/run_sweep.sh experiments/sweeps/v2_tune.yaml
#   /usr/bin/python3 scripts/select_tuned.py results/v2_tune --out experiments/tuned/v2.yaml
#   experiments/run_sweep.sh experiments/sweeps/v2.yaml
name: v2_tune
description: v2 tuning - learning rate (and MountainCar's epsilon decay) per model, seeds 100-104
envs:
  cartpole: experiments/configs/cartpole.yaml
  mountaincar: experiments/configs/mountaincar.yaml
  acrobot: experiments/configs/acrobot.yaml
  pendulum: experiments/configs/pendulum.yaml
# Budgets in env steps (10 fixed greedy evaluation points of 20 episodes each) and the
# reference degree of the controls (mlp_wide, fourier, fourier_coupled): the paper's best N.
env_overrides:
  cartpole: {budget.steps: 100000, evaluation.every_steps: 10000, network.degree: 4,
             exploration.decay_steps: 10000}
  mountaincar: {budget.steps: 300000, evaluation.every_steps: 30000, network.degree: 4}
  acrobot: {budget.steps: 100000, evaluation.every_steps: 10000, network.degree: 8,
            exploration.decay_steps: 20000}
  pendulum: {budget.steps: 100000, evaluation.every_steps: 10000, network.degree: 4,
             exploration.decay_steps: 20000}
models:
  mlp: {network.basis: none}
  cheb4: {network.basis: chebyshev, network.degree: 4}
  cheb6: {network.basis: chebyshev, network.degree: 6}
  cheb8: {network.basis: chebyshev, network.degree: 8}
  mlp_norm: {network.basis: none, network.normalize_input: true}
  mlp_wide: {network.basis: none, network.match_chebyshev_parameters: true}
  fourier: {network.basis: fourier}
  fourier_coupled: {network.basis: fourier_coupled}
skip: [acrobot/fourier_coupled]   # 9^6 = 531,441 features
seeds: [100, 101, 102, 103, 104]
overrides:
  budget.episodes: 0
  evaluation.every_episodes: 0
  evaluation.episodes: 20
  network.implementation: fast
grid:
  dqn.learning_rate: [2.5e-4, 5.0e-4, 1.0e-3]
env_grid:
  mountaincar: {exploration.decay_steps: [25000, 50000, 100000, 200000]}
# --quick: a smoke test of the pipeline (tiny budgets), not results.
quick:
  budget.steps: 2000
  evaluation.every_steps: 1000
  evaluation.episodes: 2
  dqn.learning_starts: 500
  checkpoint.every_episodes: 5
