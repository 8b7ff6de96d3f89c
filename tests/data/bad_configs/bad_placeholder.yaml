# expect: run_name: unknown placeholder '{lr}'
env: CartPole-v1
run_name: "{env}-{lr}"
budget: {episodes: 10}
