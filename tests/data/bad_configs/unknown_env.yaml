# expect: :2: env: unknown environment 'CartPole-v0'
env: CartPole-v0
budget: {episodes: 10}
