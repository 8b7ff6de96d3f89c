# The paper grid (paper.yaml) with 10 seeds per cell, enough to tell the models apart.
# (docs/history.md, "What explains the difference at 10 seeds").
#   experiments/run_sweep.sh experiments/sweeps/paper10.yaml
# Results: results/paper10/<env>/<model>/seed<k>/ and results/paper10/report/.
# Schema: docs/configuration.md ("Sweep files"). Edit freely: add models, seeds, grid axes.
name: paper10
description: Paper grid with 10 seeds per cell (the paper used 3) - MLP vs Ch-DQN N in {4, 6, 8}
envs:
  cartpole: experiments/configs/cartpole.yaml
  mountaincar: experiments/configs/mountaincar.yaml
  acrobot: experiments/configs/acrobot.yaml
models:
  mlp: {network.basis: none}
  cheb4: {network.basis: chebyshev, network.degree: 4}
  cheb6: {network.basis: chebyshev, network.degree: 6}
  cheb8: {network.basis: chebyshev, network.degree: 8}
seeds: 10                 # seeds 0..9
overrides: {}
grid: {}
# --quick: a smoke test of the whole pipeline (under a minute on 2 cores: 51 s with the report, measured under load), not results.
quick:
  budget.episodes: 0
  budget.steps: 2500
  dqn.learning_starts: 500
  exploration.decay_steps: 2000
  evaluation.every_episodes: 0
  evaluation.episodes: 2
  checkpoint.every_episodes: 5
