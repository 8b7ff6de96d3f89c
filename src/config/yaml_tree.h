// YAML tree helpers shared by run configs and sweep files: parsing with located errors,
// `key.path=value` overrides, and finding a node by key path (for error line numbers).
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace chdqn {

// Where a tree came from, for error messages; remembers the keys set by --set.
struct TreeSource {
  std::string file;
  std::vector<std::string> set_keys;
  // " (set by --set)" if `key` (or a parent of it) came from --set, else "".
  std::string note(const std::string& key) const;
};

// Parses YAML text; throws ConfigError with the file and line on malformed YAML.
YAML::Node parse_yaml(const std::string& text, const std::string& source);

// Applies "key.path=value" (value parsed as YAML) onto `root`, creating mappings as needed.
// Throws ConfigError for a malformed override.
void apply_set(YAML::Node& root, const std::string& assignment, TreeSource& src);

// The node at a dotted key path ("dqn.learning_rate", "normalizer[2]" -> normalizer), or an
// invalid node.
YAML::Node find_node(const YAML::Node& root, const std::string& key_path);

// 1-based line of a node, 0 if unknown.
int line_of(const YAML::Node& node);

// Splits "a.b.c" into {"a", "b", "c"}.
std::vector<std::string> split_key_path(const std::string& key_path);

}  // namespace chdqn
