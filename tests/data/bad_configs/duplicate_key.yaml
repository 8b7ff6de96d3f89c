# expect: :4: seed: duplicate key (first at line 3, again at line 4)
env: CartPole-v1
seed: 1
seed: 2
budget: {episodes: 10}
