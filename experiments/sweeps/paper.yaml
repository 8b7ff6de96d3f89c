# The paper's grid (Yazdannik et al., Section 4): 3 environments x {MLP, Ch-DQN N = 4, 6, 8}
# x 3 seeds (the paper's "3 independent runs"). Run it with
#   experiments/run_sweep.sh experiments/sweeps/paper.yaml      (or just experiments/run_sweep.sh)
# Results: results/paper/<env>/<model>/seed<k>/ and results/paper/report/.
# Schema: docs/configuration.md ("Sweep files"). Edit freely: add models, seeds, grid axes.
name: paper
description: Paper grid - MLP baseline vs Ch-DQN N in {4, 6, 8}, 3 seeds per cell
envs:
  cartpole: experiments/configs/cartpole.yaml
  mountaincar: experiments/configs/mountaincar.yaml
  acrobot: experiments/configs/acrobot.yaml
models:
  mlp: {network.basis: none}
  cheb4: {network.basis: chebyshev, network.degree: 4}
  cheb6: {network.basis: chebyshev, network.degree: 6}
  cheb8: {network.basis: chebyshev, network.degree: 8}
seeds: [0, 1, 2]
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
