# expect: reward_shaping.coef: must be a finite number (got .inf)
env: Acrobot-v1
budget: {episodes: 10}
reward_shaping: {kind: height_bonus, coef: .inf}
