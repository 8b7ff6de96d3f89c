# expect: normalizer[1]: needs finite low < high
env: CartPole-v1
budget: {episodes: 10}
network: {basis: chebyshev}
normalizer: {low: [-1, 1, -1, -1], high: [1, -1, 1, 1]}
