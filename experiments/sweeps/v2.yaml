# The v2 study, stage 2: every (env, model) cell with evaluation seeds 0-29 (one population of
# 30 per cell), each model with the hyperparameters chosen for it in stage 1
# (experiments/tuned/v2.yaml, written by scripts/select_tuned.py from results/v2_tune).
# Everything else is fixed by docs/protocol.md, committed before this sweep first ran.
#   experiments/run_sweep.sh experiments/sweeps/v2.yaml
# Results: results/v2/<env>/<model>/seed<k>/, report results/v2/report/ (claims:
# experiments/protocol_v2.yaml).
name: v2
description: v2 evaluation - 4 envs x 7-8 models x 30 seeds, per-model tuned hyperparameters
envs:
  cartpole: experiments/configs/cartpole.yaml
  mountaincar: experiments/configs/mountaincar.yaml
  acrobot: experiments/configs/acrobot.yaml
  pendulum: experiments/configs/pendulum.yaml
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
skip: [acrobot/fourier_coupled]
seeds: 30
overrides:
  budget.episodes: 0
  evaluation.every_episodes: 0
  evaluation.episodes: 20
  network.implementation: fast
cell_overrides: experiments/tuned/v2.yaml
quick:
  budget.steps: 2000
  evaluation.every_steps: 1000
  evaluation.episodes: 2
  dqn.learning_starts: 500
  checkpoint.every_episodes: 5
