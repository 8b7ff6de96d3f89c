# expect: network.match_parameters_of_degree: unknown key (known keys of network: model, basis, degree,
config_version: 2
env: CartPole-v1
budget: {episodes: 10}
network: {match_parameters_of_degree: -1}
