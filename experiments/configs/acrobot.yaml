# Acrobot-v1 for the paper grid (Yazdannik et al., Section 4). Keys: docs/configuration.md.
# Paper: larger networks (128-128) and a reward bonus proportional to the tip height, for all
# models alike. Logged returns are the unshaped environment return (the paper's score).
config_version: 2       # the file format (docs/configuration.md, "Versions")
env: Acrobot-v1
seed: 0
run_name: "{env}/{model}/seed{seed}"
out_dir: results/runs
network:
  basis: none
  degree: 4
  hidden: [128, 128]     # paper: two hidden layers of 128 for Acrobot
normalizer:              # exact: cos/sin in [-1, 1]; velocities clipped to 4pi / 9pi
  low: [-1, -1, -1, -1, -12.566370614359172, -28.274333882308138]
  high: [1, 1, 1, 1, 12.566370614359172, 28.274333882308138]
dqn:
  gamma: 0.99            # paper
  replay_capacity: 50000 # paper
  batch_size: 64         # paper
  target_update_every: 500  # paper
  learning_rate: 5.0e-4  # tuned on the MLP: {2.5e-4, 5e-4, 1e-3} all about -89.6 over 3 seeds
  learning_starts: 1000
  train_every: 1         # Algorithm 1
  loss: mse              # paper
exploration:
  epsilon_start: 1.0
  epsilon_end: 0.05
  decay_steps: 20000
reward_shaping:
  kind: height_bonus     # the paper's "small bonus proportional to the height of the tip"
  coef: 0.1              # tip height is in [-2, 2]: the bonus stays below the -1 step cost
budget:
  episodes: 500
evaluation:
  every_episodes: 50
  episodes: 10
checkpoint:
  every_episodes: 100
solve:
  threshold: -100        # Gymnasium's reward_threshold, over 100 episodes
  window: 100
