#include "dqn/config.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/errors.h"
#include "envs/registry.h"
#include "nets/param_table.h"

namespace chdqn {

std::string to_string(LossKind kind) { return kind == LossKind::kMse ? "mse" : "huber"; }

std::string to_string(ShapingKind kind) {
  switch (kind) {
    case ShapingKind::kNone:
      return "none";
    case ShapingKind::kHeightBonus:
      return "height_bonus";
    case ShapingKind::kPotential:
      return "potential";
  }
  return "?";
}

void set_paper_model(NetworkConfig& network, const std::string& model) {
  network.model = model;
  if (model == "mlp") {
    network.basis = Basis::kNone;
    return;
  }
  const std::string digits = model.starts_with("cheb") ? model.substr(4) : "";
  if (digits.empty() || digits.size() > 2 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    throw ConfigError("network.model",
                      fmt::format("unknown model '{}' (use mlp or cheb<N>, e.g. cheb4)", model));
  }
  network.basis = Basis::kChebyshev;
  network.degree = std::stoi(digits);
}

std::string short_env_name(const std::string& env_id) {
  if (env_id == "CartPole-v1") return "cartpole";
  if (env_id == "MountainCar-v0") return "mountaincar";
  if (env_id == "Acrobot-v1") return "acrobot";
  return env_id;
}

std::string resolved_run_name(const RunConfig& c) {
  std::string out;
  const std::string& s = c.run_name;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '{') {
      const auto end = s.find('}', i);
      if (end != std::string::npos) {
        const std::string key = s.substr(i + 1, end - i - 1);
        if (key == "env") {
          out += short_env_name(c.env);
        } else if (key == "model") {
          out += c.network.model;
        } else if (key == "seed") {
          out += std::to_string(c.seed);
        } else {
          throw ConfigError("run_name", fmt::format("unknown placeholder '{{{}}}' (use {{env}}, "
                                                    "{{model}}, {{seed}})",
                                                    key));
        }
        i = end;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

NormalizerConfig default_normalizer(const std::string& env_id) {
  constexpr double pi = std::numbers::pi;
  if (env_id == "CartPole-v1") {
    // x and theta: the termination thresholds (2.4, 12 degrees), which the state leaves by at
    // most one step; velocities are unbounded in Gymnasium: chosen scales, clamped beyond
    // (the same as ../shared/bench's reference; docs/networks.md gives the clamp rates).
    const double theta = CartPole::kThetaThreshold;
    return {{-2.4, -3.0, -theta, -3.5}, {2.4, 3.0, theta, 3.5}};
  }
  if (env_id == "MountainCar-v0") {  // Gymnasium's exact observation bounds
    return {{MountainCar::kMinPosition, -MountainCar::kMaxSpeed},
            {MountainCar::kMaxPosition, MountainCar::kMaxSpeed}};
  }
  if (env_id == "Acrobot-v1") {  // exact: cos/sin in [-1, 1], velocities clipped to 4pi / 9pi
    return {{-1, -1, -1, -1, -4 * pi, -9 * pi}, {1, 1, 1, 1, 4 * pi, 9 * pi}};
  }
  throw_unknown_env(env_id);
}

RunConfig default_run_config(const std::string& env_id) {
  const EnvSpec& spec = env_spec(env_id);  // throws for an unknown id
  RunConfig c;
  c.env = env_id;
  c.normalizer = default_normalizer(env_id);
  c.solve.threshold = spec.reward_threshold;
  const auto hidden = paper_hidden_sizes(env_id);
  c.network.hidden.assign(hidden.begin(), hidden.end());
  return c;
}

namespace {

[[noreturn]] void bad(const std::string& key, const std::string& problem) {
  throw ConfigError(key, problem);
}

template <class T>
void require(bool ok, const std::string& key, const std::string& what, T got) {
  if (!ok) bad(key, fmt::format("{} (got {})", what, got));
}

bool env_has_height(const std::string& env_id) {
  return env_id == "Acrobot-v1" || env_id == "MountainCar-v0";
}

}  // namespace

void validate(const RunConfig& c) {
  if (std::find(kEnvIds.begin(), kEnvIds.end(), c.env) == kEnvIds.end()) {
    bad("env", fmt::format("unknown environment '{}' (known: CartPole-v1, MountainCar-v0, "
                           "Acrobot-v1)",
                           c.env));
  }
  const EnvSpec& spec = env_spec(c.env);
  require(!c.run_name.empty(), "run_name", "must not be empty", "''");
  require(c.run_name.find("..") == std::string::npos && c.run_name.front() != '/', "run_name",
          "must be a relative path without '..'", c.run_name);
  resolved_run_name(c);  // throws on an unknown placeholder
  require(!c.out_dir.empty(), "out_dir", "must not be empty", "''");

  const auto& n = c.network;
  require(n.degree >= 0 && n.degree <= 64, "network.degree", "must be in [0, 64]", n.degree);
  require(!n.hidden.empty(), "network.hidden", "needs at least one hidden layer", "[]");
  for (std::size_t i = 0; i < n.hidden.size(); ++i) {
    require(n.hidden[i] >= 1, fmt::format("network.hidden[{}]", i), "must be >= 1", n.hidden[i]);
  }
  require(n.activation == "relu", "network.activation", "only 'relu' is supported", n.activation);
  require(!(n.normalize_input && n.basis != Basis::kNone), "network.normalize_input",
          "only applies to basis none (the other bases always normalise)", "true");
  require(!n.match_chebyshev_parameters || n.basis == Basis::kNone,
          "network.match_chebyshev_parameters", "only applies to basis none", "true");
  require(!n.model.empty(), "network.model", "must not be empty", "''");
  if (n.basis == Basis::kFourierCoupled) {
    const int64_t features = basis_feature_count(n.basis, spec.obs_dim, n.degree);
    require(features <= kMaxCoupledFourierFeatures, "network.degree",
            fmt::format("fourier_coupled on {}'s {} dimensions has (degree + 1)^{} features; at "
                        "most {} are allowed (use a lower degree or basis fourier)",
                        c.env, spec.obs_dim, spec.obs_dim, kMaxCoupledFourierFeatures),
            n.degree);
  }

  const bool needs_bounds = n.basis != Basis::kNone || n.normalize_input;
  const auto& nm = c.normalizer;
  const auto d = static_cast<std::size_t>(spec.obs_dim);
  require(nm.low.size() == d, "normalizer.low", fmt::format("needs {} values for {}", d, c.env),
          nm.low.size());
  require(nm.high.size() == d, "normalizer.high", fmt::format("needs {} values for {}", d, c.env),
          nm.high.size());
  for (std::size_t i = 0; i < d && needs_bounds; ++i) {
    require(std::isfinite(nm.low[i]) && std::isfinite(nm.high[i]) && nm.low[i] < nm.high[i],
            fmt::format("normalizer[{}]", i), "needs finite low < high",
            fmt::format("[{}, {}]", nm.low[i], nm.high[i]));
  }

  const auto& q = c.dqn;
  require(q.gamma > 0 && q.gamma <= 1, "dqn.gamma", "must be in (0, 1]", q.gamma);
  require(q.learning_rate > 0 && std::isfinite(q.learning_rate), "dqn.learning_rate", "must be > 0",
          q.learning_rate);
  require(q.adam_beta1 >= 0 && q.adam_beta1 < 1, "dqn.adam_beta1", "must be in [0, 1)",
          q.adam_beta1);
  require(q.adam_beta2 >= 0 && q.adam_beta2 < 1, "dqn.adam_beta2", "must be in [0, 1)",
          q.adam_beta2);
  require(q.adam_eps > 0, "dqn.adam_eps", "must be > 0", q.adam_eps);
  require(q.replay_capacity >= 1, "dqn.replay_capacity", "must be >= 1", q.replay_capacity);
  require(q.batch_size >= 1, "dqn.batch_size", "must be >= 1", q.batch_size);
  require(q.batch_size <= q.replay_capacity, "dqn.batch_size",
          fmt::format("must be <= dqn.replay_capacity ({})", q.replay_capacity), q.batch_size);
  require(q.target_update_every >= 1, "dqn.target_update_every", "must be >= 1",
          q.target_update_every);
  require(q.learning_starts >= 0, "dqn.learning_starts", "must be >= 0", q.learning_starts);
  require(q.train_every >= 1, "dqn.train_every", "must be >= 1", q.train_every);
  require(q.huber_delta > 0, "dqn.huber_delta", "must be > 0", q.huber_delta);
  require(q.max_grad_norm >= 0, "dqn.max_grad_norm", "must be >= 0 (0 = off)", q.max_grad_norm);

  const auto& e = c.exploration;
  require(e.epsilon_start >= 0 && e.epsilon_start <= 1, "exploration.epsilon_start",
          "must be in [0, 1]", e.epsilon_start);
  require(e.epsilon_end >= 0 && e.epsilon_end <= 1, "exploration.epsilon_end", "must be in [0, 1]",
          e.epsilon_end);
  require(e.decay_steps >= 0, "exploration.decay_steps", "must be >= 0", e.decay_steps);

  require(c.budget.episodes >= 0, "budget.episodes", "must be >= 0", c.budget.episodes);
  require(c.budget.steps >= 0, "budget.steps", "must be >= 0", c.budget.steps);
  require(c.budget.episodes > 0 || c.budget.steps > 0, "budget",
          "set budget.episodes or budget.steps (or both) > 0", "both 0");
  require(c.evaluation.every_episodes >= 0, "evaluation.every_episodes", "must be >= 0",
          c.evaluation.every_episodes);
  require(c.evaluation.every_steps >= 0, "evaluation.every_steps", "must be >= 0",
          c.evaluation.every_steps);
  require(c.evaluation.episodes >= 0, "evaluation.episodes", "must be >= 0", c.evaluation.episodes);
  require(c.checkpoint.every_episodes >= 0, "checkpoint.every_episodes", "must be >= 0",
          c.checkpoint.every_episodes);
  require(c.reward_shaping.kind == ShapingKind::kNone || env_has_height(c.env),
          "reward_shaping.kind", fmt::format("{} has no height to shape with", c.env),
          to_string(c.reward_shaping.kind));
  require(std::isfinite(c.reward_shaping.coef), "reward_shaping.coef", "must be finite",
          c.reward_shaping.coef);
  require(std::isfinite(c.solve.threshold), "solve.threshold", "must be finite", c.solve.threshold);
  require(c.solve.window >= 1, "solve.window", "must be >= 1", c.solve.window);
  require(c.score_window >= 1, "score_window", "must be >= 1", c.score_window);
  require(c.threads >= 1, "threads", "must be >= 1", c.threads);
}

}  // namespace chdqn
