// RunConfig: everything one training run needs, as plain typed structs with documented
// defaults. YAML is parsed into these once, at the edge (src/config/); the trainer never sees
// YAML. Every key (path, type, range, one-line doc) is declared once, in config_schema.cpp;
// the parser, the resolved config.yaml, the fingerprint, --set and docs/configuration.md's
// table all come from that table (the key path is the field path).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nets/basis.h"
#include "nets/implementation.h"

namespace chdqn {

struct NetworkConfig {
  std::string model;                          // label in run names and reports; empty: derived
                                              //   from the network (model_label below)
  std::string basis = std::string(kNoBasis);  // a registered basis (nets/basis.h): none,
                                              //   chebyshev, fourier, ...
  int degree = 4;                             // N of the basis (chebyshev: features T0..TN)
  BasisValues basis_values;                   // the basis' own keys: "<basis>.<key>" -> value for
                                              //   network.<basis>.<key> (absent: its default)
  bool layer_norm = false;                    // LayerNorm after each hidden Linear (before ReLU)
  std::vector<int> hidden = {64, 64};         // hidden layer widths (ReLU after each)
  std::string activation = "relu";            // only relu (the paper's)
  bool normalize_input = false;               // basis none: feed the normalised, clamped state
  bool match_chebyshev_parameters = false;    // basis none: widen the hidden layers to the
                                              //   parameter count of the Ch-DQN of `degree`
                                              //   (the mlp_wide control)
  // reference | fast: how the network computes (nets/implementation.h), the same numbers
  NetworkImplementation implementation = NetworkImplementation::kFast;

  bool operator==(const NetworkConfig&) const = default;
};

struct NormalizerConfig {
  std::vector<double> low;   // per observation dimension, mapped to -1 (default: per env)
  std::vector<double> high;  // per observation dimension, mapped to +1

  bool operator==(const NormalizerConfig&) const = default;
};

enum class LossKind { kMse, kHuber };

struct DqnConfig {
  double gamma = 0.99;          // discount (paper Table 1)
  double learning_rate = 1e-3;  // Adam step size
  double adam_beta1 = 0.9;      // Adam (PyTorch defaults)
  double adam_beta2 = 0.999;
  double adam_eps = 1e-8;
  int batch_size = 64;             // minibatch (paper Table 1)
  int replay_capacity = 50000;     // uniform replay memory (paper Table 1)
  int target_update_every = 500;   // C: hard copy theta- <- theta every C env steps (Table 1)
  int learning_starts = 1000;      // env steps before the first gradient step
  int train_every = 1;             // env steps per gradient step (1: Algorithm 1)
  LossKind loss = LossKind::kMse;  // mse (the paper's) | huber
  double huber_delta = 1.0;        // Huber threshold
  double max_grad_norm = 0.0;      // clip the global gradient norm; 0 = off

  bool operator==(const DqnConfig&) const = default;
};

struct ExplorationConfig {
  double epsilon_start = 1.0;   // epsilon at env step 0
  double epsilon_end = 0.05;    // epsilon after decay_steps (then constant)
  int64_t decay_steps = 10000;  // linear decay length in env steps

  bool operator==(const ExplorationConfig&) const = default;
};

struct BudgetConfig {
  int64_t episodes = 0;  // stop after this many training episodes (0: no episode limit)
  int64_t steps = 0;     // stop after this many env steps (0: no step limit); one must be > 0

  bool operator==(const BudgetConfig&) const = default;
};

struct EvaluationConfig {
  int every_episodes = 0;   // run a greedy evaluation every K training episodes (0: only at end)
  int64_t every_steps = 0;  // and at every multiple of this many env steps (0: off), each point
                            //   on its own seeded stream (the same start states for every model)
  int episodes = 10;        // greedy (epsilon = 0) episodes per evaluation

  bool operator==(const EvaluationConfig&) const = default;
};

struct CheckpointConfig {
  int every_episodes = 100;  // save a resumable checkpoint every K episodes (0: only on signal)

  bool operator==(const CheckpointConfig&) const = default;
};

enum class ShapingKind { kNone, kHeightBonus, kPotential };

struct RewardShapingConfig {
  ShapingKind kind = ShapingKind::kNone;  // none | height_bonus | potential
  double coef = 0.0;                      // bonus = coef * height (height_bonus), or the
                                          //   potential Phi = coef * height (potential)

  bool operator==(const RewardShapingConfig&) const = default;
};

struct SolveConfig {
  double threshold = 0.0;  // "solved" when the mean return of the last `window` training
  int window = 100;        //   episodes reaches this (default: Gymnasium's reward_threshold)

  bool operator==(const SolveConfig&) const = default;
};

struct PendulumConfig {
  std::vector<double> torque_levels = {-2, -1, 0, 1, 2};  // Pendulum-v1's discrete actions:
                                                          //   action i applies torque level i
  bool operator==(const PendulumConfig&) const = default;
};

struct RunConfig {
  std::string env = "CartPole-v1";                      // Gymnasium id
  uint64_t seed = 0;                                    // drives every random stream of the run
  std::string run_name = "{env}__{model}__seed{seed}";  // folder under out_dir; {env} {model}
                                                        //   {seed} are substituted
  std::string out_dir = "results/runs";
  NetworkConfig network;
  NormalizerConfig normalizer;
  DqnConfig dqn;
  ExplorationConfig exploration;
  BudgetConfig budget;
  EvaluationConfig evaluation;
  CheckpointConfig checkpoint;
  RewardShapingConfig reward_shaping;
  SolveConfig solve;
  PendulumConfig pendulum;
  int score_window = 100;  // final score = mean return of the last `score_window` episodes
  int threads = 1;         // LibTorch intra-op threads (parallelism comes from parallel runs)

  bool operator==(const RunConfig&) const = default;
};

// The version of the config file format this build writes (config.yaml's `config_version`).
// Version 1 (no config_version key) is read and migrated (docs/configuration.md, "Versions").
inline constexpr int kConfigVersion = 2;

std::string to_string(LossKind kind);
std::string to_string(ShapingKind kind);

// The shaping term added to a training reward for a step from height h_before to h_after.
inline double shaping_bonus(const RewardShapingConfig& s, double gamma, double h_before,
                            double h_after, bool terminated) {
  switch (s.kind) {
    case ShapingKind::kNone:
      return 0.0;
    case ShapingKind::kHeightBonus:  // the paper's Acrobot bonus
      return s.coef * h_after;
    case ShapingKind::kPotential:  // F = gamma Phi(s') - Phi(s), Phi(terminal) = 0 (Ng et al.)
      return gamma * (terminated ? 0.0 : s.coef * h_after) - s.coef * h_before;
  }
  return 0.0;
}

// Short env names used in run folders, from the registry's ids: CartPole-v1 -> cartpole.
std::string short_env_name(const std::string& env_id);

// The model label (docs/configuration.md, "Model labels"): a network that does not name one
// is labelled by what it is -
//   mlp, mlp_norm (normalize_input), mlp_wide<N> (match_chebyshev_parameters),
//   mlp_norm_wide<N>, cheb<N>, fourier<N>, fourier_coupled<N>   (N = network.degree).
std::string derived_model_label(const NetworkConfig& network);

// network.model if set, else derived_model_label.
std::string model_label(const NetworkConfig& network);

// Why `label` contradicts `network` (a label beginning with mlp, cheb or fourier names a
// network: family, optional degree, optional _suffix / -suffix), or "" if it does not.
std::string model_label_problem(const NetworkConfig& network, const std::string& label);

// Sets the network a label names (basis, normalize_input, match_chebyshev_parameters and, when
// the label has one, the degree) and network.model to it: apply_model_label(n, "cheb6").
// Throws ConfigError("network.model", ...) for a label that names no network.
void apply_model_label(NetworkConfig& network, const std::string& label);

// run_name with {env}, {model} and {seed} substituted.
std::string resolved_run_name(const RunConfig& config);

// Defaults that depend on the environment: normaliser bounds, solve threshold, hidden sizes.
RunConfig default_run_config(const std::string& env_id);

// The per-env default normaliser bounds (docs/networks.md justifies each).
NormalizerConfig default_normalizer(const std::string& env_id);

// Checks every value: each key against its range in the schema, then the rules that relate
// keys; throws ConfigError naming the key path and the problem.
void validate(const RunConfig& config);

// The selected basis' own key values with every key present (the env's defaults filled in),
// as NetworkConfig::basis_values holds them ("<basis>.<key>").
BasisValues canonical_basis_values(const RunConfig& config);

// The selected basis' own key values by key name ("sigma"), as nets/basis.h takes them.
BasisValues selected_basis_values(const NetworkConfig& network);

// Whether an environment has a height (reward shaping needs one).
bool env_has_height(const std::string& env_id);

}  // namespace chdqn
