# expect: exploration.epsilon_end: must be in [0, 1]
env: CartPole-v1
budget: {episodes: 10}
exploration: {epsilon_end: 1.5}
