# expect: :4: run_name: must not contain control characters (character 2 is 0x0a)
env: CartPole-v1
budget: {episodes: 10}
run_name: "a\nb"
