# expect: :4: a YAML alias (*name): aliases are not read
env: CartPole-v1
budget: &b {episodes: 10}
solve: {window: *b}
