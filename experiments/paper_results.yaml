# What the paper reports (Yazdannik et al., "Beyond ReLU: Chebyshev-DQN for Enhanced Deep
# Q-Networks", ../shared/paper/chebyshev_dqn.tex), kept as data so scripts/report.py can set our
# numbers beside them. "final_score" is the paper's "final score / final average reward" over
# its 3 runs; the paper does not say over how many episodes it averages (we use the last 100
# training episodes, score_window). Missing entries are numbers the paper does not give.
cartpole:
  final_score: {mlp: 250.5, cheb4: 347.9, cheb8: 144.0}
mountaincar:
  final_score: {mlp: -132.3, cheb4: -112.0, cheb6: -112.0, cheb8: -112.0}
  final_score_std: {mlp: 18.5, cheb4: 3.0, cheb6: 3.0, cheb8: 3.0}
  episodes_to_solve: {mlp: "> 1600", cheb4: "< 600", cheb6: "< 600", cheb8: "< 600"}
acrobot:
  final_score: {mlp: -86.0, cheb8: -85.5}
  final_score_std: {mlp: 1.0, cheb8: 1.5}
parameters:
  cartpole: {mlp: 4610, cheb4: 5634, cheb6: 6146, cheb8: 6658}
  mountaincar: {mlp: 4483, cheb4: 5027, cheb6: 5355, cheb8: 5683}
  acrobot: {mlp: 17411, cheb4: 19715, cheb6: 21251, cheb8: 22787}
# The claims of the abstract and Section 5, each as a comparison the report can test:
#   greater: P(x > y) over final scores, "reproduced" if its 95% CI lies above 0.5;
#   less_std: std over seeds of x below that of y;  solve_faster: x reaches the solve
#   threshold in fewer episodes than y (unsolved seeds count as never); with x_within, also
#   every x run within that many episodes (the paper's size), else "direction reproduced".
claims:
  cartpole_n4_beats_mlp:
    text: "CartPole: Ch-DQN N=4 outperforms the MLP baseline (347.9 vs 250.5, about +39%)"
    env: cartpole
    kind: greater
    x: cheb4
    y: mlp
  cartpole_n8_below_mlp:
    text: "CartPole: a high degree (N=8) is detrimental (144.0, below the MLP's 250.5)"
    env: cartpole
    kind: greater
    x: mlp
    y: cheb8
  cartpole_n4_beats_n8:
    text: "CartPole: N=4 is better than N=8 (347.9 vs 144.0)"
    env: cartpole
    kind: greater
    x: cheb4
    y: cheb8
  mountaincar_cheb4_beats_mlp:
    text: "MountainCar: Ch-DQN N=4 outperforms the MLP (about -112 vs -132.3)"
    env: mountaincar
    kind: greater
    x: cheb4
    y: mlp
  mountaincar_cheb6_beats_mlp:
    text: "MountainCar: Ch-DQN N=6 outperforms the MLP (about -112 vs -132.3)"
    env: mountaincar
    kind: greater
    x: cheb6
    y: mlp
  mountaincar_cheb8_beats_mlp:
    text: "MountainCar: Ch-DQN N=8 outperforms the MLP (about -112 vs -132.3)"
    env: mountaincar
    kind: greater
    x: cheb8
    y: mlp
  mountaincar_cheb_more_stable:
    text: "MountainCar: Ch-DQN has lower variance across seeds (sigma about 3.0 vs 18.5)"
    env: mountaincar
    kind: less_std
    x: cheb4
    y: mlp
  mountaincar_cheb_solves_faster:
    text: "MountainCar: Ch-DQN solves in under 600 episodes, the MLP needs over 1600 (about 3x)"
    env: mountaincar
    kind: solve_faster
    x: cheb4
    y: mlp
    x_within: 600
  acrobot_n8_beats_mlp:
    text: "Acrobot: Ch-DQN N=8 finds a better policy than the MLP (-85.5 vs -86.0)"
    env: acrobot
    kind: greater
    x: cheb8
    y: mlp
  acrobot_n4_below_mlp:
    text: "Acrobot: N=4 fails to match the MLP baseline"
    env: acrobot
    kind: greater
    x: mlp
    y: cheb4
  acrobot_n6_below_mlp:
    text: "Acrobot: N=6 fails to match the MLP baseline"
    env: acrobot
    kind: greater
    x: mlp
    y: cheb6
