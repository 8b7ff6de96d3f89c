# expect: :5: network.hidden.0: a key name in a file cannot contain '.'
env: CartPole-v1
budget: {episodes: 10}
network:
  hidden.0: 32
