# expect: network.match_parameters_of_degree: unknown key (known keys of network: model, basis, degree, hidden, activation, normalize_input, match_chebyshev_parameters, implementation)
config_version: 2
env: CartPole-v1
budget: {episodes: 10}
network: {match_parameters_of_degree: -1}
