# expect: :2: config_version: must be in [1, 2] (got 3) (this chdqn reads versions 1 to 2)
config_version: 3
env: CartPole-v1
budget: {episodes: 10}
