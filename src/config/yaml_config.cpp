#include "config/yaml_config.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "core/errors.h"
#include "dqn/config_schema.h"

namespace chdqn {
namespace {

std::string join_path(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

// Every key in the tree must be a schema key or section; sections must be mappings.
void check_known_keys(const YAML::Node& node, const std::string& prefix, const TreeSource& src) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) {
    throw prefix.empty() ? src.error_at(node, "", "the top level must be a mapping of keys")
                         : src.error_at(node, prefix, "expected a mapping");
  }
  for (const auto& kv : node) {
    const std::string& name = kv.first.Scalar();
    const std::string path = join_path(prefix, name);
    if (name.find('.') != std::string::npos) {
      // `dqn.learning_rate: 0.5` in a file is one key named "dqn.learning_rate", not the key
      // learning_rate of section dqn: refused, or it would be silently ignored.
      const auto dot = name.find('.');
      throw src.error_at(
          kv.first, path,
          fmt::format("a key name in a file cannot contain '.': write it nested, as {}: {{{}: "
                      "...}} (dotted paths are for --set and sweep files)",
                      join_path(prefix, name.substr(0, dot)), name.substr(dot + 1)));
    }
    if (find_config_key(path) != nullptr) continue;
    if (is_config_section(path)) {
      check_known_keys(kv.second, path, src);
      continue;
    }
    throw src.error_at(
        kv.first, path,
        fmt::format("unknown key (known keys{}: {})", prefix.empty() ? "" : " of " + prefix,
                    fmt::join(config_section_children(prefix), ", ")));
  }
}

double read_real(const ConfigKey& k, const YAML::Node& n, const std::string& key,
                 const TreeSource& src) {
  double d = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, d)) {
    throw src.error_at(n, key, "expected a number, got " + describe_node(n));
  }
  if (const std::string p = k.number_problem(d); !p.empty()) {
    throw src.error_at(n, key, fmt::format("{} (got {})", p, n.Scalar()));
  }
  return d;
}

int64_t read_int(const ConfigKey& k, const YAML::Node& n, const std::string& key,
                 const TreeSource& src) {
  const IntegerRead r = read_integer(n, k.range, k.type_range);
  if (!r.problem.empty()) throw src.error_at(n, key, r.problem);
  return r.value;
}

// One key's value from its node: type, range (before converting), list length (before reading
// the elements), choices.
KeyValue read_value(const ConfigKey& k, const YAML::Node& n, const TreeSource& src) {
  switch (k.type) {
    case KeyType::kBool: {
      bool b = false;
      if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b)) {
        throw src.error_at(n, k.path, "expected true or false, got " + describe_node(n));
      }
      return b;
    }
    case KeyType::kInt:
      return read_int(k, n, k.path, src);
    case KeyType::kReal:
      return read_real(k, n, k.path, src);
    case KeyType::kText:
    case KeyType::kChoice: {
      if (!n.IsScalar()) throw src.error_at(n, k.path, "expected text, got " + describe_node(n));
      if (const std::string p = k.text_problem(n.Scalar()); !p.empty()) {
        throw src.error_at(n, k.path, p);
      }
      return n.Scalar();
    }
    case KeyType::kIntList:
    case KeyType::kRealList: {
      if (!n.IsSequence())
        throw src.error_at(n, k.path, "expected a list, got " + describe_node(n));
      if (const std::string p = k.items_problem(n.size()); !p.empty()) {
        throw src.error_at(n, k.path, fmt::format("{} (got {})", p, n.size()));
      }
      std::vector<int64_t> ints;
      std::vector<double> reals;
      for (std::size_t i = 0; i < n.size(); ++i) {
        const std::string key = fmt::format("{}[{}]", k.path, i);
        if (k.type == KeyType::kIntList) {
          ints.push_back(read_int(k, n[i], key, src));
        } else {
          reals.push_back(read_real(k, n[i], key, src));
        }
      }
      if (k.type == KeyType::kIntList) return ints;
      return reals;
    }
  }
  return false;
}

RunConfig from_tree(const YAML::Node& root, const TreeSource& src) {
  check_known_keys(root, "", src);
  // The env decides the defaults, so it is read first.
  const ConfigKey& env = config_key("env");
  RunConfig c = default_run_config(RunConfig{}.env);
  if (const YAML::Node n = find_node(root, env.path)) {
    env.set(c, read_value(env, n, src));
    c = default_run_config(c.env);
  }
  for (const ConfigKey& k : config_keys()) {
    if (const YAML::Node n = find_node(root, k.path)) k.set(c, read_value(k, n, src));
  }
  // Keys given where they mean nothing (a basis' own key for another basis) are refused, not
  // ignored.
  for (const ConfigKey& k : config_keys()) {
    if (!k.refused) continue;
    if (const YAML::Node n = find_node(root, k.path)) {
      if (const std::string why = k.refused(c); !why.empty()) throw src.error_at(n, k.path, why);
    }
  }
  // Every key of the selected basis held (defaults filled in), so a config and the one its
  // resolved YAML loads to are equal.
  c.network.basis_values = canonical_basis_values(c);
  return c;
}

// --- versions --------------------------------------------------------------------------------

int file_version(const YAML::Node& root, const TreeSource& src) {
  const YAML::Node n = find_node(root, "config_version");
  if (!n) return 1;
  const ConfigKey& k = config_key("config_version");
  const IntegerRead r = read_integer(n, k.range, k.type_range);
  if (!r.problem.empty()) {
    throw src.error_at(
        n, k.path,
        fmt::format("{} (this chdqn reads versions 1 to {})", r.problem, kConfigVersion));
  }
  return static_cast<int>(r.value);
}

// Version 1 -> 2. Version 1 is every config written before config_version existed:
//  - network.match_parameters_of_degree: -1 meant off; N >= 0 widened the MLP (basis none) to
//    the parameter count of the Ch-DQN of degree N with the same hidden layers, whatever
//    network.degree said (unused by basis none). Version 2 spells that
//    match_chebyshev_parameters: true with degree: N.
//  - the network was the reference implementation.
std::vector<std::string> migrate_v1(YAML::Node& root, const TreeSource& src) {
  std::vector<std::string> notes;
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root["network"] || root["network"].IsNull()) {
    root["network"] = YAML::Node(YAML::NodeType::Map);
  }
  YAML::Node net = root["network"];
  if (!net.IsMap()) return notes;  // reported as "network: expected a mapping" later
  const std::string old_key = "network.match_parameters_of_degree";
  if (const YAML::Node old = find_node(root, old_key)) {
    const IntegerRead r = read_integer(old, Interval::at_least(-1), Interval::closed(-1, 64));
    if (!r.problem.empty()) {
      throw src.error_at(old, old_key, r.problem + " (-1: off; N: match the Ch-DQN of degree N)");
    }
    if (find_node(root, "network.match_chebyshev_parameters")) {
      throw src.error_at(old, old_key,
                         "give either this (version 1) or network.match_chebyshev_parameters "
                         "(version 2), not both");
    }
    net.remove("match_parameters_of_degree");
    if (r.value < 0) {
      notes.push_back(fmt::format("{}: -1 (off) dropped", old_key));
    } else {
      const YAML::Node degree = find_node(root, "network.degree");
      notes.push_back(
          fmt::format("{}: {} -> network.match_chebyshev_parameters: true, network.degree: {}{}",
                      old_key, r.value, r.value,
                      degree && degree.IsScalar()
                          ? fmt::format(" (was {}, unused by basis none)", degree.Scalar())
                          : ""));
      net["match_chebyshev_parameters"] = true;
      net["degree"] = r.value;
    }
  }
  if (!find_node(root, "network.implementation")) {
    net["implementation"] = to_string(NetworkImplementation::kReference);
    notes.push_back("network.implementation: reference (what version-1 results were made with)");
  }
  return notes;
}

std::vector<std::string> migrate(YAML::Node& root, int version, const TreeSource& src) {
  std::vector<std::string> warnings;
  if (version == 1) {
    const auto notes = migrate_v1(root, src);
    warnings.push_back(fmt::format(
        "{}: no config_version: read as version 1 and migrated to version {}{}; add "
        "`config_version: {}` to a file you edit, or get the migrated file from `chdqn config "
        "resolve --config {}` (docs/configuration.md, \"Versions\")",
        src.file, kConfigVersion,
        notes.empty() ? std::string(" (nothing to change)")
                      : fmt::format(" ({})", fmt::join(notes, "; ")),
        kConfigVersion, src.file));
  }
  root["config_version"] = kConfigVersion;
  return warnings;
}

}  // namespace

LoadedConfig read_run_config_text(const std::string& yaml, const std::string& source,
                                  const std::vector<KeyOverride>& overrides) {
  TreeSource src{.file = source};
  YAML::Node root = parse_yaml(yaml, source);
  if (root && !root.IsNull() && !root.IsMap()) {
    throw src.error_at(root, "", "the top level must be a mapping of keys");
  }
  for (const auto& o : overrides) apply_set(root, o, src);
  LoadedConfig out;
  out.file_version = file_version(root, src);
  out.warnings = migrate(root, out.file_version, src);
  out.config = from_tree(root, src);
  try {
    validate(out.config);
  } catch (const ConfigError& e) {
    throw src.error(root, e.key(), e.problem());
  }
  out.config.network.model = model_label(out.config.network);
  return out;
}

LoadedConfig read_run_config(const std::string& path, const std::vector<KeyOverride>& overrides) {
  return read_run_config_text(read_yaml_file(path), path, overrides);
}

namespace {

RunConfig logged(LoadedConfig loaded) {
  for (const auto& w : loaded.warnings) spdlog::warn("{}", w);
  return std::move(loaded.config);
}

}  // namespace

RunConfig load_run_config(const std::string& path, const std::vector<std::string>& sets) {
  return logged(read_run_config(path, command_line_overrides(sets)));
}

RunConfig parse_run_config(const std::string& yaml, const std::string& source,
                           const std::vector<std::string>& sets) {
  return logged(read_run_config_text(yaml, source, command_line_overrides(sets)));
}

namespace {

YAML::Node value_node(const KeyValue& value) {
  return std::visit(
      [](const auto& v) -> YAML::Node {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          return YAML::Node(fmt::format("{}", v));  // shortest text that reads back exactly
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          YAML::Node n(YAML::NodeType::Sequence);
          for (const double x : v) n.push_back(fmt::format("{}", x));
          n.SetStyle(YAML::EmitterStyle::Flow);
          return n;
        } else if constexpr (std::is_same_v<T, std::vector<int64_t>>) {
          YAML::Node n(YAML::NodeType::Sequence);
          for (const int64_t x : v) n.push_back(x);
          n.SetStyle(YAML::EmitterStyle::Flow);
          return n;
        } else {
          return YAML::Node(v);
        }
      },
      value);
}

YAML::Node tree(const RunConfig& c, bool for_fingerprint) {
  YAML::Node root(YAML::NodeType::Map);
  for (const ConfigKey& k : config_keys()) {
    if (for_fingerprint && k.role != KeyRole::kRun) continue;
    if (!k.is_written(c)) continue;
    const auto parts = split_key_path(k.path);
    YAML::Node node = root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      const YAML::Node child = node[parts[i]];
      if (!child) node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[parts[i]]);
    }
    node[parts.back()] = value_node(k.get(c));
  }
  return root;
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
  RunConfig c = config;
  c.network.model = model_label(c.network);
  return MemberSpec{.config = c, .resolved_yaml = to_yaml(c), .fingerprint = fingerprint(c)};
}

}  // namespace chdqn
