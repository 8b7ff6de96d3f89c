# The v3 study's protocol, as data: the design, the metrics, the confirmatory test units and the
# claims that read them. docs/protocol_v3.md is the text (every choice with its argument); this
# file is what code reads (scripts/plan_compute.py, scripts/power_v3.py, and the report once it
# implements docs/protocol_v3.md, "What the report code must implement"). Committed before any
# v3 run; changes after the first v3 run only as numbered amendments (docs/protocol_v3.md,
# "Amendments"), listed at the end of this file.
#
# Schema: protocol_v2.yaml's as far as it goes (protocol, margin, families -> claims with text,
# env, kind, x, y, x_within), plus
#   alpha, procedure          one study-wide procedure over every confirmatory hypothesis
#   design                    envs, budgets, evaluation points, grid, seeds, models, stages
#   measures                  per measure: the primary metric per env, and the other metrics
#   units                     the confirmatory tests; each is tested once, whatever reads it
#   families.<f>.confirmatory true: its claims read confirmatory units; false: exploratory
#   claims.<c>.unit           the unit the claim reads (claims of one unit share its tests)
#   claims.<c>.source         where the paper (or [BASES], or v2) makes the claim
#   claims.<c>.envs           a claim about the average over environments (kind as usual)
#   claims.<c>.size           the stated size of a speed claim, in parts (all must hold)
#   compute                   the cap, the cost assumptions and the declared order of cuts
protocol: v3
alpha: 0.05
margin: [0.36, 0.64]          # Vargha-Delaney "medium" (A = 0.64) and its mirror
procedure: holm               # one Holm step-down over every confirmatory hypothesis (64);
                              # Holm-Shaffer is shown beside it in the power analysis only

# ----------------------------------------------------------------------------------- design
design:
  envs:
    cartpole:
      config: experiments/configs/cartpole.yaml
      obs_dim: 4
      budget_steps: 100000
      eval_every_steps: 5000          # 20 greedy points
      reference_degree: 4
      decay_steps: [10000, 30000]     # 0.1 and 0.3 of the budget
      bound: {kind: ceiling, value: 500}
    mountaincar:
      config: experiments/configs/mountaincar.yaml
      obs_dim: 2
      budget_steps: 400000            # >= 2,000 episodes for every run (200 steps at most each)
      eval_every_steps: 20000         # 20 greedy points
      reference_degree: 4
      decay_steps: [40000, 120000]
      bound: {kind: floor, value: -200}
    acrobot:
      config: experiments/configs/acrobot.yaml   # the paper's additive height bonus
      obs_dim: 6
      budget_steps: 100000
      eval_every_steps: 5000
      reference_degree: 8
      decay_steps: [10000, 30000]
      bound: {kind: floor, value: -500}
    pendulum:
      config: experiments/configs/pendulum.yaml
      obs_dim: 3
      budget_steps: 100000
      eval_every_steps: 5000
      reference_degree: 4
      decay_steps: [10000, 30000]
      bound: null
  eval_episodes: 20                   # per greedy point, on a stream of its own per (seed, point)
  fixed:                              # everything not in the grid, as v2 (docs/protocol.md)
    budget.episodes: 0
    evaluation.every_episodes: 0
    evaluation.episodes: 20
    network.implementation: fast
    dqn.learning_starts: 1000
    dqn.replay_capacity: 50000
    dqn.batch_size: 64
    dqn.gamma: 0.99
    dqn.loss: mse
    dqn.train_every: 1
    exploration.epsilon_start: 1.0
    exploration.epsilon_end: 0.05
  grid:                               # the same 12 points for every model of an env
    dqn.learning_rate: [2.5e-4, 5.0e-4, 1.0e-3]
    exploration.decay_steps: per_env  # design.envs.<env>.decay_steps
    dqn.target_update_every: [500, 2000]
  seeds:
    tuning: [300, 309]                # inclusive ranges; disjoint from every other set (v2 used
                                      # 100-104; v3 evaluates CartPole and Pendulum on 0-199)
    evaluation:                       # per tier; tier 1 per env where it differs
      tier1: [0, 99]
      tier1_by_env: {cartpole: [0, 199], pendulum: [0, 199]}
      tier2: [0, 49]
    winners_curse: [0, 9]             # grid points #2 and #3 of each cell; #1's are its
                                      # evaluation runs of the same seeds
    timing: [900, 909]                # the timing gate only (docs/protocol_v3.md, "Compute")
  # Models. `ref` is the env's reference_degree. Labels without a degree name the family at
  # network.degree (as v2's `fourier`); the derived label of each is given for the reader.
  models:
    mlp:             {tier: 1, set: {network.basis: none}}
    cheb4:           {tier: 1, set: {network.basis: chebyshev, network.degree: 4}}
    cheb6:           {tier: 1, set: {network.basis: chebyshev, network.degree: 6}}
    cheb8:           {tier: 1, set: {network.basis: chebyshev, network.degree: 8}}
    mlp_norm:        {tier: 1, set: {network.basis: none, network.normalize_input: true}}
    mlp_wide:        {tier: 1, set: {network.basis: none, network.match_chebyshev_parameters: true, network.degree: ref}}
    fourier:         {tier: 1, set: {network.basis: fourier, network.degree: ref}}
    fourier_coupled: {tier: 2, set: {network.basis: fourier_coupled, network.degree: ref},
                      envs: [mountaincar, pendulum]}   # CartPole: 625 features, 8x the cost; Acrobot: 9^6
    legendre:        {tier: 2, set: {network.basis: legendre, network.degree: ref}}          # legendre4 (legendre8 on Acrobot)
    rff:             {tier: 2, set: {network.basis: random_fourier, network.random_fourier.features: features_ref,
                                     network.random_fourier.sigma: 3.141592653589793}}
    lff:             {tier: 2, set: {network.basis: learned_fourier, network.learned_fourier.features: features_ref,
                                     network.learned_fourier.sigma: 3.141592653589793}}
    rbf:             {tier: 2, set: {network.basis: rbf, network.degree: ref, network.rbf.width: 1.0}}   # rbf4 (rbf8)
    chebykan:        {tier: 2, set: {network.basis: chebyshev_kan, network.degree: ref}}     # chebykan4 (chebykan8)
    mlp_ln:          {tier: 2, set: {network.basis: none, network.layer_norm: true}}
    cheb_ln:         {tier: 2, set: {network.basis: chebyshev, network.degree: ref, network.layer_norm: true}}  # cheb4_ln (cheb8_ln)
  # features_ref = obs_dim x (reference_degree + 1): the reference Ch-DQN's feature count
  # (CartPole 20, MountainCar 10, Acrobot 54, Pendulum 15).
  reference_model: {cartpole: cheb4, mountaincar: cheb4, acrobot: cheb8, pendulum: cheb4}
  selection:                          # scripts/select_tuned.py's rule, with one more tie key
    metric: primary_performance       # the env's primary performance metric (measures below)
    statistic: mean                   # over the 10 tuning seeds; diverged = -inf
    ties: [higher_median, lower dqn.learning_rate, lower exploration.decay_steps,
           lower dqn.target_update_every]
  stages:                             # in this order; each commits its outputs before the next
    - {name: timing_gate, runs: "every (env, model) cell, seeds 900-909, 10% of its budget; wall_s only"}
    - {name: v3_tune, runs: "every (env, model) cell x 12 grid points x tuning seeds 300-309"}
    - {name: select, writes: "experiments/tuned/v3.yaml (point #1) and experiments/tuned/v3_wc.yaml (points #2, #3 of each cell)"}
    - {name: v3, runs: "every (env, model) cell at its point #1, evaluation seeds (tier 1: 0-199 on CartPole and Pendulum, 0-99 on MountainCar and Acrobot; tier 2: 0-49)"}
    - {name: v3_wc, runs: "every (env, model) cell at its points #2 and #3, seeds 0-9"}

# ---------------------------------------------------------------------------------- metrics
# greedy_final5 (new): mean of eval_mean over the last 5 of the 20 greedy points (100 greedy
# episodes, the last quarter of the budget). last100, best100, last50, whole_run, greedy_auc,
# solve_episode, first_eval_solve: scripts/metrics.py (greedy_auc: the mean of all 20 points).
measures:
  performance:
    primary: {cartpole: last100, default: greedy_final5}
    metrics: [greedy_final5, last100, best100, last50, whole_run, greedy_auc]
  efficiency:                          # speed to solve, at episode resolution
    primary: {default: solve_episode}
    metrics: [solve_episode, first_eval_solve, greedy_auc]
  area:
    primary: {default: greedy_auc}
    metrics: [greedy_auc, whole_run, first_eval_solve]
  spread:                              # Brown-Forsythe on the performance primary
    primary: {default: primary_performance}
    metrics: [greedy_final5, last100, best100, last50, whole_run, greedy_auc]
  spread_efficiency:                   # Brown-Forsythe on the training solve episode
    primary: {default: solve_episode}
    metrics: [solve_episode, first_eval_solve]

# ------------------------------------------------------------------------------------ units
# The confirmatory tests. test: rank (per env: Mann-Whitney p, two-sided, normal approximation
# with tie and continuity corrections at n > 50; TOST of P(X > Y) by Brunner-Munzel), spread
# (Brown-Forsythe, two-sided; no equivalence test), averaged (P(X > Y) averaged over `envs`:
# stratified rank test with the permutation variance, and TOST with the Brunner-Munzel
# variance). A rank or averaged unit has two hypotheses (difference, equivalence), a spread
# unit one. Pairs are unordered here; each claim gives its own orientation.
units:
  P01: {test: rank, measure: performance, env: cartpole, pair: [cheb4, mlp]}
  P02: {test: rank, measure: performance, env: cartpole, pair: [cheb8, mlp]}
  P03: {test: rank, measure: performance, env: cartpole, pair: [cheb4, cheb8]}
  P04: {test: rank, measure: performance, env: cartpole, pair: [cheb6, mlp]}
  P05: {test: rank, measure: performance, env: mountaincar, pair: [cheb4, mlp]}
  P06: {test: rank, measure: performance, env: mountaincar, pair: [cheb6, mlp]}
  P07: {test: rank, measure: performance, env: mountaincar, pair: [cheb8, mlp]}
  P08: {test: rank, measure: performance, env: acrobot, pair: [cheb8, mlp]}
  P09: {test: rank, measure: performance, env: acrobot, pair: [cheb4, mlp]}
  P10: {test: rank, measure: performance, env: acrobot, pair: [cheb6, mlp]}
  P11: {test: rank, measure: performance, env: cartpole, pair: [cheb4, mlp_wide]}
  P12: {test: rank, measure: performance, env: mountaincar, pair: [cheb4, mlp_wide]}
  P13: {test: rank, measure: performance, env: acrobot, pair: [cheb8, mlp_wide]}
  P14: {test: spread, measure: spread, env: mountaincar, pair: [cheb4, mlp]}
  P15: {test: spread, measure: spread, env: mountaincar, pair: [cheb6, mlp]}
  P16: {test: spread, measure: spread, env: mountaincar, pair: [cheb8, mlp]}
  P17: {test: rank, measure: efficiency, env: mountaincar, pair: [cheb4, mlp]}
  P18: {test: rank, measure: efficiency, env: mountaincar, pair: [cheb6, mlp]}
  P19: {test: rank, measure: efficiency, env: mountaincar, pair: [cheb8, mlp]}
  P20: {test: rank, measure: efficiency, env: acrobot, pair: [cheb8, mlp]}
  P21: {test: spread, measure: spread_efficiency, env: acrobot, pair: [cheb8, mlp]}
  P22: {test: rank, measure: area, env: cartpole, pair: [cheb4, mlp]}
  P23: {test: rank, measure: area, env: acrobot, pair: [cheb8, mlp]}
  P24: {test: rank, measure: performance, env: pendulum, pair: [cheb4, mlp]}
  # [BASES]: task-averaged P(X > Y) over the envs where both models run (cheb_ref: the env's
  # reference_model).
  B01: {test: averaged, measure: performance, envs: all, pair: [cheb_ref, fourier]}
  B02: {test: averaged, measure: performance, envs: all, pair: [cheb_ref, legendre]}
  B03: {test: averaged, measure: performance, envs: all, pair: [fourier, rff]}
  B04: {test: averaged, measure: performance, envs: all, pair: [lff, rff]}
  B05: {test: averaged, measure: performance, envs: all, pair: [cheb_ref, chebykan]}
  B06: {test: averaged, measure: performance, envs: [mountaincar, pendulum], pair: [fourier_coupled, fourier]}
  B07: {test: averaged, measure: performance, envs: all, pair: [cheb_ref, rbf]}
  B08: {test: averaged, measure: performance, envs: all, pair: [cheb_ref, mlp_norm]}
  B09: {test: averaged, measure: performance, envs: all, pair: [mlp_ln, mlp]}
  B10: {test: averaged, measure: performance, envs: all, pair: [cheb_ln, mlp_ln]}

# --------------------------------------------------------------------------------- families
# Families group claims for reading; they are not error-control families. Every confirmatory
# unit enters the one study-wide procedure once. kind: better, no_difference,
# matches_or_beats (v2's words), less_spread (Brown-Forsythe; reproduced / contradicted /
# inconclusive, no "equivalent").
families:
  paper_performance:
    title: "The paper's final-performance claims (abstract, Section 5, conclusion)"
    confirmatory: true
    measure: performance
    claims:
      cartpole_n4_beats_mlp:
        text: "CartPole: Ch-DQN N=4 outperforms the MLP baseline (347.9 vs 250.5, about +39%)"
        source: abstract; Section 5.1
        env: cartpole
        kind: better
        x: cheb4
        y: mlp
        unit: P01
      cartpole_n8_below_mlp:
        text: "CartPole: a high degree (N=8) is detrimental (144.0, below the MLP's 250.5)"
        source: abstract; Section 5.1
        env: cartpole
        kind: better
        x: mlp
        y: cheb8
        unit: P02
      cartpole_n4_beats_n8:
        text: "CartPole: N=4 is better than N=8 (347.9 vs 144.0)"
        source: Section 5.1
        env: cartpole
        kind: better
        x: cheb4
        y: cheb8
        unit: P03
      mountaincar_cheb4_beats_mlp:
        text: "MountainCar: Ch-DQN N=4 outperforms the MLP (about -112 vs -132.3)"
        source: Section 5.2; conclusion ('more optimal ... final policy')
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
        unit: P05
      mountaincar_cheb6_beats_mlp:
        text: "MountainCar: Ch-DQN N=6 outperforms the MLP (about -112 vs -132.3)"
        source: Section 5.2; conclusion
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
        unit: P06
      mountaincar_cheb8_beats_mlp:
        text: "MountainCar: Ch-DQN N=8 outperforms the MLP (about -112 vs -132.3)"
        source: Section 5.2; conclusion
        env: mountaincar
        kind: better
        x: cheb8
        y: mlp
        unit: P07
      acrobot_n8_beats_mlp:
        text: "Acrobot: Ch-DQN N=8 finds a better policy than the strong MLP (-85.5 vs -86.0)"
        source: Section 5.3; Section 6.1 ('more optimal final policies')
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
        unit: P08
      acrobot_n4_below_mlp:
        text: "Acrobot: N=4 fails to match the MLP baseline"
        source: Section 5.3
        env: acrobot
        kind: better
        x: mlp
        y: cheb4
        unit: P09
      acrobot_n6_below_mlp:
        text: "Acrobot: N=6 fails to match the MLP baseline"
        source: Section 5.3
        env: acrobot
        kind: better
        x: mlp
        y: cheb6
        unit: P10
  paper_capacity:
    title: "Network complexity: the gains are not capacity (Section 5.4)"
    confirmatory: true
    measure: performance
    claims:
      cartpole_cheb_beats_mlp_wide:
        text: "CartPole: Ch-DQN (cheb4) beats an MLP with as many parameters"
        source: Section 5.4
        env: cartpole
        kind: better
        x: cheb4
        y: mlp_wide
        unit: P11
      mountaincar_cheb_beats_mlp_wide:
        text: "MountainCar: Ch-DQN (cheb4) beats an MLP with as many parameters ('particularly on MountainCar')"
        source: Section 5.4
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp_wide
        unit: P12
      acrobot_cheb_beats_mlp_wide:
        text: "Acrobot: Ch-DQN (cheb8) beats an MLP with as many parameters"
        source: Section 5.4
        env: acrobot
        kind: better
        x: cheb8
        y: mlp_wide
        unit: P13
  paper_stability:
    title: "The paper's stability claim (Section 6.2): lower variance across seeds"
    confirmatory: true
    measure: spread
    claims:
      mountaincar_cheb4_more_stable:
        text: "MountainCar: Ch-DQN N=4 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        source: Section 6.2; conclusion ('more ... stable final policy')
        env: mountaincar
        kind: less_spread
        x: cheb4
        y: mlp
        unit: P14
      mountaincar_cheb6_more_stable:
        text: "MountainCar: Ch-DQN N=6 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        source: Section 6.2
        env: mountaincar
        kind: less_spread
        x: cheb6
        y: mlp
        unit: P15
      mountaincar_cheb8_more_stable:
        text: "MountainCar: Ch-DQN N=8 varies less across seeds than the MLP (sigma about 3 vs 18.5)"
        source: Section 6.2
        env: mountaincar
        kind: less_spread
        x: cheb8
        y: mlp
        unit: P16
  paper_speed:
    title: "The paper's speed-to-solve claims (Section 5.2, 5.3; conclusion)"
    confirmatory: true
    measure: efficiency
    claims:
      mountaincar_cheb4_solves_faster:
        text: "MountainCar: Ch-DQN N=4 solves in under 600 episodes, the MLP needs over 1,600 (nearly 3x)"
        source: Section 5.2; conclusion ('nearly 3-fold improvement in sample efficiency')
        env: mountaincar
        kind: better
        x: cheb4
        y: mlp
        unit: P17
        x_within: 600
        size: {x_within: 600, y_median_beyond: 1600, median_ratio_at_least: 2.5}
      mountaincar_cheb6_solves_faster:
        text: "MountainCar: Ch-DQN N=6 solves in under 600 episodes, the MLP needs over 1,600 (nearly 3x)"
        source: Section 5.2; conclusion
        env: mountaincar
        kind: better
        x: cheb6
        y: mlp
        unit: P18
        x_within: 600
        size: {x_within: 600, y_median_beyond: 1600, median_ratio_at_least: 2.5}
      mountaincar_cheb8_solves_faster:
        text: "MountainCar: Ch-DQN N=8 solves in under 600 episodes, the MLP needs over 1,600 (nearly 3x)"
        source: Section 5.2; conclusion
        env: mountaincar
        kind: better
        x: cheb8
        y: mlp
        unit: P19
        x_within: 600
        size: {x_within: 600, y_median_beyond: 1600, median_ratio_at_least: 2.5}
      acrobot_n8_solves_faster:
        text: "Acrobot: Ch-DQN (N=8) reliably solves the task faster than the baseline"
        source: Section 5.3
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
        unit: P20
      acrobot_n8_more_consistent:
        text: "Acrobot: Ch-DQN (N=8) solves more consistently than the variable baseline"
        source: Section 5.3
        env: acrobot
        kind: less_spread
        x: cheb8
        y: mlp
        unit: P21
  paper_area:
    title: "Learning more efficiently: area under the greedy curve (abstract, Section 5.3)"
    confirmatory: true
    measure: area
    claims:
      cartpole_n4_sample_efficiency:
        text: "CartPole: Ch-DQN N=4 learns more efficiently than the MLP"
        source: abstract ('can learn more efficiently')
        env: cartpole
        kind: better
        x: cheb4
        y: mlp
        unit: P22
      acrobot_n8_sample_efficiency:
        text: "Acrobot: Ch-DQN N=8 is more sample-efficient than the MLP ('more consistent sample efficiency')"
        source: Section 5.3
        env: acrobot
        kind: better
        x: cheb8
        y: mlp
        unit: P23
  paper_conclusion:
    title: "The conclusion: Ch-DQN consistently matches or outperforms a well-tuned baseline"
    confirmatory: true
    measure: performance
    claims:
      cartpole_cheb4_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=4 matches or outperforms the MLP"
        source: conclusion
        env: cartpole
        kind: matches_or_beats
        x: cheb4
        y: mlp
        unit: P01
      cartpole_cheb6_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=6 matches or outperforms the MLP"
        source: conclusion
        env: cartpole
        kind: matches_or_beats
        x: cheb6
        y: mlp
        unit: P04
      cartpole_cheb8_matches_or_beats_mlp:
        text: "CartPole: Ch-DQN N=8 matches or outperforms the MLP"
        source: conclusion
        env: cartpole
        kind: matches_or_beats
        x: cheb8
        y: mlp
        unit: P02
      mountaincar_cheb4_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=4 matches or outperforms the MLP"
        source: conclusion
        env: mountaincar
        kind: matches_or_beats
        x: cheb4
        y: mlp
        unit: P05
      mountaincar_cheb6_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=6 matches or outperforms the MLP"
        source: conclusion
        env: mountaincar
        kind: matches_or_beats
        x: cheb6
        y: mlp
        unit: P06
      mountaincar_cheb8_matches_or_beats_mlp:
        text: "MountainCar: Ch-DQN N=8 matches or outperforms the MLP"
        source: conclusion
        env: mountaincar
        kind: matches_or_beats
        x: cheb8
        y: mlp
        unit: P07
      acrobot_cheb4_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=4 matches or outperforms the MLP"
        source: conclusion
        env: acrobot
        kind: matches_or_beats
        x: cheb4
        y: mlp
        unit: P09
      acrobot_cheb6_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=6 matches or outperforms the MLP"
        source: conclusion
        env: acrobot
        kind: matches_or_beats
        x: cheb6
        y: mlp
        unit: P10
      acrobot_cheb8_matches_or_beats_mlp:
        text: "Acrobot: Ch-DQN N=8 matches or outperforms the MLP"
        source: conclusion
        env: acrobot
        kind: matches_or_beats
        x: cheb8
        y: mlp
        unit: P08
      pendulum_cheb4_matches_or_beats_mlp:
        text: "Pendulum (not in the paper): Ch-DQN N=4 matches or outperforms the MLP"
        source: conclusion, carried to a fourth environment
        env: pendulum
        kind: matches_or_beats
        x: cheb4
        y: mlp
        unit: P24
  v2_hypotheses:
    title: "Hypotheses formed on the v2 data"
    confirmatory: true
    measure: performance
    claims:
      pendulum_cheb4_equals_mlp:
        text: "Pendulum: Ch-DQN N=4 and the MLP do equally well (v2: equivalent at A = 0.71, not at 0.64)"
        source: v2 (docs/reproduction.md, Pendulum)
        env: pendulum
        kind: no_difference
        x: cheb4
        y: mlp
        unit: P24
  bases:
    title: "[BASES]: which property of the input layer matters (averaged over environments)"
    confirmatory: true
    measure: performance
    claims:
      polynomial_vs_periodic:
        text: "Polynomial vs periodic: the reference Ch-DQN and a cosine basis of the same size do equally well"
        source: "[BASES] (polynomial vs periodic); v2's 'a cosine basis does as well'"
        envs: all
        kind: no_difference
        x: cheb_ref
        y: fourier
        unit: B01
      chebyshev_vs_legendre:
        text: "Chebyshev specifically: Chebyshev and Legendre polynomials of the same degree (the same span) do equally well"
        source: "[BASES] (legendre); the paper's minimax and orthogonality arguments (Section 6.1, 6.2)"
        envs: all
        kind: no_difference
        x: cheb_ref
        y: legendre
        unit: B02
      fixed_vs_random_periodic:
        text: "Fixed vs random: a fixed per-dimension cosine basis beats Gaussian random Fourier features of the same count"
        source: "[BASES] (fixed vs random); Brellmann et al."
        envs: all
        kind: better
        x: fourier
        y: rff
        unit: B03
      random_vs_learned_periodic:
        text: "Random vs learned: learned Fourier features beat the same features left at their random draw"
        source: "[BASES] (random vs learned); Li & Pathak 2021"
        envs: all
        kind: better
        x: lff
        y: rff
        unit: B04
      chebyshev_vs_kan:
        text: "The KAN parametrisation (tanh squash, no first bias, KAN initialisation) and Ch-DQN do equally well"
        source: "[BASES] (chebyshev_kan)"
        envs: all
        kind: no_difference
        x: cheb_ref
        y: chebykan
        unit: B05
      per_dimension_vs_coupled:
        text: "Per-dimension vs coupled: Konidaris et al.'s coupled Fourier basis and the per-dimension one do equally well"
        source: "[BASES] (per-dimension vs coupled)"
        envs: [mountaincar, pendulum]
        kind: no_difference
        x: fourier_coupled
        y: fourier
        unit: B06
      global_vs_local:
        text: "Global vs local: Chebyshev polynomials and Gaussian bumps of the same count do equally well"
        source: "[BASES] (rbf)"
        envs: all
        kind: no_difference
        x: cheb_ref
        y: rbf
        unit: B07
      basis_vs_normalisation:
        text: "Basis, not normalisation: the reference Ch-DQN beats the MLP on the same normalised input"
        source: "[BASES] (normalisation only); the paper's Section 6.2 (conditioning)"
        envs: all
        kind: better
        x: cheb_ref
        y: mlp_norm
        unit: B08
      layernorm_helps_mlp:
        text: "Conditioning: LayerNorm after each hidden layer makes the MLP better"
        source: "[BASES] (layer_norm); PQN (Gallici et al. 2025)"
        envs: all
        kind: better
        x: mlp_ln
        y: mlp
        unit: B09
      basis_beyond_layernorm:
        text: "The basis still helps given LayerNorm: Ch-DQN with LayerNorm beats the MLP with LayerNorm"
        source: "[BASES] (normalisation only)"
        envs: all
        kind: better
        x: cheb_ln
        y: mlp_ln
        unit: B10
  exploratory:
    title: "Exploratory (not error-controlled with the confirmatory units; never in a summary)"
    confirmatory: false
    measure: performance
    claims:
      per_env_bases:
        text: "Each [BASES] contrast B01-B10 in each environment separately"
        expands: {units: [B01, B02, B03, B04, B05, B06, B07, B08, B09, B10], per: env}
      pendulum_cheb6_cheb8:
        text: "Pendulum: Ch-DQN N=6 and N=8 against the MLP"
        expands: {pairs: [[cheb6, mlp], [cheb8, mlp]], env: pendulum}
      bases_area_and_speed:
        text: "B01-B10 under the area (greedy AUC) and speed-to-solve measures"
        expands: {units: [B01, B02, B03, B04, B05, B06, B07, B08, B09, B10], measures: [area, efficiency]}
      floors_and_ceilings:
        text: "Fisher's exact test on the share of runs at the env's bound, every model against the MLP"
        expands: {env: all, against: mlp}

# ---------------------------------------------------------------------------------- compute
compute:
  cap_core_hours: 40                  # the whole study, at the timing gate's measured rates
  slots: 2
  packing: 0.98                       # measured for v2 (results/v2/rerun_cf1e0f2/compute.md)
  eval_overhead: 1.05                 # 20 greedy points instead of v2's 10 (docs/protocol_v3.md)
  # Until the timing gate has measured them: the cost per agent-step of the models v2 did not
  # run, as a multiple of a v2 cell of the same env. Learned bases 3.0 (they train through
  # autograd; [BASES] requires a fast path for a basis beyond 3x cheb4, so 3.0 is the bound);
  # LayerNorm 2.2 (no fused head: the reference path's measured whole-process cost, 4.85 s
  # against 2.23 s for Ch-DQN N=4, docs/performance.md "Results"); fixed bases 1.1 (features
  # once per env step; rbf and rff without a hand-written kernel), Legendre 1.0 (it has one).
  cost_assumptions:
    legendre: {like: cheb_ref, factor: 1.0}
    rbf: {like: cheb_ref, factor: 1.1}
    rff: {like: fourier, factor: 1.1}
    lff: {like: fourier, factor: 3.0}
    chebykan: {like: cheb_ref, factor: 3.0}
    mlp_ln: {like: mlp, factor: 2.2}
    cheb_ln: {like: cheb_ref, factor: 2.2}
  # Applied in this order, each on top of the ones before, until the estimate is within the
  # cap; decided by scripts/plan_compute.py from the timing gate's rates, before any v3 run.
  cuts:
    - {id: C1, tier2_evaluation_seeds: [0, 39], cost: "tier-2 contrasts at 40 instead of 50 seeds per env"}
    - {id: C2, drop_models: [cheb_ln], drop_units: [B10], cost: "question B10 (the basis beyond LayerNorm) not asked"}
    - {id: C3, drop_models: [rbf], drop_units: [B07], cost: "question B07 (global vs local) not asked"}
    - {id: C4, tier2_envs: [cartpole, mountaincar, pendulum], cost: "tier-2 models not on Acrobot: B-contrasts over 3 envs"}
    - {id: C5, grid: {dqn.target_update_every: [500]}, cost: "no target-period factor: 6 grid points (against issue item 2)"}

# ------------------------------------------------------------------------------- amendments
amendments: []
