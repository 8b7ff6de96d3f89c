# expect: network.activation: 'tanh' is not one of relu
env: CartPole-v1
budget: {episodes: 10}
network: {activation: tanh}
