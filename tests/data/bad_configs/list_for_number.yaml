# expect: dqn.learning_rate: expected a number, got a list
env: CartPole-v1
budget: {episodes: 10}
dqn: {learning_rate: [0.1]}
