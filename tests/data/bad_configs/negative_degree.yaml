# expect: network.degree: must be in [0, 64]
env: CartPole-v1
budget: {episodes: 10}
network: {basis: chebyshev, degree: -1}
