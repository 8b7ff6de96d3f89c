# expect: network.basis: 'hermite' is not one of none, chebyshev, fourier, fourier_coupled,
env: CartPole-v1
budget: {episodes: 10}
network: {basis: hermite}
