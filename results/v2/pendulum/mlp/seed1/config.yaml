# Resolved by chdqn: every key with the value this run used (docs/configuration.md).
config_version: 2
env: Pendulum-v1
seed: 1
run_name: "{env}/{model}/seed{seed}"
out_dir: results/v2
network:
  model: mlp
  basis: none
  degree: 4
  hidden: [64, 64]
  activation: relu
  normalize_input: false
  match_chebyshev_parameters: false
  implementation: fast
normalizer:
  low: [-1, -1, -8]
  high: [1, 1, 8]
dqn:
  gamma: 0.99
  learning_rate: 0.0005
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_eps: 1e-08
  batch_size: 64
  replay_capacity: 50000
  target_update_every: 500
  learning_starts: 1000
  train_every: 1
  loss: mse
  huber_delta: 1
  max_grad_norm: 0
exploration:
  epsilon_start: 1
  epsilon_end: 0.05
  decay_steps: 20000
budget:
  episodes: 0
  steps: 100000
evaluation:
  every_episodes: 0
  every_steps: 10000
  episodes: 20
checkpoint:
  every_episodes: 100
reward_shaping:
  kind: none
  coef: 0
solve:
  threshold: -200
  window: 100
pendulum:
  torque_levels: [-2, -1, 0, 1, 2]
score_window: 100
threads: 1
