# The controls the paper lacks (docs/history.md, "What explains the difference at 10 seeds"), 10 seeds:
#   mlp       the standard DQN baseline (raw state)
#   mlp_norm  the MLP fed the same normalised, clamped input as Ch-DQN   -> basis or normalisation?
#   mlp_wide  an MLP widened to Ch-DQN's parameter count                -> basis or capacity?
#   cheb      Ch-DQN at the paper's best degree for the env
#   fourier   cos(n pi (z + 1) / 2), n = 0..N: Chebyshev without the arccos warp -> why Chebyshev?
#   fourier_coupled  Konidaris et al.'s full Fourier basis cos(pi c . u), c in {0..N}^D: the
#             fixed basis of the RL literature. (N + 1)^D features: 625 for CartPole, 25 for
#             MountainCar; Acrobot's 9^6 = 531,441 is not run (skip).
# The degree per env: CartPole N=4 (the paper's best), Acrobot N=8 (the paper's best),
# MountainCar N=4 (the paper finds all degrees equal; its headline degree). mlp_wide matches the
# Ch-DQN of that degree (build/chdqn params prints the widths).
#   experiments/run_sweep.sh experiments/sweeps/ablations.yaml [--envs cartpole,mountaincar]
name: ablations
description: Controls - normalisation, capacity, Fourier basis - beside MLP and Ch-DQN, 10 seeds
envs:
  cartpole: experiments/configs/cartpole.yaml
  mountaincar: experiments/configs/mountaincar.yaml
  acrobot: experiments/configs/acrobot.yaml
env_overrides:
  cartpole: {network.degree: 4}
  mountaincar: {network.degree: 4}
  acrobot: {network.degree: 8}
models:
  mlp: {network.basis: none}
  mlp_norm: {network.basis: none, network.normalize_input: true}
  mlp_wide: {network.basis: none, network.match_chebyshev_parameters: true}
  cheb: {network.basis: chebyshev}
  fourier: {network.basis: fourier}
  fourier_coupled: {network.basis: fourier_coupled}
skip: [acrobot/fourier_coupled]
seeds: 10
quick:
  budget.episodes: 0
  budget.steps: 2500
  dqn.learning_starts: 500
  exploration.decay_steps: 2000
  evaluation.every_episodes: 0
  evaluation.episodes: 2
  checkpoint.every_episodes: 5
