// YAML tree helpers shared by run configs and sweep files: reading files strictly (no
// directories, no huge files, no duplicate keys) with located errors, `key.path=value`
// overrides that remember where they came from, reading integers before converting them, and
// finding a node by key path (for error line numbers).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/errors.h"
#include "dqn/config_schema.h"

namespace chdqn {

// A config or sweep file larger than this is refused before it is parsed (yaml-cpp spends a
// few hundred bytes per node: 256 KiB of YAML can take 80 MB, a 2.6-million-entry list
// gigabytes).
inline constexpr std::size_t kMaxYamlBytes = 256 << 10;

// An override and where it came from: `--set dqn.gamma=0.9`, or a sweep file's line.
struct KeyOverride {
  std::string assignment;  // "dqn.gamma=0.9" (the value is YAML)
  std::string file;        // "--set dqn.gamma=0.9", or the sweep file
  int line = 0;            // the sweep file's line (0: none)
};

// Overrides from the command line: origin "--set <assignment>".
std::vector<KeyOverride> command_line_overrides(const std::vector<std::string>& sets);

// An override that sets `key` to the text `value` as it is (quoted, so "{env}" or "a: b" stay
// text): --out DIR is text_override("out_dir", DIR, "--out DIR").
KeyOverride text_override(const std::string& key, const std::string& value, std::string file,
                          int line = 0);

// Where a tree came from, for error messages: the file, and the keys overrides replaced.
struct TreeSource {
  std::string file;
  struct Override {
    std::string key;
    std::string file;
    int line;
  };
  std::vector<Override> overrides;  // in the order applied

  // The last override that set `key`, a parent of it or a part of it; nullptr if none.
  const Override* override_of(const std::string& key) const;

  // A ConfigError at `key`: located at the override that set it, else at the node's line.
  ConfigError error(const YAML::Node& root, const std::string& key,
                    const std::string& problem) const;
  ConfigError error_at(const YAML::Node& node, const std::string& key,
                       const std::string& problem) const;
};

// The text of a YAML file: no such file, a directory, more than kMaxYamlBytes or an unreadable
// file are ConfigErrors naming the file.
std::string read_yaml_file(const std::string& path);

// read_yaml_file, then parse_yaml.
YAML::Node load_yaml_file(const std::string& path);

// Parses YAML text the same way; `source` names it in errors.
YAML::Node parse_yaml(const std::string& text, const std::string& source);

// Throws a ConfigError for the first mapping, anywhere in the tree, that holds a key twice
// (yaml-cpp keeps both and answers lookups with the first), naming both lines; also for keys
// that are not plain scalars.
void check_unique_keys(const YAML::Node& node, const std::string& source,
                       const std::string& path = "");

// Applies an override onto `root`, creating mappings as needed, and records it in `src`.
// Throws ConfigError (located at the override) for a malformed one.
void apply_set(YAML::Node& root, const KeyOverride& override_, TreeSource& src);

// The node at a dotted key path ("dqn.learning_rate"; "normalizer.low[2]" -> normalizer.low),
// or an invalid node.
YAML::Node find_node(const YAML::Node& root, const std::string& key_path);

// 1-based line of a node, 0 if unknown.
int line_of(const YAML::Node& node);

// Splits "a.b.c" into {"a", "b", "c"}.
std::vector<std::string> split_key_path(const std::string& key_path);

// "'text'" for a scalar, else "a list", "a mapping" or "null": what a message says it got.
std::string describe_node(const YAML::Node& node);

// The integer a scalar holds (1e5 and 50000.0 count, 1.5 does not), checked against `range`
// and `type_range` BEFORE it is converted, so 3e9 for a 32-bit key is reported as given:
// "must be in [1, 2147483647] (got 3e9)". `problem` is empty when `value` is good.
struct IntegerRead {
  int64_t value = 0;
  std::string problem;
};
IntegerRead read_integer(const YAML::Node& node, const Interval& range, const Interval& type_range);

}  // namespace chdqn
