# expect: :3: dqn.gamma: duplicate key (first at line 3, again at line 3)
env: CartPole-v1
dqn: {gamma: 0.9, batch_size: 32, gamma: 0.5}
budget: {episodes: 10}
