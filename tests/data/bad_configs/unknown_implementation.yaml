# expect: network.implementation: 'turbo' is not one of reference, fast
config_version: 2
env: CartPole-v1
budget: {episodes: 10}
network: {implementation: turbo}
