# Pendulum-v1 with discretised torque: the out-of-sample environment of the v2 study
# (docs/protocol.md). Nothing was tuned on it before v2; the network follows the paper's
# CartPole/MountainCar size (2 x 64, ReLU). Keys: docs/configuration.md.
config_version: 2       # the file format (docs/configuration.md, "Versions")
env: Pendulum-v1
seed: 0
run_name: "{env}/{model}/seed{seed}"
out_dir: results/runs
pendulum:
  torque_levels: [-2, -1, 0, 1, 2]   # the five actions DQN chooses from (Gymnasium's torque range)
network:
  basis: none            # the sweep sets chebyshev / degree per model
  degree: 4
  hidden: [64, 64]       # as the paper's CartPole and MountainCar networks
normalizer:              # exact: cos and sin in [-1, 1], thdot clipped to +-8 by the env
  low: [-1, -1, -8]      #   (nothing is ever clamped; docs/networks.md)
  high: [1, 1, 8]
dqn:
  gamma: 0.99            # paper
  replay_capacity: 50000 # paper
  batch_size: 64         # paper
  target_update_every: 500  # paper (C, env steps)
  learning_rate: 5.0e-4  # a starting point only: v2 tunes it per model (docs/protocol.md)
  learning_starts: 1000
  train_every: 1         # Algorithm 1
  loss: mse              # paper
exploration:
  epsilon_start: 1.0
  epsilon_end: 0.05
  decay_steps: 20000
budget:
  steps: 100000          # 500 episodes of 200 steps (it never terminates: truncated at 200)
evaluation:
  every_steps: 10000
  episodes: 20
checkpoint:
  every_episodes: 100
solve:
  threshold: -200        # Gymnasium gives none; docs/protocol.md states why -200
  window: 100
