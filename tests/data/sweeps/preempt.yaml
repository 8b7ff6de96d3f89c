# One longer CartPole run, for the Slurm preemption test (tests/slurm_test.sh).
name: preempt
envs:
  cartpole: experiments/configs/cartpole.yaml
models:
  cheb4: {network.basis: chebyshev, network.degree: 4}
seeds: [0]
overrides:
  budget.episodes: 0
  budget.steps: 40000
  checkpoint.every_episodes: 10
  evaluation.every_episodes: 0
  evaluation.episodes: 2
  # The reference implementation (the same curves as fast, ~3x slower): long enough that the
  # tests can interrupt it mid-run.
  network.implementation: reference
