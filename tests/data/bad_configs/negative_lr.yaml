# expect: :5: dqn.learning_rate: must be > 0
env: CartPole-v1
budget: {episodes: 10}
dqn:
  learning_rate: -0.001
