# expect: seed: must be >= 0
env: CartPole-v1
seed: -3
budget: {episodes: 10}
