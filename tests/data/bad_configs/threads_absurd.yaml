# expect: :4: threads: must be in [1, 1024] (got 100000)
env: CartPole-v1
budget: {episodes: 10}
threads: 100000
