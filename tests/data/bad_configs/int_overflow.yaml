# expect: dqn.replay_capacity: must be in [1, 2147483647] (got 3e9)
env: CartPole-v1
budget: {episodes: 10}
dqn: {replay_capacity: 3e9}
