# expect: budgte: unknown key
env: CartPole-v1
budgte: {episodes: 10}
