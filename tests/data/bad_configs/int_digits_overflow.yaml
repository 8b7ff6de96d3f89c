# expect: budget.steps: must be in [0, 9.223372036854776e+18) (got 99999999999999999999)
env: CartPole-v1
budget: {steps: 99999999999999999999}
