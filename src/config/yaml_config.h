// The YAML edge: run config files -> RunConfig, and RunConfig -> resolved YAML, both driven by the
// key schema (dqn/config_schema.h). Reading is strict: unknown keys, duplicate keys, wrong
// types, out-of-range values (checked before converting), malformed YAML, a missing file or a
// directory are ConfigErrors naming where (file:line, or the --set argument), the key path
// and the problem. A file without `config_version` is version 1 and is migrated, with a
// warning. The only code that knows yaml-cpp.
#pragma once

#include <string>
#include <vector>

#include "config/yaml_tree.h"
#include "dqn/config.h"
#include "dqn/train.h"

namespace chdqn {

// A run config as read, and what reading it had to say.
struct LoadedConfig {
  RunConfig config;
  int file_version = kConfigVersion;  // the config_version the file was written in
  std::vector<std::string> warnings;  // one per migration, naming the file and what changed
};

// Reads `path`, applies the overrides on top, migrates an older config_version, fills the
// env's defaults, validates, and sets network.model to the model label. Throws ConfigError.
LoadedConfig read_run_config(const std::string& path, const std::vector<KeyOverride>& overrides);

// The same from YAML text; `source` names it in errors.
LoadedConfig read_run_config_text(const std::string& yaml, const std::string& source,
                                  const std::vector<KeyOverride>& overrides);

// read_run_config with `sets` from the command line ("key.path=value", reported as
// "--set key.path=value"); warnings go to spdlog::warn.
RunConfig load_run_config(const std::string& path, const std::vector<std::string>& sets = {});

// The same from YAML text.
RunConfig parse_run_config(const std::string& yaml, const std::string& source,
                           const std::vector<std::string>& sets = {});

// The resolved config: config_version and every key with its value, in schema order.
std::string to_yaml(const RunConfig& config);

// What a checkpoint must match to be resumed: the resolved config without the keys that may
// change between sessions (KeyRole::kSession: budget, checkpoint interval, paths, run name)
// and without config_version.
std::string fingerprint(const RunConfig& config);

// The population member for a config (network.model resolved; its resolved YAML and
// fingerprint).
MemberSpec make_member(const RunConfig& config);

}  // namespace chdqn
