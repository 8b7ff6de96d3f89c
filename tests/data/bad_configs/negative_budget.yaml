# expect: budget.episodes: must be >= 0
env: CartPole-v1
budget: {episodes: -5}
