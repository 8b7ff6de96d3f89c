#include "dqn/config.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <numbers>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "core/errors.h"
#include "dqn/config_schema.h"
#include "dqn/resources.h"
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

std::string short_env_name(const std::string& env_id) {
  for (const EnvName& n : kEnvNames) {
    if (n.id == env_id) return std::string(n.short_name);
  }
  return env_id;  // an environment outside the registry (tests' hand-made ones)
}

namespace {

// The networks a label can name: a family, then N (network.degree) where the family has one,
// then "_ln" for a network with layer_norm, then optionally "_" and anything. The MLP's four
// families (basis none and its two control flags) are here; every other family is a
// registered basis' label (nets/basis.h). Longer names are tried first.
struct ModelFamily {
  std::string name;
  std::string basis;
  bool normalize_input = false;
  bool match_chebyshev_parameters = false;
  bool has_degree = false;
};

const std::vector<ModelFamily>& model_families() {
  static const std::vector<ModelFamily> kFamilies = [] {
    std::vector<ModelFamily> f = {
        {"mlp_norm_wide", std::string(kNoBasis), true, true, true},
        {"mlp_norm", std::string(kNoBasis), true, false, false},
        {"mlp_wide", std::string(kNoBasis), false, true, true},
        {"mlp", std::string(kNoBasis), false, false, false},
    };
    for (const BasisSpec* b : bases()) {
      if (b->name == kNoBasis) continue;
      f.push_back({std::string(b->label), std::string(b->name), false, false, b->uses_degree});
    }
    std::stable_sort(f.begin(), f.end(), [](const ModelFamily& x, const ModelFamily& y) {
      return x.name.size() > y.name.size();
    });
    return f;
  }();
  return kFamilies;
}

std::string label_grammar() {
  std::string families;
  for (const ModelFamily& f : model_families()) {
    if (!families.empty()) families += ", ";
    families += f.name + (f.has_degree ? "[N]" : "");
  }
  return families + ", then _ln for a network with layer_norm, optionally followed by _<anything>";
}

constexpr std::string_view kLayerNormTag = "_ln";

// What a label says about the network: nothing (a free label such as "baseline"), a family
// (with a degree or not, with LayerNorm or not), or a problem (it begins like a family name
// but is not one).
struct LabelClaim {
  const ModelFamily* family = nullptr;  // nullptr: a free label
  std::optional<int> degree;
  bool layer_norm = false;
  std::string problem;
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

LabelClaim parse_label(const std::string& label) {
  const std::string low = lower(label);
  for (const ModelFamily& f : model_families()) {
    if (!low.starts_with(f.name)) continue;
    LabelClaim claim{.family = &f};
    const auto malformed = [&](const std::string& why) {
      claim.problem = fmt::format(
          "'{}' begins like a derived label but {}; a label beginning with a network family must "
          "be {}",
          label, why, label_grammar());
      return claim;
    };
    if (low != label) return malformed(fmt::format("is not lower case ('{}')", low));
    const std::string rest = label.substr(f.name.size());
    const std::size_t digits = std::min(rest.find_first_not_of("0123456789"), rest.size());
    const std::string tail = rest.substr(digits);
    if (!tail.empty() && tail.front() != '_') {
      return malformed(fmt::format("'{}' does not follow {}[N]", tail, f.name));
    }
    if (digits > 0) {
      if (!f.has_degree) return malformed(fmt::format("{} has no degree", f.name));
      if (digits > 2) return malformed("its degree has more than two digits");
      claim.degree = std::stoi(rest.substr(0, digits));
    }
    claim.layer_norm = tail == kLayerNormTag || tail.starts_with(std::string(kLayerNormTag) + "_");
    return claim;
  }
  return {};
}

// The family a network belongs to (basis, and for basis none its two control flags).
const ModelFamily& family_of(const NetworkConfig& n) {
  for (const ModelFamily& f : model_families()) {
    if (f.basis != n.basis) continue;
    if (n.basis != kNoBasis) return f;
    if (f.normalize_input == n.normalize_input &&
        f.match_chebyshev_parameters == n.match_chebyshev_parameters) {
      return f;
    }
  }
  throw std::logic_error(fmt::format("no model family for basis '{}'", n.basis));
}

}  // namespace

std::string derived_model_label(const NetworkConfig& network) {
  const ModelFamily& f = family_of(network);
  return (f.has_degree ? fmt::format("{}{}", f.name, network.degree) : f.name) +
         (network.layer_norm ? std::string(kLayerNormTag) : "");
}

std::string model_label(const NetworkConfig& network) {
  return network.model.empty() ? derived_model_label(network) : network.model;
}

std::string model_label_problem(const NetworkConfig& network, const std::string& label) {
  const LabelClaim claim = parse_label(label);
  if (!claim.problem.empty()) return claim.problem;
  if (claim.family == nullptr) return "";
  const ModelFamily& f = family_of(network);
  const bool same_family = claim.family == &f;
  if (same_family && (!claim.degree || *claim.degree == network.degree) &&
      claim.layer_norm == network.layer_norm) {
    return "";
  }
  std::string what = fmt::format("basis {}", network.basis);
  if (network.normalize_input) what += ", normalize_input";
  if (network.match_chebyshev_parameters) what += ", match_chebyshev_parameters";
  if (f.has_degree || claim.degree) what += fmt::format(", degree {}", network.degree);
  if (network.layer_norm || claim.layer_norm) {
    what += network.layer_norm ? ", layer_norm" : ", no layer_norm";
  }
  return fmt::format(
      "'{}' names another network than this one ({}: {}); leave network.model unset to use the "
      "derived label, or give one that matches",
      label, what, derived_model_label(network));
}

void apply_model_label(NetworkConfig& network, const std::string& label) {
  const LabelClaim claim = parse_label(label);
  if (!claim.problem.empty()) throw ConfigError("network.model", claim.problem);
  if (claim.family == nullptr) {
    throw ConfigError("network.model",
                      fmt::format("'{}' names no network (use {})", label, label_grammar()));
  }
  network.basis = claim.family->basis;
  network.normalize_input = claim.family->normalize_input;
  network.match_chebyshev_parameters = claim.family->match_chebyshev_parameters;
  network.layer_norm = claim.layer_norm;
  if (claim.degree) network.degree = *claim.degree;
  network.model = label;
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
          out += model_label(c.network);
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
  // The environment's own kNormalizerLow / kNormalizerHigh (docs/networks.md says why each).
  const NormalizerBounds b = default_normalizer_bounds(env_id);
  return {{b.low.begin(), b.low.end()}, {b.high.begin(), b.high.end()}};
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

BasisValues canonical_basis_values(const RunConfig& c) {
  const BasisSpec& b = basis_spec(c.network.basis);
  BasisValues values;
  for (const BasisKey& k : b.keys) {
    const std::string entry = fmt::format("{}.{}", b.name, k.name);
    const auto it = c.network.basis_values.find(entry);
    values[entry] =
        it != c.network.basis_values.end() ? it->second : key_default(k, env_spec(c.env).obs_dim);
  }
  return values;
}

BasisValues selected_basis_values(const NetworkConfig& n) {
  BasisValues values;
  const std::string prefix = n.basis + ".";
  for (const auto& [entry, v] : n.basis_values) {
    if (entry.starts_with(prefix)) values[entry.substr(prefix.size())] = v;
  }
  return values;
}

bool env_has_height(const std::string& env_id) {
  return visit_env(env_id, []<Environment E>() { return HasHeight<E>; });
}

namespace {

[[noreturn]] void bad(const std::string& key, const std::string& problem) {
  throw ConfigError(key, problem);
}

template <class T>
void require(bool ok, const std::string& key, const std::string& what, T got) {
  if (!ok) bad(key, fmt::format("{} (got {})", what, got));
}

// A key path named by a rule, checked against the schema (a section: its first key's prefix).
const std::string& key(std::string_view path) { return config_key(path).path; }

std::string section(std::string_view path) {
  if (!is_config_section(path)) throw std::logic_error(fmt::format("no section '{}'", path));
  return std::string(path);
}

}  // namespace

void validate(const RunConfig& c) {
  // Each key on its own: its type's range, its range, list lengths, choices (env: the registry).
  for (const ConfigKey& k : config_keys()) {
    if (!k.is_written(c)) continue;  // at its default, meaning nothing here
    if (const auto p = check_key_value(k, k.get(c))) bad(p->key, p->problem);
  }
  const EnvSpec& spec = env_spec(c.env);
  resolved_run_name(c);  // throws on an unknown placeholder

  // The rules that relate keys.
  const auto& n = c.network;
  require(!(n.normalize_input && n.basis != kNoBasis), key("network.normalize_input"),
          "only applies to basis none (the other bases always normalise)", "true");
  require(!n.match_chebyshev_parameters || n.basis == kNoBasis,
          key("network.match_chebyshev_parameters"), "only applies to basis none", "true");
  if (!n.model.empty()) {
    const std::string problem = model_label_problem(n, n.model);
    if (!problem.empty()) bad(key("network.model"), problem);
  }
  const BasisSpec& basis = basis_spec(n.basis);  // a registered one: the choice key checked it
  for (const auto& [entry, v] : n.basis_values) {
    const bool known = std::any_of(basis.keys.begin(), basis.keys.end(), [&](const BasisKey& k) {
      return entry == fmt::format("{}.{}", n.basis, k.name);
    });
    require(known, "network." + entry,
            fmt::format("only applies to basis {} (this run's basis is {})",
                        entry.substr(0, entry.find('.')), n.basis),
            v);
  }
  const BasisArgs args = network_basis_args(c);
  const int64_t features = basis.feature_count(args);
  require(features <= basis.max_features, key("network.degree"),
          fmt::format("{} on {}'s {} dimensions has {} features; at most {} are allowed (use a "
                      "lower degree)",
                      n.basis, c.env, spec.obs_dim, features, basis.max_features),
          n.degree);
  if (basis.problem != nullptr) {
    if (const std::string p = basis.problem(args); !p.empty()) bad(key("network.basis"), p);
  }

  const auto& nm = c.normalizer;
  const auto d = static_cast<std::size_t>(spec.obs_dim);
  require(nm.low.size() == d, key("normalizer.low"),
          fmt::format("needs {} values for {}", d, c.env), nm.low.size());
  require(nm.high.size() == d, key("normalizer.high"),
          fmt::format("needs {} values for {}", d, c.env), nm.high.size());
  if (basis.normalizes || n.normalize_input) {
    for (std::size_t i = 0; i < d; ++i) {
      require(nm.low[i] < nm.high[i], fmt::format("{}[{}]", key("normalizer.high"), i),
              fmt::format("must be above {}[{}]", key("normalizer.low"), i),
              fmt::format("low {}, high {}", nm.low[i], nm.high[i]));
    }
  }

  const auto& q = c.dqn;
  require(q.batch_size <= q.replay_capacity, key("dqn.batch_size"),
          fmt::format("must be <= {} ({})", key("dqn.replay_capacity"), q.replay_capacity),
          q.batch_size);
  require(c.budget.episodes > 0 || c.budget.steps > 0, section("budget"),
          fmt::format("set {} or {} (or both) > 0", key("budget.episodes"), key("budget.steps")),
          "both 0");
  require(c.reward_shaping.kind == ShapingKind::kNone || env_has_height(c.env),
          key("reward_shaping.kind"), fmt::format("{} has no height to shape with", c.env),
          to_string(c.reward_shaping.kind));
  const std::vector<double>& torques = c.pendulum.torque_levels;
  if (c.env == Pendulum::kSpec.id) {
    try {
      check_torque_levels(torques);
    } catch (const std::invalid_argument& e) {
      bad(key("pendulum.torque_levels"), e.what());
    }
  } else {
    require(torques == PendulumConfig{}.torque_levels, key("pendulum.torque_levels"),
            fmt::format("only applies to {} (this run is {})", Pendulum::kSpec.id, c.env),
            fmt::format("{} levels", torques.size()));
  }
}

}  // namespace chdqn
