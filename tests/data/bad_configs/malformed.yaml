# expect: malformed YAML
env: CartPole-v1
budget: {episodes: 10
dqn: [1, 2
