# expect: network.model: may hold letters, digits and _ - . + only
env: CartPole-v1
budget: {episodes: 10}
network: {model: "../escape"}
