# expect: network.hidden: needs 1 to 16 values (got 0)
env: CartPole-v1
budget: {episodes: 10}
network: {hidden: []}
