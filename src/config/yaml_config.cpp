#include "config/yaml_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include "config/yaml_tree.h"
#include "core/errors.h"

namespace chdqn {
namespace {

// Reads one mapping strictly: every key must be known; `done()` reports the first unknown one.
class Section {
 public:
  Section(YAML::Node node, std::string path, const TreeSource& src)
      : node_(std::move(node)), path_(std::move(path)), src_(src) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail_at(node_, path_, "expected a mapping");
  }

  template <class T>
  void get(const std::string& key, T& out) {
    known_.push_back(key);
    if (!node_ || node_.IsNull()) return;
    const YAML::Node& map = node_;  // const access never inserts
    const YAML::Node v = map[key];
    if (!v) return;
    out = convert<T>(v, join(key));
  }

  // A string key whose value must be one of `choices` (parsed by `parse`).
  template <class Enum, class Parse>
  void get_choice(const std::string& key, Enum& out, Parse parse, const char* choices) {
    std::string text;
    get(key, text);
    if (text.empty()) return;
    const auto v = parse(text);
    if (!v) {
      const YAML::Node& map = node_;
      fail_at(map[key], join(key), fmt::format("'{}' is not one of {}", text, choices));
    }
    out = *v;
  }

  Section sub(const std::string& key) {
    known_.push_back(key);
    const YAML::Node& map = node_;
    YAML::Node v = (node_ && node_.IsMap()) ? map[key] : YAML::Node();
    return {v, join(key), src_};
  }

  void done() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      const auto key = kv.first.as<std::string>();
      if (std::find(known_.begin(), known_.end(), key) == known_.end()) {
        fail_at(kv.first, join(key),
                fmt::format("unknown key (known keys{}: {})", path_.empty() ? "" : " of " + path_,
                            fmt::join(known_, ", ")));
      }
    }
  }

  [[noreturn]] void fail_at(const YAML::Node& n, const std::string& key,
                            const std::string& problem) const {
    throw ConfigError(key, problem + src_.note(key), src_.file, line_of(n));
  }

 private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  template <class T>
  T convert(const YAML::Node& v, const std::string& key) const {
    if constexpr (std::is_same_v<T, bool>) {
      bool b = false;
      if (v.IsScalar() && YAML::convert<bool>::decode(v, b)) return b;
      fail_at(v, key, fmt::format("expected true or false, got '{}'", scalar(v)));
    } else if constexpr (std::is_integral_v<T>) {
      if (v.IsScalar()) {
        // Accept 1e5 and 50000.0 for integers, not 1.5.
        double d = 0;
        if (YAML::convert<double>::decode(v, d) && std::isfinite(d) && std::floor(d) == d) {
          if (std::is_unsigned_v<T> && d < 0) {
            fail_at(v, key, fmt::format("must be >= 0, got {}", scalar(v)));
          }
          if (std::abs(d) < 9.0e15) return static_cast<T>(d);
        }
        T i{};
        if (YAML::convert<T>::decode(v, i)) return i;
      }
      fail_at(v, key, fmt::format("expected an integer, got '{}'", scalar(v)));
    } else if constexpr (std::is_floating_point_v<T>) {
      double d = 0;
      if (v.IsScalar() && YAML::convert<double>::decode(v, d)) return d;
      fail_at(v, key, fmt::format("expected a number, got '{}'", scalar(v)));
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (v.IsScalar()) return v.Scalar();
      fail_at(v, key, "expected a string");
    } else {  // std::vector<E>
      if (!v.IsSequence()) fail_at(v, key, fmt::format("expected a list, got '{}'", scalar(v)));
      T out;
      for (std::size_t i = 0; i < v.size(); ++i) {
        out.push_back(convert<typename T::value_type>(v[i], fmt::format("{}[{}]", key, i)));
      }
      return out;
    }
  }

  static std::string scalar(const YAML::Node& v) {
    if (v.IsScalar()) return v.Scalar();
    if (v.IsSequence()) return "a list";
    if (v.IsMap()) return "a mapping";
    return "null";
  }

  YAML::Node node_;
  std::string path_;
  const TreeSource& src_;
  std::vector<std::string> known_;
};

std::optional<LossKind> parse_loss(const std::string& s) {
  if (s == "mse") return LossKind::kMse;
  if (s == "huber") return LossKind::kHuber;
  return std::nullopt;
}

std::optional<ShapingKind> parse_shaping(const std::string& s) {
  if (s == "none") return ShapingKind::kNone;
  if (s == "height_bonus") return ShapingKind::kHeightBonus;
  if (s == "potential") return ShapingKind::kPotential;
  return std::nullopt;
}

RunConfig from_tree(const YAML::Node& root, const TreeSource& src) {
  if (root && !root.IsNull() && !root.IsMap()) {
    throw ConfigError("", "the top level must be a mapping of keys", src.file, line_of(root));
  }
  // The env decides the defaults, so it is read first.
  std::string env = "CartPole-v1";
  if (root && root["env"]) {
    Section top(root, "", src);
    top.get("env", env);
  }
  RunConfig c;
  try {
    c = default_run_config(env);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("env", e.what(), src.file, line_of(root["env"]));
  }

  Section top(root, "", src);
  top.get("env", c.env);
  top.get("seed", c.seed);
  top.get("run_name", c.run_name);
  top.get("out_dir", c.out_dir);
  top.get("score_window", c.score_window);
  top.get("threads", c.threads);

  Section net = top.sub("network");
  net.get("model", c.network.model);
  net.get_choice("basis", c.network.basis, parse_basis,
                 "none, chebyshev, fourier, fourier_coupled");
  net.get("degree", c.network.degree);
  net.get("hidden", c.network.hidden);
  net.get("activation", c.network.activation);
  net.get("normalize_input", c.network.normalize_input);
  net.get("match_chebyshev_parameters", c.network.match_chebyshev_parameters);
  net.done();

  Section norm = top.sub("normalizer");
  norm.get("low", c.normalizer.low);
  norm.get("high", c.normalizer.high);
  norm.done();

  Section dqn = top.sub("dqn");
  dqn.get("gamma", c.dqn.gamma);
  dqn.get("learning_rate", c.dqn.learning_rate);
  dqn.get("adam_beta1", c.dqn.adam_beta1);
  dqn.get("adam_beta2", c.dqn.adam_beta2);
  dqn.get("adam_eps", c.dqn.adam_eps);
  dqn.get("batch_size", c.dqn.batch_size);
  dqn.get("replay_capacity", c.dqn.replay_capacity);
  dqn.get("target_update_every", c.dqn.target_update_every);
  dqn.get("learning_starts", c.dqn.learning_starts);
  dqn.get("train_every", c.dqn.train_every);
  dqn.get_choice("loss", c.dqn.loss, parse_loss, "mse, huber");
  dqn.get("huber_delta", c.dqn.huber_delta);
  dqn.get("max_grad_norm", c.dqn.max_grad_norm);
  dqn.done();

  Section ex = top.sub("exploration");
  ex.get("epsilon_start", c.exploration.epsilon_start);
  ex.get("epsilon_end", c.exploration.epsilon_end);
  ex.get("decay_steps", c.exploration.decay_steps);
  ex.done();

  Section budget = top.sub("budget");
  budget.get("episodes", c.budget.episodes);
  budget.get("steps", c.budget.steps);
  budget.done();

  Section ev = top.sub("evaluation");
  ev.get("every_episodes", c.evaluation.every_episodes);
  ev.get("every_steps", c.evaluation.every_steps);
  ev.get("episodes", c.evaluation.episodes);
  ev.done();

  Section ck = top.sub("checkpoint");
  ck.get("every_episodes", c.checkpoint.every_episodes);
  ck.done();

  Section sh = top.sub("reward_shaping");
  sh.get_choice("kind", c.reward_shaping.kind, parse_shaping, "none, height_bonus, potential");
  sh.get("coef", c.reward_shaping.coef);
  sh.done();

  Section solve = top.sub("solve");
  solve.get("threshold", c.solve.threshold);
  solve.get("window", c.solve.window);
  solve.done();

  top.done();
  return c;
}

}  // namespace

RunConfig parse_run_config(const std::string& yaml, const std::string& source,
                           const std::vector<std::string>& sets) {
  TreeSource src{.file = source};
  YAML::Node root = parse_yaml(yaml, source);
  for (const auto& s : sets) apply_set(root, s, src);
  RunConfig c = from_tree(root, src);
  try {
    validate(c);
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), e.problem() + src.note(e.key()), source,
                      line_of(find_node(root, e.key())));
  }
  return c;
}

RunConfig load_run_config(const std::string& path, const std::vector<std::string>& sets) {
  if (!std::filesystem::exists(path)) throw ConfigError("", "no such file", path);
  std::ifstream in(path);
  if (!in) throw ConfigError("", "cannot read file", path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_run_config(ss.str(), path, sets);
}

namespace {

YAML::Node num(double v) { return YAML::Node(fmt::format("{}", v)); }
YAML::Node nums(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const double x : v) n.push_back(num(x));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}
template <class T>
YAML::Node ints(const std::vector<T>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const T x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

YAML::Node tree(const RunConfig& c, bool for_fingerprint) {
  YAML::Node r;
  r["env"] = c.env;
  r["seed"] = c.seed;
  if (!for_fingerprint) {
    r["run_name"] = c.run_name;
    r["out_dir"] = c.out_dir;
  }
  r["network"]["model"] = c.network.model;
  r["network"]["basis"] = to_string(c.network.basis);
  r["network"]["degree"] = c.network.degree;
  r["network"]["hidden"] = ints(c.network.hidden);
  r["network"]["activation"] = c.network.activation;
  r["network"]["normalize_input"] = c.network.normalize_input;
  r["network"]["match_chebyshev_parameters"] = c.network.match_chebyshev_parameters;
  r["normalizer"]["low"] = nums(c.normalizer.low);
  r["normalizer"]["high"] = nums(c.normalizer.high);
  r["dqn"]["gamma"] = num(c.dqn.gamma);
  r["dqn"]["learning_rate"] = num(c.dqn.learning_rate);
  r["dqn"]["adam_beta1"] = num(c.dqn.adam_beta1);
  r["dqn"]["adam_beta2"] = num(c.dqn.adam_beta2);
  r["dqn"]["adam_eps"] = num(c.dqn.adam_eps);
  r["dqn"]["batch_size"] = c.dqn.batch_size;
  r["dqn"]["replay_capacity"] = c.dqn.replay_capacity;
  r["dqn"]["target_update_every"] = c.dqn.target_update_every;
  r["dqn"]["learning_starts"] = c.dqn.learning_starts;
  r["dqn"]["train_every"] = c.dqn.train_every;
  r["dqn"]["loss"] = to_string(c.dqn.loss);
  r["dqn"]["huber_delta"] = num(c.dqn.huber_delta);
  r["dqn"]["max_grad_norm"] = num(c.dqn.max_grad_norm);
  r["exploration"]["epsilon_start"] = num(c.exploration.epsilon_start);
  r["exploration"]["epsilon_end"] = num(c.exploration.epsilon_end);
  r["exploration"]["decay_steps"] = c.exploration.decay_steps;
  if (!for_fingerprint) {
    r["budget"]["episodes"] = c.budget.episodes;
    r["budget"]["steps"] = c.budget.steps;
  }
  r["evaluation"]["every_episodes"] = c.evaluation.every_episodes;
  r["evaluation"]["every_steps"] = c.evaluation.every_steps;
  r["evaluation"]["episodes"] = c.evaluation.episodes;
  if (!for_fingerprint) r["checkpoint"]["every_episodes"] = c.checkpoint.every_episodes;
  r["reward_shaping"]["kind"] = to_string(c.reward_shaping.kind);
  r["reward_shaping"]["coef"] = num(c.reward_shaping.coef);
  r["solve"]["threshold"] = num(c.solve.threshold);
  r["solve"]["window"] = c.solve.window;
  r["score_window"] = c.score_window;
  r["threads"] = c.threads;
  return r;
}

std::string emit(const YAML::Node& n) {
  YAML::Emitter out;
  out << n;
  return std::string(out.c_str()) + "\n";
}

}  // namespace

std::string to_yaml(const RunConfig& config) {
  return "# Resolved by chdqn: every key with the value this run used (docs/configuration.md).\n" +
         emit(tree(config, false));
}

std::string fingerprint(const RunConfig& config) { return emit(tree(config, true)); }

MemberSpec make_member(const RunConfig& config) {
  return MemberSpec{
      .config = config, .resolved_yaml = to_yaml(config), .fingerprint = fingerprint(config)};
}

}  // namespace chdqn
