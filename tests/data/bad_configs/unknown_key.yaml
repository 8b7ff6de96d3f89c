# expect: dqn.learning_rat: unknown key
env: CartPole-v1
budget: {episodes: 10}
dqn:
  learning_rat: 0.001
