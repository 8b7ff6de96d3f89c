# expect: network.match_parameters_of_degree: must be >= -1 (got -2) (-1: off; N: match the Ch-DQN of degree N)
env: CartPole-v1
budget: {episodes: 10}
network: {match_parameters_of_degree: -2}
