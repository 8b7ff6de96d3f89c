# expect: keys must be plain names, not lists or mappings
env: CartPole-v1
budget: {episodes: 10}
? [a, b]
: 1
