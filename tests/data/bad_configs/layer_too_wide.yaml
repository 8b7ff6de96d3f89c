# expect: network.hidden[1]: must be in [1, 65536] (got 100000000)
env: CartPole-v1
budget: {episodes: 10}
network: {hidden: [64, 100000000]}
