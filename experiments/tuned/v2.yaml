# Per-model hyperparameters chosen from results/v2_tune by
# scripts/select_tuned.py (docs/protocol.md): for each env/model, the grid point with
# the highest mean greedy_final over the tuning seeds (ties: higher median, then lower
# learning rate, then shorter decay). Read by the evaluation sweep (cell_overrides).
# Every point's mean / median over the seeds is listed under its cell.

#   dqn.learning_rate=1.0e-3: mean -83.41, median -83.62, n 5
#   dqn.learning_rate=2.5e-4: mean -81.24, median -82.58, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -107.58, median -84.68, n 5
acrobot/cheb4: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -82.81, median -82.13, n 5
#   dqn.learning_rate=2.5e-4: mean -80.14, median -81.27, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -85.65, median -80.27, n 5
acrobot/cheb6: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -105.58, median -83.18, n 5
#   dqn.learning_rate=2.5e-4: mean -79.87, median -77.88, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -81.10, median -80.67, n 5
acrobot/cheb8: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -86.62, median -81.57, n 5
#   dqn.learning_rate=2.5e-4: mean -82.32, median -83.20, n 5
#   dqn.learning_rate=5.0e-4: mean -81.78, median -82.32, n 5  <- chosen
acrobot/fourier: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -81.45, median -79.90, n 5
#   dqn.learning_rate=2.5e-4: mean -82.39, median -80.90, n 5
#   dqn.learning_rate=5.0e-4: mean -80.09, median -79.70, n 5  <- chosen
acrobot/mlp: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -117.95, median -85.02, n 5
#   dqn.learning_rate=2.5e-4: mean -90.96, median -83.60, n 5
#   dqn.learning_rate=5.0e-4: mean -88.53, median -89.10, n 5  <- chosen
acrobot/mlp_norm: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -78.03, median -77.35, n 5  <- chosen
#   dqn.learning_rate=2.5e-4: mean -88.20, median -83.82, n 5
#   dqn.learning_rate=5.0e-4: mean -82.01, median -81.37, n 5
acrobot/mlp_wide: {dqn.learning_rate: 1.0e-3}

#   dqn.learning_rate=1.0e-3: mean 446.50, median 500.00, n 5
#   dqn.learning_rate=2.5e-4: mean 424.12, median 394.70, n 5
#   dqn.learning_rate=5.0e-4: mean 476.71, median 500.00, n 5  <- chosen
cartpole/cheb4: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean 463.72, median 493.92, n 5
#   dqn.learning_rate=2.5e-4: mean 494.21, median 500.00, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean 464.54, median 494.40, n 5
cartpole/cheb6: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean 487.95, median 494.95, n 5  <- chosen
#   dqn.learning_rate=2.5e-4: mean 480.79, median 487.45, n 5
#   dqn.learning_rate=5.0e-4: mean 472.86, median 499.80, n 5
cartpole/cheb8: {dqn.learning_rate: 1.0e-3}

#   dqn.learning_rate=1.0e-3: mean 458.07, median 445.23, n 5
#   dqn.learning_rate=2.5e-4: mean 491.02, median 500.00, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean 440.59, median 494.07, n 5
cartpole/fourier: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean 418.17, median 464.07, n 5
#   dqn.learning_rate=2.5e-4: mean 484.92, median 500.00, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean 449.39, median 482.72, n 5
cartpole/fourier_coupled: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean 399.80, median 443.48, n 5
#   dqn.learning_rate=2.5e-4: mean 310.35, median 297.32, n 5
#   dqn.learning_rate=5.0e-4: mean 497.54, median 500.00, n 5  <- chosen
cartpole/mlp: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean 500.00, median 500.00, n 5  <- chosen
#   dqn.learning_rate=2.5e-4: mean 490.30, median 500.00, n 5
#   dqn.learning_rate=5.0e-4: mean 404.26, median 376.65, n 5
cartpole/mlp_norm: {dqn.learning_rate: 1.0e-3}

#   dqn.learning_rate=1.0e-3: mean 415.05, median 485.67, n 5
#   dqn.learning_rate=2.5e-4: mean 347.47, median 365.50, n 5
#   dqn.learning_rate=5.0e-4: mean 443.24, median 431.82, n 5  <- chosen
cartpole/mlp_wide: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -103.71, median -104.02, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -112.35, median -111.50, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -100.09, median -99.82, n 5  <- chosen
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -107.65, median -106.63, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -100.48, median -100.38, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -103.49, median -102.48, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -100.16, median -99.67, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -100.78, median -100.27, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -103.35, median -104.35, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -118.76, median -114.33, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -101.30, median -101.90, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -102.16, median -101.25, n 5
mountaincar/cheb4: {dqn.learning_rate: 1.0e-3, exploration.decay_steps: 25000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -106.66, median -106.57, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -103.05, median -102.72, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -102.50, median -102.08, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -101.77, median -101.80, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -101.45, median -101.12, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -102.03, median -101.10, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -100.33, median -100.28, n 5  <- chosen
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -100.34, median -99.73, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -103.12, median -102.72, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -109.87, median -105.87, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -101.14, median -101.23, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -102.18, median -102.65, n 5
mountaincar/cheb6: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 25000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -103.02, median -103.90, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -101.31, median -99.83, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -102.50, median -101.87, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -102.63, median -102.45, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -104.11, median -101.15, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -107.27, median -103.85, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -100.06, median -99.98, n 5  <- chosen
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -100.54, median -100.63, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -103.21, median -104.62, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -102.21, median -101.58, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -101.24, median -101.47, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -102.60, median -100.85, n 5
mountaincar/cheb8: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 25000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -109.17, median -109.93, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -118.33, median -104.55, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -101.21, median -101.42, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -101.61, median -101.48, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -100.18, median -99.85, n 5  <- chosen
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -107.16, median -103.95, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -105.05, median -100.88, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -100.75, median -100.75, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -101.70, median -102.02, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -103.82, median -103.87, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -101.90, median -101.48, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -102.61, median -100.90, n 5
mountaincar/fourier: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 100000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -103.90, median -101.95, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -105.46, median -103.87, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -105.44, median -104.20, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -106.74, median -102.27, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -100.98, median -100.73, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -101.15, median -102.28, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -101.72, median -100.77, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -100.30, median -100.23, n 5  <- chosen
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -102.74, median -102.70, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -103.43, median -103.28, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -102.41, median -103.52, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -102.78, median -101.77, n 5
mountaincar/fourier_coupled: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 50000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -134.43, median -123.23, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -183.60, median -200.00, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -160.28, median -151.43, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -136.07, median -118.13, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -157.67, median -151.82, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -200.00, median -200.00, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -130.06, median -132.15, n 5  <- chosen
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -164.87, median -167.58, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -160.72, median -177.40, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -167.21, median -196.68, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -152.63, median -145.17, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -170.28, median -200.00, n 5
mountaincar/mlp: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 25000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -142.12, median -120.62, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -155.00, median -138.40, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -165.43, median -200.00, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -121.37, median -115.02, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -132.23, median -116.18, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -125.67, median -107.07, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -177.49, median -200.00, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -112.12, median -107.03, n 5  <- chosen
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -142.29, median -128.25, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -134.74, median -120.52, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -161.88, median -200.00, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -132.25, median -115.02, n 5
mountaincar/mlp_norm: {dqn.learning_rate: 2.5e-4, exploration.decay_steps: 50000}

#   dqn.learning_rate=1.0e-3,exploration.decay_steps=100000: mean -133.56, median -116.73, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=200000: mean -147.37, median -126.43, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=25000: mean -131.03, median -108.77, n 5
#   dqn.learning_rate=1.0e-3,exploration.decay_steps=50000: mean -130.66, median -118.07, n 5  <- chosen
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=100000: mean -157.31, median -141.28, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=200000: mean -163.84, median -171.90, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=25000: mean -152.58, median -125.43, n 5
#   dqn.learning_rate=2.5e-4,exploration.decay_steps=50000: mean -171.13, median -200.00, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=100000: mean -144.20, median -111.20, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=200000: mean -164.82, median -176.22, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=25000: mean -149.93, median -132.48, n 5
#   dqn.learning_rate=5.0e-4,exploration.decay_steps=50000: mean -137.11, median -123.33, n 5
mountaincar/mlp_wide: {dqn.learning_rate: 1.0e-3, exploration.decay_steps: 50000}

#   dqn.learning_rate=1.0e-3: mean -146.36, median -149.11, n 5
#   dqn.learning_rate=2.5e-4: mean -143.46, median -145.82, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -145.34, median -147.57, n 5
pendulum/cheb4: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -148.55, median -152.27, n 5
#   dqn.learning_rate=2.5e-4: mean -144.44, median -145.84, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -146.37, median -150.18, n 5
pendulum/cheb6: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -149.53, median -151.29, n 5
#   dqn.learning_rate=2.5e-4: mean -144.73, median -147.32, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -146.71, median -150.07, n 5
pendulum/cheb8: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -146.00, median -147.37, n 5
#   dqn.learning_rate=2.5e-4: mean -146.18, median -149.77, n 5
#   dqn.learning_rate=5.0e-4: mean -145.01, median -148.14, n 5  <- chosen
pendulum/fourier: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -150.77, median -149.22, n 5
#   dqn.learning_rate=2.5e-4: mean -149.63, median -149.69, n 5  <- chosen
#   dqn.learning_rate=5.0e-4: mean -155.51, median -157.90, n 5
pendulum/fourier_coupled: {dqn.learning_rate: 2.5e-4}

#   dqn.learning_rate=1.0e-3: mean -164.71, median -146.99, n 5
#   dqn.learning_rate=2.5e-4: mean -146.85, median -150.04, n 5
#   dqn.learning_rate=5.0e-4: mean -144.90, median -146.72, n 5  <- chosen
pendulum/mlp: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -146.47, median -151.06, n 5
#   dqn.learning_rate=2.5e-4: mean -153.57, median -153.81, n 5
#   dqn.learning_rate=5.0e-4: mean -145.34, median -149.27, n 5  <- chosen
pendulum/mlp_norm: {dqn.learning_rate: 5.0e-4}

#   dqn.learning_rate=1.0e-3: mean -148.19, median -150.34, n 5
#   dqn.learning_rate=2.5e-4: mean -147.45, median -147.00, n 5
#   dqn.learning_rate=5.0e-4: mean -144.13, median -146.88, n 5  <- chosen
pendulum/mlp_wide: {dqn.learning_rate: 5.0e-4}
