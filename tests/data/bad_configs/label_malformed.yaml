# expect: network.model: 'chebyshev' begins like a derived label but 'yshev' does not follow cheb[N]
env: CartPole-v1
budget: {episodes: 10}
network: {model: chebyshev, basis: chebyshev}
