# expect: network.match_parameters_of_degree: give either this (version 1) or network.match_chebyshev_parameters (version 2), not both
env: CartPole-v1
budget: {episodes: 10}
network: {match_parameters_of_degree: 4, match_chebyshev_parameters: true}
