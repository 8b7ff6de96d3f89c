# expect: network.model: 'cheb4' names another network than this one (basis chebyshev, degree 6: cheb6)
env: CartPole-v1
budget: {episodes: 10}
network: {model: cheb4, basis: chebyshev, degree: 6}
