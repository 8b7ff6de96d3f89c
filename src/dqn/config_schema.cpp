#include "dqn/config_schema.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "envs/registry.h"

namespace chdqn {
namespace {

// The key path and its field in one: CHDQN_KEY(dqn.gamma) is "dqn.gamma" and an accessor of
// RunConfig::dqn.gamma, so a key's path cannot drift from its field.
// clang-format off
#define CHDQN_KEY(path) #path, [](auto& c) -> auto& { return c.path; }
// clang-format on

template <class Ref>
using field_t = std::remove_cvref_t<decltype(std::declval<Ref>()(std::declval<RunConfig&>()))>;

template <class T>
Interval integer_range() {
  if constexpr (sizeof(T) < sizeof(int64_t)) {
    return Interval::closed(std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max());
  } else {  // int64 and uint64 values travel as int64 (KeyValue): [-2^63, 2^63) or [0, 2^63)
    return Interval::right_open(std::is_signed_v<T> ? -0x1p63 : 0.0, 0x1p63);
  }
}

template <class Ref>
ConfigKey number(std::string path, Ref ref, Interval range, std::string doc) {
  using T = field_t<Ref>;
  ConfigKey k{.path = std::move(path), .range = range, .doc = std::move(doc)};
  if constexpr (std::is_floating_point_v<T>) {
    k.type = KeyType::kReal;
    k.get = [ref](const RunConfig& c) -> KeyValue { return static_cast<double>(ref(c)); };
    k.set = [ref](RunConfig& c, const KeyValue& v) { ref(c) = std::get<double>(v); };
  } else {
    static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>);
    k.type = KeyType::kInt;
    k.type_range = integer_range<T>();
    k.get = [ref](const RunConfig& c) -> KeyValue { return static_cast<int64_t>(ref(c)); };
    k.set = [ref](RunConfig& c, const KeyValue& v) {
      ref(c) = static_cast<T>(std::get<int64_t>(v));
    };
  }
  return k;
}

template <class Ref>
ConfigKey flag(std::string path, Ref ref, std::string doc) {
  static_assert(std::is_same_v<field_t<Ref>, bool>);
  return {.path = std::move(path),
          .type = KeyType::kBool,
          .doc = std::move(doc),
          .get = [ref](const RunConfig& c) -> KeyValue { return ref(c); },
          .set = [ref](RunConfig& c, const KeyValue& v) { ref(c) = std::get<bool>(v); }};
}

template <class Ref>
ConfigKey text(std::string path, Ref ref, std::string (*rule)(const std::string&),
               std::string doc) {
  static_assert(std::is_same_v<field_t<Ref>, std::string>);
  return {.path = std::move(path),
          .type = KeyType::kText,
          .text_rule = rule,
          .doc = std::move(doc),
          .get = [ref](const RunConfig& c) -> KeyValue { return ref(c); },
          .set = [ref](RunConfig& c, const KeyValue& v) { ref(c) = std::get<std::string>(v); }};
}

// A key whose value is one of `values`: strings as they are, enums by their to_string names.
template <class Ref>
ConfigKey choice(std::string path, Ref ref, std::vector<field_t<Ref>> values, std::string doc) {
  using T = field_t<Ref>;
  ConfigKey k{.path = std::move(path), .type = KeyType::kChoice, .doc = std::move(doc)};
  for (const T& v : values) {
    if constexpr (std::is_same_v<T, std::string>) {
      k.choices.push_back(v);
    } else {
      k.choices.push_back(to_string(v));
    }
  }
  const auto names = k.choices;
  k.get = [ref](const RunConfig& c) -> KeyValue {
    if constexpr (std::is_same_v<T, std::string>) {
      return ref(c);
    } else {
      return to_string(ref(c));
    }
  };
  k.set = [ref, names, values](RunConfig& c, const KeyValue& v) {
    const auto it = std::find(names.begin(), names.end(), std::get<std::string>(v));
    ref(c) = values.at(static_cast<std::size_t>(it - names.begin()));
  };
  return k;
}

template <class Ref>
ConfigKey list(std::string path, Ref ref, std::size_t min_items, std::size_t max_items,
               Interval element_range, std::string doc) {
  using E = typename field_t<Ref>::value_type;
  ConfigKey k{.path = std::move(path),
              .range = element_range,
              .min_items = min_items,
              .max_items = max_items,
              .doc = std::move(doc)};
  if constexpr (std::is_floating_point_v<E>) {
    k.type = KeyType::kRealList;
    k.get = [ref](const RunConfig& c) -> KeyValue {
      return std::vector<double>(ref(c).begin(), ref(c).end());
    };
    k.set = [ref](RunConfig& c, const KeyValue& v) {
      const auto& x = std::get<std::vector<double>>(v);
      ref(c).assign(x.begin(), x.end());
    };
  } else {
    k.type = KeyType::kIntList;
    k.type_range = integer_range<E>();
    k.get = [ref](const RunConfig& c) -> KeyValue {
      return std::vector<int64_t>(ref(c).begin(), ref(c).end());
    };
    k.set = [ref](RunConfig& c, const KeyValue& v) {
      ref(c).clear();
      for (const int64_t x : std::get<std::vector<int64_t>>(v)) {
        ref(c).push_back(static_cast<E>(x));
      }
    };
  }
  return k;
}

// A control character (a newline, a tab, a NUL, ...) in a path or name: it would break the
// tab-separated plan.tsv, the one-line messages and the shell runners' parsing.
std::string control_character_problem(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto ch = static_cast<unsigned char>(s[i]);
    if (ch < 0x20 || ch == 0x7f) {
      return fmt::format("must not contain control characters (character {} is 0x{:02x})", i + 1,
                         ch);
    }
  }
  return "";
}

std::string path_text(const std::string& s) {
  if (s.empty()) return "must not be empty";
  return control_character_problem(s);
}

// A run folder under out_dir: relative, and every '/'-separated part a real folder name - not
// empty, '.' or '..' - so it can never name out_dir itself or a folder outside it (--overwrite
// empties the run folder).
std::string relative_path(const std::string& s) {
  if (s.empty()) return "must not be empty";
  if (const std::string p = control_character_problem(s); !p.empty()) return p;
  if (s.front() == '/') return "must be a relative path (a folder under out_dir), not absolute";
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = std::min(s.find('/', start), s.size());
    const std::string part = s.substr(start, end - start);
    if (part.empty() || part == "." || part == "..") {
      return fmt::format(
          "must be a folder under out_dir: every '/'-separated part a folder name, not '{}'",
          part.empty() ? "" : part);
    }
    start = end + 1;
  }
  return "";
}

std::string label_text(const std::string& s) {
  const bool ok = std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.' ||
           ch == '+';
  });
  if (!ok || (!s.empty() && s.front() == '.')) {
    return "may hold letters, digits and _ - . + only, and not begin with '.'";
  }
  return "";
}

std::vector<std::string> env_ids() { return {kEnvIds.begin(), kEnvIds.end()}; }

std::size_t max_obs_dim() {
  int d = 1;
  for (const auto id : kEnvIds) d = std::max(d, env_spec(id).obs_dim);
  return static_cast<std::size_t>(d);
}

std::vector<std::string> basis_choices() {
  std::vector<std::string> names;
  for (const BasisSpec* b : bases()) names.emplace_back(b->name);
  return names;
}

// network.<basis>.<key> for every key of every registered basis: held in
// NetworkConfig::basis_values, written (and allowed) only when that basis is selected.
void add_basis_keys(std::vector<ConfigKey>& keys) {
  for (const BasisSpec* b : bases()) {
    for (const BasisKey& bk : b->keys) {
      const std::string basis(b->name);
      const std::string name(bk.name);
      ConfigKey k{.path = fmt::format("network.{}.{}", basis, name),
                  .type = bk.integer ? KeyType::kInt : KeyType::kReal,
                  .range = Interval{.lo = bk.lo, .hi = bk.hi, .lo_open = bk.lo_open},
                  .type_range = bk.integer ? Interval::closed(-0x1p53, 0x1p53) : Interval::any(),
                  .default_doc = bk.default_for != nullptr ? std::string(bk.default_doc)
                                                           : fmt::format("`{}`", bk.default_value),
                  .doc = fmt::format("basis `{}` only: {}", basis, bk.doc)};
      const BasisKey key = bk;
      const std::string entry = basis + "." + name;  // its entry in basis_values
      k.get = [entry, key, integer = bk.integer](const RunConfig& c) -> KeyValue {
        const auto it = c.network.basis_values.find(entry);
        const double v = it != c.network.basis_values.end()
                             ? it->second
                             : key_default(key, env_spec(c.env).obs_dim);
        if (integer) return static_cast<int64_t>(v);
        return v;
      };
      k.set = [entry, integer = bk.integer](RunConfig& c, const KeyValue& v) {
        c.network.basis_values[entry] =
            integer ? static_cast<double>(std::get<int64_t>(v)) : std::get<double>(v);
      };
      k.written = [basis](const RunConfig& c) { return c.network.basis == basis; };
      k.refused = [basis](const RunConfig& c) -> std::string {
        if (c.network.basis == basis) return "";
        return fmt::format("only applies to basis {} (this run's basis is {})", basis,
                           c.network.basis);
      };
      keys.push_back(std::move(k));
    }
  }
}

// The table. Order = the order of the resolved config.yaml (sections stay together).
std::vector<ConfigKey> make_keys() {
  using I = Interval;
  ConfigKey version{
      .path = "config_version",
      .type = KeyType::kInt,
      .role = KeyRole::kFormat,
      .range = I::closed(1, kConfigVersion),
      .type_range = integer_range<int>(),
      .default_doc = fmt::format("`{}`", kConfigVersion),
      .doc = "the file format; without it a file is version 1 and is migrated (see Versions)",
      .get = [](const RunConfig&) -> KeyValue { return int64_t{kConfigVersion}; },
      .set = [](RunConfig&, const KeyValue&) {}};
  std::vector<ConfigKey> keys;
  keys.push_back(std::move(version));
  const auto add = [&](ConfigKey k) { keys.push_back(std::move(k)); };

  add(choice(CHDQN_KEY(env), env_ids(), "the Gymnasium id; decides the defaults marked *per env*")
          .defaults(fmt::format("`{}`", RunConfig{}.env)));
  add(number(CHDQN_KEY(seed), I::at_least(0),
             "the one seed every random stream derives from (network init, env resets, "
             "exploration, replay sampling, evaluation)"));
  add(text(
          CHDQN_KEY(run_name), relative_path,
          "run folder under `out_dir`; `{env}` (short name: cartpole, ...), `{model}`, `{seed}` "
          "are substituted; may contain `/`; every part a folder name (no `.`, `..` or empty part)")
          .session());
  add(text(CHDQN_KEY(out_dir), path_text, "where run folders go").session());

  add(text(CHDQN_KEY(network.model), label_text,
           "a label (run names, reports); unset, it is derived from the network, and a label "
           "that names a network must name this one (see Model labels)")
          .defaults("derived: `mlp`, `cheb4`, ..."));
  keys.back().get = [](const RunConfig& c) -> KeyValue { return model_label(c.network); };
  add(choice(CHDQN_KEY(network.basis), basis_choices(),
             "the feature basis after the normaliser (the registered bases: the Bases table "
             "below, docs/networks.md)"));
  add(number(CHDQN_KEY(network.degree), I::closed(0, 64),
             "N, for the bases that use it: T₀…T_N per state dimension for `chebyshev` (D·(N+1) "
             "features); see the Bases table"));
  add_basis_keys(keys);
  add(flag(CHDQN_KEY(network.layer_norm),
           "LayerNorm after each hidden layer's Linear, before its ReLU (PQN's); labels get "
           "`_ln`; written only when `true`"));
  keys.back().written = [](const RunConfig& c) { return c.network.layer_norm; };
  add(list(CHDQN_KEY(network.hidden), 1, 16, I::closed(1, 65536),
           "hidden layer widths, ReLU after each (the paper's sizes)"));
  add(choice(CHDQN_KEY(network.activation), {std::string("relu")}, "the paper's"));
  add(flag(CHDQN_KEY(network.normalize_input),
           "basis `none` only: feed the normalised, clamped state (the `mlp_norm` control)"));
  add(flag(CHDQN_KEY(network.match_chebyshev_parameters),
           "basis `none` only: make every hidden layer as wide as needed to match (closest) the "
           "parameter count of the Ch-DQN of `network.degree` with these hidden layers (the "
           "`mlp_wide` control)"));
  add(choice(CHDQN_KEY(network.implementation),
             {NetworkImplementation::kReference, NetworkImplementation::kFast},
             "`reference`: per-layer torch::nn modules and the autograd Chebyshev layer (what "
             "every result before version 2 was made with); `fast`: the fused implementation")
          .defaults("`fast`; version 1: `reference`"));

  add(list(CHDQN_KEY(normalizer.low), 1, max_obs_dim(), I::any(),
           "per observation dimension (exactly the env's count), the value mapped to −1; "
           "below it the input is clamped. Used by every basis but `none`, and by "
           "`normalize_input`")
          .defaults("*per env* (docs/networks.md)"));
  add(list(CHDQN_KEY(normalizer.high), 1, max_obs_dim(), I::any(),
           "the same, mapped to +1; each above its `low`")
          .defaults("*per env* (docs/networks.md)"));

  add(number(CHDQN_KEY(dqn.gamma), I::left_open(0, 1), "discount (paper Table 1)"));
  add(number(CHDQN_KEY(dqn.learning_rate), I::above(0), "Adam step size"));
  add(number(CHDQN_KEY(dqn.adam_beta1), I::right_open(0, 1),
             "Adam β₁ (PyTorch's default; FlatAdam reproduces `torch::optim::Adam` exactly)"));
  add(number(CHDQN_KEY(dqn.adam_beta2), I::right_open(0, 1), "Adam β₂ (PyTorch's default)"));
  add(number(CHDQN_KEY(dqn.adam_eps), I::above(0), "Adam ε (PyTorch's default)"));
  add(number(CHDQN_KEY(dqn.batch_size), I::at_least(1),
             "minibatch per gradient step (paper); at most `dqn.replay_capacity`"));
  add(number(CHDQN_KEY(dqn.replay_capacity), I::at_least(1),
             "uniform replay memory, preallocated (paper)"));
  add(number(CHDQN_KEY(dqn.target_update_every), I::at_least(1),
             "C: hard copy θ⁻ ← θ every C env steps (paper)"));
  add(number(CHDQN_KEY(dqn.learning_starts), I::at_least(0),
             "env steps before the first gradient step"));
  add(number(CHDQN_KEY(dqn.train_every), I::at_least(1),
             "env steps per gradient step (1 = Algorithm 1)"));
  add(choice(CHDQN_KEY(dqn.loss), {LossKind::kMse, LossKind::kHuber}, "`mse` (paper) or `huber`"));
  add(number(CHDQN_KEY(dqn.huber_delta), I::above(0), "Huber threshold"));
  add(number(CHDQN_KEY(dqn.max_grad_norm), I::at_least(0),
             "clip each member's global gradient norm; 0 = off"));

  add(number(CHDQN_KEY(exploration.epsilon_start), I::closed(0, 1), "ε at env step 0"));
  add(number(CHDQN_KEY(exploration.epsilon_end), I::closed(0, 1),
             "ε after `decay_steps` (then constant)"));
  add(number(CHDQN_KEY(exploration.decay_steps), I::at_least(0),
             "length of the linear decay in env steps (0: `epsilon_end` from the start)"));

  add(number(CHDQN_KEY(budget.episodes), I::at_least(0),
             "stop after this many training episodes (0: no limit)")
          .session());
  add(number(CHDQN_KEY(budget.steps), I::at_least(0),
             "stop after this many env steps (0: no limit); at least one of the two > 0")
          .session());

  add(number(CHDQN_KEY(evaluation.every_episodes), I::at_least(0),
             "greedy evaluation (ε = 0, own env and RNG stream) every K training episodes; 0: "
             "only the final one"));
  add(number(CHDQN_KEY(evaluation.every_steps), I::at_least(0),
             "greedy evaluation at every multiple of this many env steps (0: off), each point on a "
             "stream of its own, so every model is evaluated from the same start states"));
  add(number(CHDQN_KEY(evaluation.episodes), I::at_least(0),
             "episodes per evaluation; 0 disables evaluation"));
  add(number(CHDQN_KEY(checkpoint.every_episodes), I::at_least(0),
             "resumable checkpoint every K episodes (of the first member of a population); 0: "
             "only on SIGINT/SIGTERM")
          .session());

  add(choice(CHDQN_KEY(reward_shaping.kind),
             {ShapingKind::kNone, ShapingKind::kHeightBonus, ShapingKind::kPotential},
             "`none`, `height_bonus` (r + coef·h(s′), the paper's Acrobot bonus) or `potential` "
             "(r + γΦ(s′) − Φ(s), Φ = coef·h, Φ(terminal) = 0; Ng et al. 1999). h is the tip "
             "height (Acrobot) or track height (MountainCar); only for envs with a height"));
  add(number(CHDQN_KEY(reward_shaping.coef), I::any(), "shaping scale"));

  add(number(CHDQN_KEY(solve.threshold), I::any(),
             "solved when the mean return of the last `window` training episodes reaches it "
             "(default: Gymnasium's `reward_threshold`)"));
  add(number(CHDQN_KEY(solve.window), I::at_least(1), "episodes in that mean"));
  add(list(CHDQN_KEY(pendulum.torque_levels), 2, 64, I::closed(-2, 2),
           "Pendulum-v1 only: the torque of each discrete action (DQN needs discrete actions), "
           "distinct values in [−2, 2]; default five evenly spaced"));
  add(number(CHDQN_KEY(score_window), I::at_least(1),
             "final score = mean return of the last `score_window` training episodes"));
  add(number(CHDQN_KEY(threads), I::closed(1, 1024),
             "LibTorch and OpenBLAS threads (parallelism comes from running jobs in parallel); "
             "`chdqn train` refuses more than the cores it may run on"));
  return keys;
}

#undef CHDQN_KEY

std::string fmt_bound(double v) { return fmt::format("{}", v); }

// The default column: the value default_run_config gives, per env where envs differ.
std::string default_text(const ConfigKey& k) {
  if (!k.default_doc.empty()) return k.default_doc;
  std::vector<std::pair<std::string, std::vector<std::string>>> groups;  // value -> env ids
  for (const auto id : kEnvIds) {
    const std::string v = format_key_value(k.get(default_run_config(std::string(id))));
    const auto it =
        std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == v; });
    if (it == groups.end()) {
      groups.push_back({v, {std::string(id)}});
    } else {
      it->second.push_back(std::string(id));
    }
  }
  if (groups.size() == 1) return fmt::format("`{}`", groups.front().first);
  std::vector<std::string> parts;
  for (const auto& [v, ids] : groups)
    parts.push_back(fmt::format("{} `{}`", fmt::join(ids, ", "), v));
  return fmt::format("*per env*: {}", fmt::join(parts, "; "));
}

}  // namespace

bool Interval::contains(double v) const {
  if (std::isnan(v)) return false;
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open ? v < hi : v <= hi;
  return above_lo && below_hi;
}

Interval Interval::intersect(const Interval& o) const {
  Interval r = *this;
  if (o.lo > r.lo || (o.lo == r.lo && o.lo_open)) {
    r.lo = o.lo;
    r.lo_open = o.lo_open;
  }
  if (o.hi < r.hi || (o.hi == r.hi && o.hi_open)) {
    r.hi = o.hi;
    r.hi_open = o.hi_open;
  }
  return r;
}

std::string Interval::text() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", fmt_bound(lo), fmt_bound(hi),
                       hi_open ? ")" : "]");
  }
  if (has_lo) return fmt::format("{} {}", lo_open ? ">" : ">=", fmt_bound(lo));
  if (has_hi) return fmt::format("{} {}", hi_open ? "<" : "<=", fmt_bound(hi));
  return "";
}

ConfigKey ConfigKey::session() && {
  role = KeyRole::kSession;
  return std::move(*this);
}

ConfigKey ConfigKey::defaults(std::string text) && {
  default_doc = std::move(text);
  return std::move(*this);
}

std::string number_problem(double v, const Interval& range, const Interval& type_range, bool real) {
  if (real && !std::isfinite(v)) return "must be a finite number";
  if (!range.contains(v)) return "must be " + range.text();
  if (!type_range.contains(v)) return "must be " + range.intersect(type_range).text();
  return "";
}

std::string ConfigKey::number_problem(double v) const {
  return chdqn::number_problem(v, range, type_range,
                               type == KeyType::kReal || type == KeyType::kRealList);
}

std::string ConfigKey::items_problem(std::size_t n) const {
  if (n >= min_items && n <= max_items) return "";
  if (min_items == max_items) return fmt::format("needs exactly {} values", min_items);
  return fmt::format("needs {} to {} values", min_items, max_items);
}

std::string ConfigKey::text_problem(const std::string& v) const {
  if (type == KeyType::kChoice) {
    if (std::find(choices.begin(), choices.end(), v) != choices.end()) return "";
    return fmt::format("'{}' is not one of {}", v, fmt::join(choices, ", "));
  }
  return text_rule != nullptr ? text_rule(v) : "";
}

std::string ConfigKey::allowed_text() const {
  const std::string r = range.text();
  switch (type) {
    case KeyType::kBool:
      return "`true`, `false`";
    case KeyType::kInt:
      return r.empty() ? "integer" : "integer " + r;
    case KeyType::kReal:
      return r.empty() ? "number" : "number " + r;
    case KeyType::kText:
      return "text";
    case KeyType::kChoice: {
      std::vector<std::string> quoted;
      for (const auto& c : choices) quoted.push_back("`" + c + "`");
      return fmt::format("{}", fmt::join(quoted, ", "));
    }
    case KeyType::kIntList:
    case KeyType::kRealList:
      return fmt::format("{} to {} {}{}", min_items, max_items,
                         type == KeyType::kIntList ? "integers" : "numbers",
                         r.empty() ? "" : " " + r);
  }
  return "?";
}

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = make_keys();
  return keys;
}

const ConfigKey* find_config_key(std::string_view path) {
  for (const ConfigKey& k : config_keys()) {
    if (k.path == path) return &k;
  }
  return nullptr;
}

const ConfigKey& config_key(std::string_view path) {
  const ConfigKey* k = find_config_key(path);
  if (k == nullptr) throw std::logic_error(fmt::format("no config key '{}' in the schema", path));
  return *k;
}

bool is_config_section(std::string_view path) {
  if (path.empty()) return true;
  const std::string prefix = std::string(path) + ".";
  return std::any_of(config_keys().begin(), config_keys().end(),
                     [&](const ConfigKey& k) { return k.path.starts_with(prefix); });
}

std::vector<std::string> config_section_children(std::string_view section) {
  const std::string prefix = section.empty() ? "" : std::string(section) + ".";
  std::vector<std::string> out;
  for (const ConfigKey& k : config_keys()) {
    if (!k.path.starts_with(prefix)) continue;
    const std::string rest = k.path.substr(prefix.size());
    const std::string name = rest.substr(0, rest.find('.'));
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  }
  return out;
}

std::optional<KeyProblem> check_key_value(const ConfigKey& key, const KeyValue& value) {
  const auto number = [&](const std::string& name, double v) -> std::optional<KeyProblem> {
    const std::string p = key.number_problem(v);
    if (p.empty()) return std::nullopt;
    return KeyProblem{name, fmt::format("{} (got {})", p, v)};
  };
  const auto items = [&](std::size_t n) -> std::optional<KeyProblem> {
    const std::string p = key.items_problem(n);
    if (p.empty()) return std::nullopt;
    return KeyProblem{key.path, fmt::format("{} (got {})", p, n)};
  };
  switch (key.type) {
    case KeyType::kBool:
      return std::nullopt;
    case KeyType::kInt:
      return number(key.path, static_cast<double>(std::get<int64_t>(value)));
    case KeyType::kReal:
      return number(key.path, std::get<double>(value));
    case KeyType::kText:
    case KeyType::kChoice: {
      const std::string p = key.text_problem(std::get<std::string>(value));
      if (p.empty()) return std::nullopt;
      return KeyProblem{key.path, p};
    }
    case KeyType::kIntList: {
      const auto& v = std::get<std::vector<int64_t>>(value);
      if (auto p = items(v.size())) return p;
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (auto p = number(fmt::format("{}[{}]", key.path, i), static_cast<double>(v[i]))) {
          return p;
        }
      }
      return std::nullopt;
    }
    case KeyType::kRealList: {
      const auto& v = std::get<std::vector<double>>(value);
      if (auto p = items(v.size())) return p;
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (auto p = number(fmt::format("{}[{}]", key.path, i), v[i])) return p;
      }
      return std::nullopt;
    }
  }
  return std::nullopt;
}

std::string format_key_value(const KeyValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::string>) {
          return v;
        } else if constexpr (std::is_arithmetic_v<T>) {
          return fmt::format("{}", v);
        } else {
          return fmt::format("[{}]", fmt::join(v, ", "));
        }
      },
      value);
}

std::string config_keys_table(KeysFormat format) {
  std::string out;
  if (format == KeysFormat::kMarkdown) {
    out += "| key | values | default | meaning |\n|---|---|---|---|\n";
    for (const ConfigKey& k : config_keys()) {
      out += fmt::format("| `{}` | {} | {} | {}{} |\n", k.path, k.allowed_text(), default_text(k),
                         k.doc, k.role == KeyRole::kSession ? " (may change on `--resume`)" : "");
    }
    return out;
  }
  for (const ConfigKey& k : config_keys()) {
    std::string allowed = k.allowed_text();
    allowed.erase(std::remove(allowed.begin(), allowed.end(), '`'), allowed.end());
    std::string def = default_text(k);
    def.erase(std::remove(def.begin(), def.end(), '`'), def.end());
    out += fmt::format("{}  ({}; default {})\n    {}\n", k.path, allowed, def, k.doc);
  }
  return out;
}

std::string bases_table() {
  std::string out =
      "| `network.basis` | label | features (D state dimensions) | learned | its own keys | what "
      "it is |\n|---|---|---|---|---|---|\n";
  for (const BasisSpec* b : bases()) {
    std::vector<std::string> keys;
    for (const BasisKey& k : b->keys)
      keys.push_back(fmt::format("`network.{}.{}`", b->name, k.name));
    std::string label = b->name == kNoBasis
                            ? "`mlp`, `mlp_norm`, `mlp_wide`N, `mlp_norm_wide`N"
                            : fmt::format("`{}`{}", b->label, b->uses_degree ? "N" : "");
    // The feature count, from the spec, for one and for two dimensions at N = 4.
    const auto count = [&](int64_t d) { return b->feature_count(make_basis_args(*b, d, 4, 64)); };
    out +=
        fmt::format("| `{}` | {} | {} at N = 4: {} (D = 1), {} (D = 2) | {} | {} | {} |\n", b->name,
                    label, b->first_hidden_layer ? "the first hidden width" : "phi:", count(1),
                    count(2), b->learned ? "yes" : "no",
                    keys.empty() ? "-" : fmt::format("{}", fmt::join(keys, ", ")), b->doc);
  }
  return out + "\nEvery label takes `_ln` with `network.layer_norm: true` (`cheb4_ln`).\n";
}

}  // namespace chdqn
