# expect: network.activation: only 'relu' is supported
env: CartPole-v1
budget: {episodes: 10}
network: {activation: tanh}
