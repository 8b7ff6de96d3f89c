# MountainCar-v0 for the paper grid (Yazdannik et al., Section 4). Keys: docs/configuration.md.
# Paper Table 1 values are marked "paper"; the rest were chosen by tuning the MLP baseline
# first (docs/history.md, "How the 3- and 10-seed studies were run"), then used unchanged for
# every model of this env.
config_version: 2       # the file format (docs/configuration.md, "Versions")
env: MountainCar-v0
seed: 0
run_name: "{env}/{model}/seed{seed}"
out_dir: results/runs
network:
  basis: none
  degree: 4
  hidden: [64, 64]       # paper: two hidden layers of 64 (ReLU)
normalizer:              # Gymnasium's exact observation bounds
  low: [-1.2, -0.07]
  high: [0.6, 0.07]
dqn:
  gamma: 0.99            # paper
  replay_capacity: 50000 # paper
  batch_size: 64         # paper
  target_update_every: 500  # paper
  learning_rate: 1.0e-3  # tuned on the MLP: {5e-4, 1e-3, 2e-3} similar; 1e-3 with the decay below
  learning_starts: 1000
  train_every: 1         # Algorithm 1
  loss: mse              # paper
exploration:
  epsilon_start: 1.0
  epsilon_end: 0.05
  decay_steps: 200000    # sparse reward: 50k and 100k left 1 of 3 MLP seeds at -200; 200k none
budget:
  episodes: 2000         # the paper's baseline needs > 1,600 episodes to solve
evaluation:
  every_episodes: 100
  episodes: 10
checkpoint:
  every_episodes: 200
solve:
  threshold: -110        # Gymnasium's reward_threshold, over 100 episodes
  window: 100
