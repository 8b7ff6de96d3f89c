# expect: :2: env: 'CartPole-v0' is not one of CartPole-v1, MountainCar-v0, Acrobot-v1
env: CartPole-v0
budget: {episodes: 10}
