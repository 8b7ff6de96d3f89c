# CartPole-v1 for the paper grid (Yazdannik et al., Section 4). Keys: docs/configuration.md.
# Paper Table 1 values are marked "paper"; the rest the paper leaves out ("environment-specific")
# and were chosen by tuning the MLP baseline first (docs/history.md, "How the 3- and 10-seed
# studies were run"), then used unchanged for every model of this env.
config_version: 2       # the file format (docs/configuration.md, "Versions")
env: CartPole-v1
seed: 0
run_name: "{env}/{model}/seed{seed}"
out_dir: results/runs
network:
  basis: none            # the sweep sets chebyshev / degree per model
  degree: 4
  hidden: [64, 64]       # paper: two hidden layers of 64 (ReLU)
normalizer:              # for the Ch-DQN input: x, theta at their termination thresholds;
  low: [-2.4, -3.0, -0.20943951023931953, -3.5]   # velocities (unbounded) at chosen scales,
  high: [2.4, 3.0, 0.20943951023931953, 3.5]      # clamped beyond (docs/networks.md)
dqn:
  gamma: 0.99            # paper
  replay_capacity: 50000 # paper
  batch_size: 64         # paper
  target_update_every: 500  # paper (C, env steps)
  learning_rate: 2.5e-4  # tuned on the MLP (6 seeds): 2.5e-4 -> 252 +- 38; 1e-3 -> 235 +- 115
  learning_starts: 1000  # fill 1,000 transitions before the first update (CleanRL's default)
  train_every: 1         # one gradient step per env step (Algorithm 1)
  loss: mse              # paper
exploration:
  epsilon_start: 1.0
  epsilon_end: 0.05
  decay_steps: 10000     # linear over the first 10k steps (the env is dense-reward)
budget:
  episodes: 500          # enough for the MLP to plateau; the score is the last 100 episodes
evaluation:
  every_episodes: 50
  episodes: 10
checkpoint:
  every_episodes: 100
solve:
  threshold: 475         # Gymnasium's reward_threshold, over 100 episodes
  window: 100
