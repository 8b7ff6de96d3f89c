# expect: reward_shaping.kind: CartPole-v1 has no height to shape with
env: CartPole-v1
budget: {episodes: 10}
reward_shaping: {kind: potential, coef: 0.1}
