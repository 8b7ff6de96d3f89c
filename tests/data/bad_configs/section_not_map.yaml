# expect: dqn: expected a mapping
env: CartPole-v1
budget: {episodes: 10}
dqn: 0.001
