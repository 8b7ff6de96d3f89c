// chdqn config keys [--format md|text]
//   Every config key: its allowed values, default and meaning, from the one schema the parser,
//   the validator and the resolved config.yaml use (docs/configuration.md carries the md table).
// chdqn config bases
//   The registered feature bases (nets/bases/): docs/configuration.md's "Bases" table.
// chdqn config resolve --config FILE [--set key.path=value ...]
//   Prints the resolved config a run would use (every key, the current config_version; an older
//   file migrated), or the config error (exit 2). Nothing is written.
#include <fmt/format.h>

#include "cli/commands.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "dqn/config_schema.h"

namespace chdqn::cli {

Command add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("config", "Config keys (the schema) and resolved configs");
  cmd->require_subcommand(1);

  auto* keys = cmd->add_subcommand("keys", "Every config key: values, default, meaning");
  auto format = std::make_shared<std::string>("text");
  keys->add_option("--format", *format, "md (docs/configuration.md's table) or text")
      ->check(CLI::IsMember({"md", "text"}));

  auto* bases = cmd->add_subcommand("bases", "The registered feature bases (Markdown)");

  auto* resolve = cmd->add_subcommand("resolve", "Print the resolved config.yaml a run would use");
  struct ResolveArgs {
    std::string config;
    std::vector<std::string> sets;
  };
  auto a = std::make_shared<ResolveArgs>();
  resolve->add_option("--config", a->config, "run config YAML")->required();
  resolve->add_option("--set", a->sets, "override a key: --set dqn.learning_rate=5e-4");

  return {cmd, [keys, format, bases, resolve, a]() {
            if (bases->parsed()) {
              fmt::print("{}", bases_table());
              return kExitOk;
            }
            if (keys->parsed()) {
              fmt::print("{}", config_keys_table(*format == "md" ? KeysFormat::kMarkdown
                                                                 : KeysFormat::kText));
              return kExitOk;
            }
            if (resolve->parsed()) {
              try {
                fmt::print("{}", to_yaml(load_run_config(a->config, a->sets)));
              } catch (const ConfigError& e) {
                fmt::print(stderr, "chdqn config: config error: {}\n", e.what());
                return kExitBadInput;
              }
              return kExitOk;
            }
            return kExitBadInput;
          }};
}

}  // namespace chdqn::cli
