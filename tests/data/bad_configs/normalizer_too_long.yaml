# expect: normalizer.low: needs 1 to 6 values (got 40)
env: CartPole-v1
budget: {episodes: 10}
normalizer: {low: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
