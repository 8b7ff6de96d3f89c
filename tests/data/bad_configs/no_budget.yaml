# expect: budget: set budget.episodes or budget.steps
env: CartPole-v1
