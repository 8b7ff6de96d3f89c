# What the paper reports (Yazdannik et al., "Beyond ReLU: Chebyshev-DQN for Enhanced Deep
# Q-Networks", ../shared/paper/chebyshev_dqn.tex), kept as data so scripts/report.py can set our
# numbers beside them. "final_score" is the paper's "final score / final average reward" over
# its 3 runs; the paper does not say over how many episodes it averages. Missing entries are
# numbers the paper does not give.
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

# The claims, as comparisons the report tests, in pre-declared families. Holm's correction runs
# over the claims of one family (under each metric separately); scripts/stats.py `verdict` turns
# the numbers into words by the rule written in its docstring (and in docs/reproduction.md).
#
# A family's `measure` picks its metrics (scripts/metrics.py MEASURES):
#   performance  primary greedy_final; secondary last100, best100; shown: last50, whole_run,
#                greedy_auc
#   efficiency   primary first_eval_solve; secondary solve_episode; shown: greedy_auc
# A claim compares run scores of model x with those of model y in env (labels as in the sweep;
# a claim whose models a sweep does not have is "not run" there and is not in its family):
#   better         x better than y (higher return; under efficiency: fewer episodes)
#   no_difference  x and y do not differ (equivalence within the margin)
#   less_std       x varies less across seeds than y: P(|x - median x| < |y - median y|)
#   x_within       (efficiency, optional) the size the paper states: every x run within that
#                  many episodes, else "direction reproduced, size not"
# The families were declared on 2026-12-14, after the 3- and 10-seed data had been seen (the
# first two restate the claims judged since the first report; the efficiency claims for
# MountainCar N=6 and 8 and for Acrobot are new): verdicts from them are provisional until v2.
families:
  paper_performance:
    title: "The paper's final-performance claims (abstract, Section 5)"
    measure: performance
    claims:
      cartpole_n4_beats_mlp:
        text: "CartPole: Ch-DQN N=4 outperforms the MLP baseline (347.9 vs 250.5, about +39%)"
        env: cartpole
        kind: better
        x: cheb4
        y: mlp
      cartpole_n8_below_mlp:
        text: "CartPole: a high degree (N=8) is detrimental (144.0, below the MLP's 250.5)"
        env: cartpole
        kind: better
        x: mlp
        y: cheb8
      cartpole_n4_beats_n8:
        text: "CartPole: N=4 is better than N=8 (347.9 vs 144.0)"
        env: cartpole
        kind: better
        x: cheb4
        y: cheb8
      mountaincar_cheb4_beats_mlp:
        text: "MountainCar: Ch-DQN N=4 outperforms the MLP (about -112 vs -132.3)"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
      mountaincar_cheb6_beats_mlp:
        text: "MountainCar: Ch-DQN N=6 outperforms the MLP (about -112 vs -132.3)"
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
      mountaincar_cheb8_beats_mlp:
        text: "MountainCar: Ch-DQN N=8 outperforms the MLP (about -112 vs -132.3)"
        env: mountaincar
        kind: better
        x: cheb8
        y: mlp
      mountaincar_cheb_more_stable:
        text: "MountainCar: Ch-DQN has lower variance across seeds (sigma about 3.0 vs 18.5)"
        env: mountaincar
        kind: less_std
        x: cheb4
        y: mlp
      acrobot_n8_beats_mlp:
        text: "Acrobot: Ch-DQN N=8 finds a better policy than the MLP (-85.5 vs -86.0)"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
      acrobot_n4_below_mlp:
        text: "Acrobot: N=4 fails to match the MLP baseline"
        env: acrobot
        kind: better
        x: mlp
        y: cheb4
      acrobot_n6_below_mlp:
        text: "Acrobot: N=6 fails to match the MLP baseline"
        env: acrobot
        kind: better
        x: mlp
        y: cheb6
  paper_efficiency:
    title: "The paper's sample-efficiency claims (Section 5.2, 5.3; Figure 3's caption)"
    measure: efficiency
    claims:
      mountaincar_cheb4_solves_faster:
        text: "MountainCar: Ch-DQN N=4 solves in under 600 episodes, the MLP needs over 1600"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
        x_within: 600
      mountaincar_cheb6_solves_faster:
        text: "MountainCar: Ch-DQN N=6 solves in under 600 episodes, the MLP needs over 1600"
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
        x_within: 600
      mountaincar_cheb8_solves_faster:
        text: "MountainCar: Ch-DQN N=8 solves in under 600 episodes, the MLP needs over 1600"
        env: mountaincar
        kind: better
        x: cheb8
        y: mlp
        x_within: 600
      acrobot_n8_solves_faster:
        text: "Acrobot: Ch-DQN (N=8) reliably solves the task faster than the baseline"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
      acrobot_n8_more_consistent:
        text: "Acrobot: Ch-DQN (N=8) has more consistent sample efficiency than the variable baseline"
        env: acrobot
        kind: less_std
        x: cheb8
        y: mlp
  # The controls of experiments/sweeps/ablations.yaml (docs/history.md, "What explains the
  # difference at 10 seeds"): Section 5.4 credits "the architectural advantage of the Chebyshev basis"; if
  # so, Ch-DQN beats the MLP fed the same normalised input, the MLP with as many parameters, and
  # a cosine basis of the same size, while normalisation or width alone change nothing.
  ablation_controls:
    title: "Ablation controls: is it the Chebyshev basis? (Section 5.4)"
    measure: performance
    claims:
      cartpole_cheb_beats_mlp:
        text: "CartPole: Ch-DQN beats the MLP (the paper's comparison)"
        env: cartpole
        kind: better
        x: cheb
        y: mlp
      cartpole_cheb_beats_mlp_norm:
        text: "CartPole: Ch-DQN beats the MLP on the same normalised input (basis, not normalisation)"
        env: cartpole
        kind: better
        x: cheb
        y: mlp_norm
      cartpole_mlp_norm_equals_mlp:
        text: "CartPole: normalising the MLP's input alone changes nothing"
        env: cartpole
        kind: no_difference
        x: mlp_norm
        y: mlp
      cartpole_cheb_beats_mlp_wide:
        text: "CartPole: Ch-DQN beats an MLP with as many parameters (basis, not capacity)"
        env: cartpole
        kind: better
        x: cheb
        y: mlp_wide
      cartpole_mlp_wide_equals_mlp:
        text: "CartPole: widening the MLP alone changes nothing"
        env: cartpole
        kind: no_difference
        x: mlp_wide
        y: mlp
      cartpole_cheb_beats_fourier:
        text: "CartPole: Ch-DQN beats a cosine basis of the same size (Chebyshev specifically)"
        env: cartpole
        kind: better
        x: cheb
        y: fourier
      cartpole_cheb_beats_fourier_coupled:
        text: "CartPole: Ch-DQN beats the coupled Fourier basis (Konidaris et al.)"
        env: cartpole
        kind: better
        x: cheb
        y: fourier_coupled
      mountaincar_cheb_beats_mlp:
        text: "MountainCar: Ch-DQN beats the MLP (the paper's comparison)"
        env: mountaincar
        kind: better
        x: cheb
        y: mlp
      mountaincar_cheb_beats_mlp_norm:
        text: "MountainCar: Ch-DQN beats the MLP on the same normalised input (basis, not normalisation)"
        env: mountaincar
        kind: better
        x: cheb
        y: mlp_norm
      mountaincar_mlp_norm_equals_mlp:
        text: "MountainCar: normalising the MLP's input alone changes nothing"
        env: mountaincar
        kind: no_difference
        x: mlp_norm
        y: mlp
      mountaincar_cheb_beats_mlp_wide:
        text: "MountainCar: Ch-DQN beats an MLP with as many parameters (basis, not capacity)"
        env: mountaincar
        kind: better
        x: cheb
        y: mlp_wide
      mountaincar_mlp_wide_equals_mlp:
        text: "MountainCar: widening the MLP alone changes nothing"
        env: mountaincar
        kind: no_difference
        x: mlp_wide
        y: mlp
      mountaincar_cheb_beats_fourier:
        text: "MountainCar: Ch-DQN beats a cosine basis of the same size (Chebyshev specifically)"
        env: mountaincar
        kind: better
        x: cheb
        y: fourier
      mountaincar_cheb_beats_fourier_coupled:
        text: "MountainCar: Ch-DQN beats the coupled Fourier basis (Konidaris et al.)"
        env: mountaincar
        kind: better
        x: cheb
        y: fourier_coupled
      acrobot_cheb_beats_mlp:
        text: "Acrobot: Ch-DQN (N=8) beats the MLP (the paper's comparison)"
        env: acrobot
        kind: better
        x: cheb
        y: mlp
      acrobot_cheb_beats_mlp_norm:
        text: "Acrobot: Ch-DQN beats the MLP on the same normalised input (basis, not normalisation)"
        env: acrobot
        kind: better
        x: cheb
        y: mlp_norm
      acrobot_mlp_norm_equals_mlp:
        text: "Acrobot: normalising the MLP's input alone changes nothing"
        env: acrobot
        kind: no_difference
        x: mlp_norm
        y: mlp
      acrobot_cheb_beats_mlp_wide:
        text: "Acrobot: Ch-DQN beats an MLP with as many parameters (basis, not capacity)"
        env: acrobot
        kind: better
        x: cheb
        y: mlp_wide
      acrobot_mlp_wide_equals_mlp:
        text: "Acrobot: widening the MLP alone changes nothing"
        env: acrobot
        kind: no_difference
        x: mlp_wide
        y: mlp
      acrobot_cheb_beats_fourier:
        text: "Acrobot: Ch-DQN beats a cosine basis of the same size (Chebyshev specifically)"
        env: acrobot
        kind: better
        x: cheb
        y: fourier
