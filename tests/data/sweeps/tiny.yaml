# A tiny sweep for tests: CartPole, 2 models x 2 seeds, 1,500 env steps per run.
name: tiny
envs:
  cartpole: experiments/configs/cartpole.yaml
models:
  mlp: {network.basis: none}
  cheb4: {network.basis: chebyshev, network.degree: 4}
seeds: [0, 1]
overrides:
  budget.episodes: 0
  budget.steps: 1500
  dqn.learning_starts: 300
  exploration.decay_steps: 1000
  evaluation.every_episodes: 0
  evaluation.episodes: 1
  checkpoint.every_episodes: 5
