# expect: budget.episodes: expected an integer, got '10.5'
env: CartPole-v1
budget: {episodes: 10.5}
