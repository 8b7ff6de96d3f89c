# expect: network.degree: fourier_coupled on Acrobot-v1's 6 dimensions has 531441 features; at most 4096 are allowed (use a lower degree) (got 8)
env: Acrobot-v1
budget: {episodes: 10}
network: {basis: fourier_coupled, degree: 8}
