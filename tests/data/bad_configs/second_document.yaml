# expect: a second YAML document ('---')
env: CartPole-v1
budget: {episodes: 10}
---
dqn: {learning_rate: 0.5}
