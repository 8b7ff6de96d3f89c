// The YAML edge: run config files -> RunConfig (strictly: unknown keys, wrong types,
// out-of-range values and malformed YAML are errors naming file, line and key path), and
// RunConfig -> resolved YAML (every key, defaults filled in). The only code that knows yaml-cpp.
#pragma once

#include <string>
#include <vector>

#include "dqn/config.h"
#include "dqn/train.h"

namespace chdqn {

// Reads `path`, applies `sets` ("key.path=value", value in YAML syntax) on top, fills the
// env's defaults and validates. Throws ConfigError.
RunConfig load_run_config(const std::string& path, const std::vector<std::string>& sets = {});

// The same from YAML text; `source` names it in errors.
RunConfig parse_run_config(const std::string& yaml, const std::string& source,
                           const std::vector<std::string>& sets = {});

// The resolved config: every key with its value, in the documented order.
std::string to_yaml(const RunConfig& config);

// What a checkpoint must match to be resumed: the resolved config without the keys that may
// change between sessions (budget, checkpoint interval, paths, run name).
std::string fingerprint(const RunConfig& config);

// The population member for a config (its resolved YAML and fingerprint).
MemberSpec make_member(const RunConfig& config);

}  // namespace chdqn
