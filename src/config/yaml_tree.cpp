#include "config/yaml_tree.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>

namespace chdqn {
namespace fs = std::filesystem;

std::vector<KeyOverride> command_line_overrides(const std::vector<std::string>& sets) {
  std::vector<KeyOverride> out;
  for (const auto& s : sets) out.push_back({.assignment = s, .file = "--set " + s});
  return out;
}

KeyOverride text_override(const std::string& key, const std::string& value, std::string file,
                          int line) {
  std::string quoted = "\"";
  for (const char ch : value) {
    if (ch == '"' || ch == '\\') quoted += '\\';
    quoted += ch;
  }
  quoted += '"';
  return {.assignment = key + "=" + quoted, .file = std::move(file), .line = line};
}

namespace {

bool covers(const std::string& set_key, const std::string& key) {
  return key == set_key || key.starts_with(set_key + ".") || key.starts_with(set_key + "[") ||
         set_key.starts_with(key + ".");
}

}  // namespace

const TreeSource::Override* TreeSource::override_of(const std::string& key) const {
  for (auto it = overrides.rbegin(); it != overrides.rend(); ++it) {
    if (covers(it->key, key)) return &*it;
  }
  return nullptr;
}

ConfigError TreeSource::error(const YAML::Node& root, const std::string& key,
                              const std::string& problem) const {
  if (const Override* o = override_of(key)) return {key, problem, o->file, o->line};
  return {key, problem, file, line_of(find_node(root, key))};
}

ConfigError TreeSource::error_at(const YAML::Node& node, const std::string& key,
                                 const std::string& problem) const {
  if (const Override* o = override_of(key)) return {key, problem, o->file, o->line};
  return {key, problem, file, line_of(node)};
}

std::string read_yaml_file(const std::string& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!fs::exists(status)) throw ConfigError("", "no such file", path);
  if (fs::is_directory(status)) throw ConfigError("", "is a directory, not a YAML file", path);
  if (!fs::is_regular_file(status)) throw ConfigError("", "is not a regular file", path);
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxYamlBytes) {
    throw ConfigError(
        "",
        fmt::format("{} bytes; a config or sweep file is at most {} bytes", size, kMaxYamlBytes),
        path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("", "cannot read file", path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

YAML::Node load_yaml_file(const std::string& path) {
  return parse_yaml(read_yaml_file(path), path);
}

namespace {

// What parse_yaml refuses before yaml-cpp builds a tree: a control character (a NUL would cut
// every message that quotes the text; a config is text), an alias (`*name`: a 658-byte file of
// nested aliases expands to billions of nodes), a second document (`---`: yaml-cpp's Load reads
// only the first, the rest would be ignored). Found with yaml-cpp's event parser, which sees an
// alias as one event however much it would expand to.
class RefusedYaml : public YAML::EventHandler {
 public:
  explicit RefusedYaml(std::string source) : source_(std::move(source)) {}
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1) {
      throw ConfigError("",
                        "a second YAML document ('---'): a config or sweep file holds one "
                        "document (the second would be ignored)",
                        source_, mark.line + 1);
    }
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    throw ConfigError("",
                      "a YAML alias (*name): aliases are not read in config and sweep files "
                      "(they can expand without bound); write the value out",
                      source_, mark.line + 1);
  }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

 private:
  std::string source_;
  int documents_ = 0;
};

void check_text(const std::string& text, const std::string& source) {
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto ch = static_cast<unsigned char>(text[i]);
    if (ch == '\n') ++line;
    if ((ch < 0x20 && ch != '\n' && ch != '\t' && ch != '\r') || ch == 0x7f) {
      throw ConfigError("",
                        fmt::format("control character 0x{:02x} (byte {}): a config or sweep file "
                                    "is text",
                                    ch, i + 1),
                        source, line);
    }
  }
}

}  // namespace

namespace {

// parse_yaml without the duplicate-key check (apply_set runs it with the key's path).
YAML::Node load_yaml_text(const std::string& text, const std::string& source) {
  if (text.size() > kMaxYamlBytes) {
    throw ConfigError(
        "", fmt::format("{} bytes of YAML; at most {} are read", text.size(), kMaxYamlBytes),
        source);
  }
  check_text(text, source);
  YAML::Node root;
  try {
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      RefusedYaml handler(source);
      while (parser.HandleNextDocument(handler)) {
      }
    }
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("", fmt::format("malformed YAML: {}", e.msg), source, e.mark.line + 1);
  }
  return root;
}

}  // namespace

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  YAML::Node root = load_yaml_text(text, source);
  check_unique_keys(root, source);
  return root;
}

void check_unique_keys(const YAML::Node& node, const std::string& source, const std::string& path) {
  const auto join = [&](const std::string& k) { return path.empty() ? k : path + "." + k; };
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      check_unique_keys(node[i], source, fmt::format("{}[{}]", path, i));
    }
    return;
  }
  if (!node.IsMap()) return;
  std::vector<std::pair<std::string, int>> seen;  // key, line
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      throw ConfigError(path, "keys must be plain names, not lists or mappings", source,
                        line_of(kv.first));
    }
    const std::string key = kv.first.Scalar();
    for (const auto& [k, line] : seen) {
      if (k == key) {
        throw ConfigError(join(key),
                          fmt::format("duplicate key (first at line {}, again at line {}); YAML "
                                      "would keep only one of them: remove one",
                                      line, line_of(kv.first)),
                          source, line_of(kv.first));
      }
    }
    seen.emplace_back(key, line_of(kv.first));
    check_unique_keys(kv.second, source, join(key));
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

namespace {

// Sets `name` of the mapping `node` to `value`, merging: a mapping given where a mapping is
// (`--set 'dqn={gamma: 0.9}'`, a sweep's `{dqn: {gamma: 0.95}}`) sets each of its keys and
// keeps the others, instead of replacing the section (which silently returned every other key
// of it to its default). Every key set is appended to `keys` (for errors located at the
// override).
void merge_set(YAML::Node& node, const std::string& name, const YAML::Node& value,
               const std::string& path, std::vector<std::string>& keys) {
  const YAML::Node& read = node;  // const access never inserts
  const YAML::Node current = read[name];
  if (value.IsMap() && current && current.IsMap()) {
    YAML::Node child = node[name];
    for (const auto& kv : value) {
      const std::string k = kv.first.Scalar();
      merge_set(child, k, kv.second, path + "." + k, keys);
    }
    return;
  }
  node[name] = YAML::Clone(value);
  keys.push_back(path);
}

}  // namespace

void apply_set(YAML::Node& root, const KeyOverride& o, TreeSource& src) {
  const std::string& assignment = o.assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("", fmt::format("'{}': expected key.path=value", assignment), o.file, o.line);
  }
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  for (const auto& p : split_key_path(key)) {
    if (p.empty()) throw ConfigError(key, "empty component in the key path", o.file, o.line);
  }
  if (value.size() > kMaxYamlBytes) {
    throw ConfigError(
        key, fmt::format("a value of {} bytes; at most {} are read", value.size(), kMaxYamlBytes),
        o.file.substr(0, 60) + "...", o.line);
  }
  YAML::Node parsed;
  try {
    parsed = load_yaml_text(value, o.file);
  } catch (const ConfigError& e) {
    if (e.problem().starts_with("a second YAML document")) {  // `{env}/x`: a mapping, then text
      throw ConfigError(key,
                        fmt::format("the value '{}' is not one YAML value; quote text that holds "
                                    "braces or ': ' (--set '{}=\"{}\"')",
                                    value, key, value),
                        o.file, o.line);
    }
    throw ConfigError(key, fmt::format("the value '{}' is not usable: {}", value, e.problem()),
                      o.file, o.line);
  }
  try {
    check_unique_keys(parsed, o.file, key);
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), e.problem(), o.file, o.line);
  }
  if (is_config_section(key) && !parsed.IsMap()) {
    // `--set dqn=null` would drop the file's whole dqn section, every key back to its default.
    throw ConfigError(
        key,
        fmt::format("is a section, not a key: set one of its keys (--set "
                    "{}.<key>=value) or give a mapping (--set '{}={{<key>: value}}'), "
                    "got {}",
                    key, key, describe_node(parsed)),
        o.file, o.line);
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  const auto parts = split_key_path(key);
  YAML::Node node = root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node.IsMap()) {
      throw ConfigError(key, fmt::format("'{}' is not a mapping", parts[i]), o.file, o.line);
    }
    YAML::Node child = node[parts[i]];
    if (!child || child.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    }
    node.reset(node[parts[i]]);
  }
  if (!node.IsMap()) {
    const std::string parent = parts.size() > 1 ? parts[parts.size() - 2] : "the top level";
    throw ConfigError(key, fmt::format("'{}' is not a mapping", parent), o.file, o.line);
  }
  std::vector<std::string> keys;
  merge_set(node, parts.back(), parsed, key, keys);
  for (const auto& k : keys) src.overrides.push_back({k, o.file, o.line});
}

YAML::Node find_node(const YAML::Node& root, const std::string& key_path) {
  const YAML::Node none(YAML::NodeType::Undefined);  // YAML::Node() would be a defined null
  std::string path = key_path;
  const auto bracket = path.find('[');
  if (bracket != std::string::npos) path = path.substr(0, bracket);
  if (path.empty() || !root || !root.IsMap()) return none;
  YAML::Node node;
  node.reset(root);
  for (const auto& part : split_key_path(path)) {
    const YAML::Node& cur = node;  // const access never inserts
    if (!cur.IsMap() || !cur[part]) return none;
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

std::string describe_node(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "null";
}

IntegerRead read_integer(const YAML::Node& node, const Interval& range,
                         const Interval& type_range) {
  const auto fail = [&](const std::string& problem) { return IntegerRead{.problem = problem}; };
  if (!node.IsScalar()) return fail("expected an integer, got " + describe_node(node));
  const std::string& text = node.Scalar();
  const auto check = [&](double v) -> std::string {
    const std::string p = number_problem(v, range, type_range, false);
    return p.empty() ? "" : fmt::format("{} (got {})", p, text);
  };
  // Plain decimal digits: exact, whatever their size.
  int64_t exact = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, exact);
  if (ptr == end && ec == std::errc()) {
    if (auto p = check(static_cast<double>(exact)); !p.empty()) return fail(p);
    return {.value = exact};
  }
  if (ptr == end && ec == std::errc::result_out_of_range) {
    return fail(check(text.front() == '-' ? -HUGE_VAL : HUGE_VAL));
  }
  // 1e5, 50000.0: integral values written as reals.
  double d = 0;
  if (YAML::convert<double>::decode(node, d) && std::isfinite(d)) {
    if (std::floor(d) != d) return fail(fmt::format("expected an integer, got '{}'", text));
    if (auto p = check(d); !p.empty()) return fail(p);
    return {.value = static_cast<int64_t>(d)};
  }
  // 0x10, 0o17: what YAML itself reads as integers.
  if (YAML::convert<int64_t>::decode(node, exact)) {
    if (auto p = check(static_cast<double>(exact)); !p.empty()) return fail(p);
    return {.value = exact};
  }
  return fail(fmt::format("expected an integer, got '{}'", text));
}

}  // namespace chdqn
