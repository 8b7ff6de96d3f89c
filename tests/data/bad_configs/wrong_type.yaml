# expect: dqn.batch_size: expected an integer, got 'sixty-four'
env: CartPole-v1
budget: {episodes: 10}
dqn: {batch_size: sixty-four}
