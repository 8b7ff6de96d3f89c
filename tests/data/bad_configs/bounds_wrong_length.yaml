# expect: normalizer.low: needs 4 values for CartPole-v1
env: CartPole-v1
budget: {episodes: 10}
network: {basis: chebyshev}
normalizer: {low: [-1, -1], high: [1, 1, 1, 1]}
