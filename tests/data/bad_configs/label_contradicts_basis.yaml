# expect: :5: network.model: 'mlp' names another network than this one (basis chebyshev, degree 6: cheb6)
env: CartPole-v1
budget: {episodes: 10}
network:
  model: mlp
  basis: chebyshev
  degree: 6
