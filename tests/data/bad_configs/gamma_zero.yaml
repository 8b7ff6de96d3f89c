# expect: dqn.gamma: must be in (0, 1]
env: CartPole-v1
budget: {episodes: 10}
dqn: {gamma: 0}
