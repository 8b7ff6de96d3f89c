# expect: normalizer.high[1]: must be above normalizer.low[1] (got low 1, high -1)
env: CartPole-v1
budget: {episodes: 10}
network: {basis: chebyshev}
normalizer: {low: [-1, 1, -1, -1], high: [1, -1, 1, 1]}
