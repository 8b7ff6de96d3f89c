# expect: reward_shaping.kind: 'bonus' is not one of none, height_bonus, potential
env: Acrobot-v1
budget: {episodes: 10}
reward_shaping: {kind: bonus}
