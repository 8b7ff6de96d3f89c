# expect: the top level must be a mapping of keys
- env: CartPole-v1
- budget: {episodes: 10}
