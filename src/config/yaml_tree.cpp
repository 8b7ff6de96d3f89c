#include "config/yaml_tree.h"

#include <fmt/format.h>

#include "core/errors.h"

namespace chdqn {

std::string TreeSource::note(const std::string& key) const {
  for (const auto& k : set_keys) {
    if (key == k || key.rfind(k + ".", 0) == 0 || key.rfind(k + "[", 0) == 0 ||
        k.rfind(key + ".", 0) == 0) {
      return " (set by --set " + k + "=...)";
    }
  }
  return "";
}

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("", fmt::format("malformed YAML: {}", e.msg), source, e.mark.line + 1);
  }
}

std::vector<std::string> split_key_path(const std::string& key_path) {
  std::vector<std::string> parts;
  std::string cur;
  for (const char ch : key_path) {
    if (ch == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  return parts;
}

void apply_set(YAML::Node& root, const std::string& assignment, TreeSource& src) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("", fmt::format("--set '{}': expected key.path=value", assignment), src.file);
  }
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError(key, fmt::format("--set value '{}' is not valid YAML: {}", value, e.msg),
                      src.file);
  }
  const auto parts = split_key_path(key);
  for (const auto& p : parts) {
    if (p.empty()) throw ConfigError(key, "--set: empty component in the key path", src.file);
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node node = root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node.IsMap()) {
      throw ConfigError(key, fmt::format("--set: '{}' is not a mapping", parts[i]), src.file);
    }
    YAML::Node child = node[parts[i]];
    if (!child || child.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    }
    node.reset(node[parts[i]]);
  }
  if (!node.IsMap()) throw ConfigError(key, "--set: the parent is not a mapping", src.file);
  node[parts.back()] = parsed;
  src.set_keys.push_back(key);
}

YAML::Node find_node(const YAML::Node& root, const std::string& key_path) {
  std::string path = key_path;
  const auto bracket = path.find('[');
  if (bracket != std::string::npos) path = path.substr(0, bracket);
  if (path.empty() || !root || !root.IsMap()) return {};
  YAML::Node node;
  node.reset(root);
  for (const auto& part : split_key_path(path)) {
    const YAML::Node& cur = node;  // const access never inserts
    if (!cur.IsMap() || !cur[part]) return {};
    const YAML::Node next = cur[part];
    node.reset(next);
  }
  return node;
}

int line_of(const YAML::Node& node) {
  if (!node || !node.IsDefined()) return 0;
  const YAML::Mark m = node.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

}  // namespace chdqn
