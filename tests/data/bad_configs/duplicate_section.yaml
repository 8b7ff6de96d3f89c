# expect: :8: dqn: duplicate key (first at line 4, again at line 8)
env: CartPole-v1
budget: {episodes: 10}
dqn:
  gamma: 0.99
network:
  basis: none
dqn:
  learning_rate: 0.1
  learnign_starts: 5
