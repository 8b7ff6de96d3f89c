# The v2 study's claims, as data, in the families docs/protocol.md pre-registers (committed
# before any v2 evaluation run). scripts/report.py applies scripts/stats.py's verdict rule to
# each: Holm within a family, under each metric of the family's measure separately; a verdict
# is robust only if it is the same under the primary and every secondary metric.
#
# measure (scripts/metrics.py MEASURES): performance (primary greedy_final; secondary last100,
# best100), efficiency (primary first_eval_solve; secondary solve_episode), area (primary
# greedy_auc; secondary whole_run, first_eval_solve).
# kind: better (x better than y), no_difference (equivalent within the family's margin),
# less_std (x varies less across seeds), matches_or_beats (x better than or equivalent to y);
# x_within: the stated size (every x run within that many episodes).
# margin: the TOST equivalence margin on P(X > Y) (default [0.36, 0.64]; v2: [0.29, 0.71]).
# The paper's numbers beside ours: experiments/paper_results.yaml.
protocol: v2
margin: [0.29, 0.71]
families:
  paper_performance:
    title: "The paper's final-performance claims (abstract, Section 5, conclusion)"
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
        text: "MountainCar: Ch-DQN N=4 outperforms the MLP (about -112 vs -132.3; 'more optimal policies')"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
      mountaincar_cheb6_beats_mlp:
        text: "MountainCar: Ch-DQN N=6 outperforms the MLP (about -112 vs -132.3; 'more optimal policies')"
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
      mountaincar_cheb8_beats_mlp:
        text: "MountainCar: Ch-DQN N=8 outperforms the MLP (about -112 vs -132.3; 'more optimal policies')"
        env: mountaincar
        kind: better
        x: cheb8
        y: mlp
      acrobot_n8_beats_mlp:
        text: "Acrobot: Ch-DQN N=8 finds a better policy than the strong MLP (-85.5 vs -86.0; 'more optimal policies')"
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
  paper_stability:
    title: "The paper's stability claim (Section 5.2)"
    measure: performance
    claims:
      mountaincar_cheb4_more_stable:
        text: "MountainCar: Ch-DQN N=4 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        env: mountaincar
        kind: less_std
        x: cheb4
        y: mlp
      mountaincar_cheb6_more_stable:
        text: "MountainCar: Ch-DQN N=6 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        env: mountaincar
        kind: less_std
        x: cheb6
        y: mlp
      mountaincar_cheb8_more_stable:
        text: "MountainCar: Ch-DQN N=8 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        env: mountaincar
        kind: less_std
        x: cheb8
        y: mlp
  paper_speed:
    title: "The paper's speed-to-solve claims (Section 5.2, 5.3)"
    measure: efficiency
    claims:
      mountaincar_cheb4_solves_faster:
        text: "MountainCar: Ch-DQN N=4 solves in under 600 episodes, the MLP needs over 1,600 (about 3x)"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
        x_within: 600
      mountaincar_cheb6_solves_faster:
        text: "MountainCar: Ch-DQN N=6 solves in under 600 episodes, the MLP needs over 1,600 (about 3x)"
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
        x_within: 600
      mountaincar_cheb8_solves_faster:
        text: "MountainCar: Ch-DQN N=8 solves in under 600 episodes, the MLP needs over 1,600 (about 3x)"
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
        text: "Acrobot: Ch-DQN (N=8) solves more consistently than the variable baseline"
        env: acrobot
        kind: less_std
        x: cheb8
        y: mlp
  paper_area:
    title: "The conclusion's sample-efficiency claims (area under the greedy curve)"
    measure: area
    claims:
      cartpole_n4_sample_efficiency:
        text: "CartPole: Ch-DQN N=4 is more sample-efficient than the MLP (conclusion)"
        env: cartpole
        kind: better
        x: cheb4
        y: mlp
      acrobot_n8_sample_efficiency:
        text: "Acrobot: Ch-DQN N=8 is more sample-efficient than the MLP (conclusion)"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
  paper_conclusion:
    title: "The conclusion: Ch-DQN consistently matches or outperforms the baseline"
    measure: performance
    claims:
      cartpole_cheb4_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=4 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: cartpole
        kind: matches_or_beats
        x: cheb4
        y: mlp
      cartpole_cheb6_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=6 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: cartpole
        kind: matches_or_beats
        x: cheb6
        y: mlp
      cartpole_cheb8_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=8 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: cartpole
        kind: matches_or_beats
        x: cheb8
        y: mlp
      mountaincar_cheb4_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=4 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: mountaincar
        kind: matches_or_beats
        x: cheb4
        y: mlp
      mountaincar_cheb6_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=6 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: mountaincar
        kind: matches_or_beats
        x: cheb6
        y: mlp
      mountaincar_cheb8_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=8 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: mountaincar
        kind: matches_or_beats
        x: cheb8
        y: mlp
      acrobot_cheb4_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=4 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: acrobot
        kind: matches_or_beats
        x: cheb4
        y: mlp
      acrobot_cheb6_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=6 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: acrobot
        kind: matches_or_beats
        x: cheb6
        y: mlp
      acrobot_cheb8_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=8 matches or outperforms the MLP ('consistently matches or outperforms the baseline')"
        env: acrobot
        kind: matches_or_beats
        x: cheb8
        y: mlp
  controls:
    title: "Controls: is it the Chebyshev basis? (Section 5.4)"
    measure: performance
    claims:
      cartpole_cheb_beats_mlp_norm:
        text: "CartPole: Ch-DQN (cheb4) beats the MLP on the same normalised input (basis, not normalisation)"
        env: cartpole
        kind: better
        x: cheb4
        y: mlp_norm
      cartpole_cheb_beats_mlp_wide:
        text: "CartPole: Ch-DQN (cheb4) beats an MLP with as many parameters (basis, not capacity)"
        env: cartpole
        kind: better
        x: cheb4
        y: mlp_wide
      cartpole_cheb_beats_fourier:
        text: "CartPole: Ch-DQN (cheb4) beats a cosine basis of the same size (Chebyshev specifically)"
        env: cartpole
        kind: better
        x: cheb4
        y: fourier
      cartpole_cheb_beats_fourier_coupled:
        text: "CartPole: Ch-DQN (cheb4) beats the coupled Fourier basis (Konidaris et al.)"
        env: cartpole
        kind: better
        x: cheb4
        y: fourier_coupled
      mountaincar_cheb_beats_mlp_norm:
        text: "MountainCar: Ch-DQN (cheb4) beats the MLP on the same normalised input (basis, not normalisation)"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp_norm
      mountaincar_cheb_beats_mlp_wide:
        text: "MountainCar: Ch-DQN (cheb4) beats an MLP with as many parameters (basis, not capacity)"
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp_wide
      mountaincar_cheb_beats_fourier:
        text: "MountainCar: Ch-DQN (cheb4) beats a cosine basis of the same size (Chebyshev specifically)"
        env: mountaincar
        kind: better
        x: cheb4
        y: fourier
      mountaincar_cheb_beats_fourier_coupled:
        text: "MountainCar: Ch-DQN (cheb4) beats the coupled Fourier basis (Konidaris et al.)"
        env: mountaincar
        kind: better
        x: cheb4
        y: fourier_coupled
      acrobot_cheb_beats_mlp_norm:
        text: "Acrobot: Ch-DQN (cheb8) beats the MLP on the same normalised input (basis, not normalisation)"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp_norm
      acrobot_cheb_beats_mlp_wide:
        text: "Acrobot: Ch-DQN (cheb8) beats an MLP with as many parameters (basis, not capacity)"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp_wide
      acrobot_cheb_beats_fourier:
        text: "Acrobot: Ch-DQN (cheb8) beats a cosine basis of the same size (Chebyshev specifically)"
        env: acrobot
        kind: better
        x: cheb8
        y: fourier
  equivalences:
    title: "Equivalences: a cosine basis does as well (our hypothesis from the 10-seed ablations)"
    measure: performance
    claims:
      cartpole_cheb_equals_fourier:
        text: "CartPole: Ch-DQN (cheb4) and a cosine basis of the same size do equally well"
        env: cartpole
        kind: no_difference
        x: cheb4
        y: fourier
      mountaincar_cheb_equals_fourier:
        text: "MountainCar: Ch-DQN (cheb4) and a cosine basis of the same size do equally well"
        env: mountaincar
        kind: no_difference
        x: cheb4
        y: fourier
      acrobot_cheb_equals_fourier:
        text: "Acrobot: Ch-DQN (cheb8) and a cosine basis of the same size do equally well"
        env: acrobot
        kind: no_difference
        x: cheb8
        y: fourier
  out_of_sample:
    title: "Out of sample: Pendulum-v1 (not used to form hypotheses)"
    measure: performance
    claims:
      pendulum_cheb4_beats_mlp:
        text: "Pendulum: Ch-DQN N=4 outperforms the MLP"
        env: pendulum
        kind: better
        x: cheb4
        y: mlp
      pendulum_cheb6_beats_mlp:
        text: "Pendulum: Ch-DQN N=6 outperforms the MLP"
        env: pendulum
        kind: better
        x: cheb6
        y: mlp
      pendulum_cheb8_beats_mlp:
        text: "Pendulum: Ch-DQN N=8 outperforms the MLP"
        env: pendulum
        kind: better
        x: cheb8
        y: mlp
      pendulum_cheb4_beats_mlp_norm:
        text: "Pendulum: Ch-DQN N=4 beats mlp_norm (basis, not normalisation)"
        env: pendulum
        kind: better
        x: cheb4
        y: mlp_norm
      pendulum_cheb4_beats_mlp_wide:
        text: "Pendulum: Ch-DQN N=4 beats mlp_wide (basis, not capacity)"
        env: pendulum
        kind: better
        x: cheb4
        y: mlp_wide
      pendulum_cheb4_beats_fourier:
        text: "Pendulum: Ch-DQN N=4 beats fourier (Chebyshev specifically)"
        env: pendulum
        kind: better
        x: cheb4
        y: fourier
      pendulum_cheb4_beats_fourier_coupled:
        text: "Pendulum: Ch-DQN N=4 beats fourier_coupled (the coupled Fourier basis)"
        env: pendulum
        kind: better
        x: cheb4
        y: fourier_coupled
  shaping:
    title: "Acrobot's shaping: the Acrobot comparison under potential-based shaping (sweep v2_shaping)"
    measure: performance
    claims:
      acrobot_potential_n8_beats_mlp:
        text: "Acrobot with potential-based shaping: Ch-DQN N=8 finds a better policy than the MLP"
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
