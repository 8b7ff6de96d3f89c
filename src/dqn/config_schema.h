// The config keys, declared once. Each entry of `config_keys()` (config_schema.cpp) gives a key's
// path (= its field path in RunConfig), type, allowed values, role and one-line doc, and reaches
// the field through an accessor. Everything else is derived from that table: the YAML parser
// (src/config/yaml_config.cpp: known keys, types, ranges checked before converting), the
// per-key part of validate(), the resolved config.yaml and the checkpoint fingerprint, `--set`,
// and the keys table of docs/configuration.md (`chdqn config keys --format md`). Rules that
// relate several keys stay in validate() (config.cpp).
//
// Adding a key is one entry in config_schema.cpp's make_keys(), e.g.
//   add(number(CHDQN_KEY(dqn.learning_rate), Interval::above(0), "Adam step size"));
// plus the field (with its default) in config.h; then paste `build/chdqn config keys --format
// md` between the keys markers of docs/configuration.md (tests/test_config.cpp checks both: a
// field without a key, or a stale docs table, fails). No LibTorch, no YAML here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dqn/config.h"

namespace chdqn {

enum class KeyType { kBool, kInt, kReal, kText, kChoice, kIntList, kRealList };

enum class KeyRole {
  kRun,      // describes the run: part of the fingerprint a checkpoint must match
  kSession,  // may change between the sessions of a run (budget, checkpoints, paths)
  kFormat,   // config_version: the file's format, not the run (not in the fingerprint)
};

// A key's value: integers as int64, reals as double, choices as their text, lists as vectors.
using KeyValue =
    std::variant<bool, int64_t, double, std::string, std::vector<int64_t>, std::vector<double>>;

// An interval of numbers (an infinite end is unbounded).
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Interval any() { return {}; }
  static Interval at_least(double lo) { return {.lo = lo}; }
  static Interval above(double lo) { return {.lo = lo, .lo_open = true}; }
  static Interval closed(double lo, double hi) { return {.lo = lo, .hi = hi}; }
  static Interval left_open(double lo, double hi) { return {.lo = lo, .hi = hi, .lo_open = true}; }
  static Interval right_open(double lo, double hi) { return {.lo = lo, .hi = hi, .hi_open = true}; }

  bool contains(double v) const;
  Interval intersect(const Interval& other) const;
  // "in (0, 1]", ">= 1", "> 0", "" (unbounded).
  std::string text() const;
};

struct ConfigKey {
  std::string path;  // "dqn.learning_rate"
  KeyType type = KeyType::kReal;
  KeyRole role = KeyRole::kRun;
  Interval range;                    // numbers, and each element of a list
  Interval type_range;               // what the field's C++ type holds (integers)
  std::size_t min_items = 0;         // lists
  std::size_t max_items = 0;         // lists (checked before converting the elements)
  std::vector<std::string> choices;  // kChoice
  std::string (*text_rule)(const std::string&) = nullptr;  // kText: problem with a value, or ""
  std::string default_doc;  // docs' default column; "" = the value default_run_config gives
  std::string doc;          // one line (Markdown) for docs/configuration.md
  std::function<KeyValue(const RunConfig&)> get;
  std::function<void(RunConfig&, const KeyValue&)> set;
  // Whether the key is part of this config - written in its resolved config.yaml and its
  // fingerprint - or left out, as it is at its default and means nothing here (a basis' own
  // key for another basis, network.layer_norm false), so that adding such a key changes no
  // other run's files. nullptr: always.
  std::function<bool(const RunConfig&)> written;
  // Why the key may not be given for this config ("" if it may): network.rbf.width when the
  // basis is not rbf. nullptr: always allowed.
  std::function<std::string(const RunConfig&)> refused;

  // Builder steps for the table.
  ConfigKey session() &&;
  ConfigKey defaults(std::string text) &&;
  bool is_written(const RunConfig& c) const { return !written || written(c); }

  // The problem with one number for this key (range, then what the type holds), or "".
  std::string number_problem(double v) const;
  // The problem with a list's length, or "".
  std::string items_problem(std::size_t n) const;
  // The problem with a choice or text value, or "".
  std::string text_problem(const std::string& v) const;
  // The allowed values, for the docs: "number in (0, 1]", "`mse`, `huber`", ...
  std::string allowed_text() const;
};

// The problem with a number `v` ("must be in (0, 1]") or "": outside `range`, outside what the
// field's type holds (`type_range`), or, for `real` keys, not finite.
std::string number_problem(double v, const Interval& range, const Interval& type_range, bool real);

// What check_key_value finds: a key (or an element, "network.hidden[2]") and its problem.
struct KeyProblem {
  std::string key;
  std::string problem;
};

// Every key, in the order of the resolved config.yaml.
const std::vector<ConfigKey>& config_keys();

// The key at `path`, or nullptr.
const ConfigKey* find_config_key(std::string_view path);

// The key at `path`; std::logic_error if there is none (validate() names keys through this,
// so a rule cannot name a key the schema lacks).
const ConfigKey& config_key(std::string_view path);

// Whether `path` is a section (a prefix of keys: "dqn", "network"); "" is the top level.
bool is_config_section(std::string_view path);

// The names directly under a section, in schema order ("" = the top level).
std::vector<std::string> config_section_children(std::string_view section);

// The first problem with a value for `key` (type range, range, items, choices), if any.
std::optional<KeyProblem> check_key_value(const ConfigKey& key, const KeyValue& value);

// A value as the resolved config writes it: 0.001, [64, 64], true, CartPole-v1.
std::string format_key_value(const KeyValue& value);

// The keys table: Markdown (docs/configuration.md) or plain text.
enum class KeysFormat { kMarkdown, kText };
std::string config_keys_table(KeysFormat format);

// The registered bases (nets/basis.h) as a Markdown table: value, label, features, whether
// learned, their own keys, what each is (docs/configuration.md, "Bases").
std::string bases_table();

}  // namespace chdqn
