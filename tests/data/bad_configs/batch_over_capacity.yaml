# expect: dqn.batch_size: must be <= dqn.replay_capacity (32)
env: CartPole-v1
budget: {episodes: 10}
dqn: {batch_size: 64, replay_capacity: 32}
