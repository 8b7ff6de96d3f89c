# expect: :4: dqn.learning_rate: a key name in a file cannot contain '.': write it nested, as dqn: {learning_rate: ...}
env: CartPole-v1
budget: {episodes: 10}
dqn.learning_rate: 0.5
