# expect: network.model: 'mlp_norm' names another network than this one (basis none: mlp)
env: CartPole-v1
budget: {episodes: 10}
network: {model: mlp_norm, basis: none}
