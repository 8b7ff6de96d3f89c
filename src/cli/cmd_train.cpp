// chdqn train --config FILE [--set key.path=value ...] [--out DIR] [--seeds LIST] [--resume]
//
// Trains one run, or with --seeds a population of runs that differ only in their seed
// (trained in lockstep in this process; each writes its own run folder). Exit: 0 completed,
// 1 diverged or failed, 2 bad config / existing folder (nothing written), 3 interrupted by a
// signal after checkpointing (rerun with --resume).
#include <cstdio>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "dqn/train.h"

namespace chdqn::cli {
namespace {

// "0,1,2", "0-9", "0-4,10" -> seeds.
std::vector<uint64_t> parse_seeds(const std::string& text) {
  std::vector<uint64_t> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    try {
      if (dash == std::string::npos) {
        out.push_back(std::stoull(item));
      } else {
        const uint64_t a = std::stoull(item.substr(0, dash));
        const uint64_t b = std::stoull(item.substr(dash + 1));
        if (b < a) throw std::invalid_argument("range");
        for (uint64_t s = a; s <= b; ++s) out.push_back(s);
      }
    } catch (const std::exception&) {
      throw ConfigError("--seeds", fmt::format("'{}' is not a seed list like 0,1,2 or 0-9", text));
    }
  }
  if (out.empty()) throw ConfigError("--seeds", "no seeds given");
  return out;
}

struct TrainArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string out;
  std::string seeds;
  bool resume = false;
  bool overwrite = false;
  bool quiet = false;
};

int run_train(const TrainArgs& a) {
  std::vector<MemberSpec> members;
  try {
    // Errors name the argument that caused them: "--set dqn.gamma=2: dqn.gamma: ...".
    std::vector<KeyOverride> overrides = command_line_overrides(a.sets);
    if (!a.out.empty()) overrides.push_back(text_override("out_dir", a.out, "--out " + a.out));
    LoadedConfig loaded = read_run_config(a.config, overrides);
    for (const auto& w : loaded.warnings) spdlog::warn("{}", w);  // a migrated config_version
    const RunConfig base = std::move(loaded.config);
    if (a.seeds.empty()) {
      members.push_back(make_member(base));
    } else {
      const auto seeds = parse_seeds(a.seeds);
      if (seeds.size() > 1 && base.run_name.find("{seed}") == std::string::npos) {
        throw ConfigError(
            "run_name",
            fmt::format("'{}' must contain {{seed}} to train several seeds", base.run_name),
            a.config);
      }
      for (const uint64_t s : seeds) {
        RunConfig c = base;
        c.seed = s;
        members.push_back(make_member(c));
      }
    }
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn train: config error: {}\n", e.what());
    return kExitBadInput;
  }

  TrainResult result;
  try {
    result = train(members,
                   TrainOptions{.resume = a.resume, .overwrite = a.overwrite, .quiet = a.quiet});
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn train: config error: {}\n", e.what());
    return kExitBadInput;
  } catch (const std::runtime_error& e) {
    fmt::print(stderr, "chdqn train: error: {}\n", e.what());
    return kExitBadInput;
  }
  for (const auto& m : result.members) {
    std::string line = fmt::format("{}: {}", m.run_dir, to_string(m.status));
    if (m.status != RunStatus::kSkipped) {
      line += fmt::format(", {} episodes, {} env steps, final score {:.2f}", m.episodes,
                          m.env_steps, m.final_score);
      if (m.final_eval) line += fmt::format(", greedy eval {:.2f}", *m.final_eval);
      if (m.solved_at_episode) line += fmt::format(", solved at episode {}", *m.solved_at_episode);
    }
    if (!m.message.empty()) line += " (" + m.message + ")";
    fmt::print("{}\n", line);
  }
  std::fflush(stdout);
  if (result.interrupted()) return kExitInterrupted;
  return result.all_completed() ? kExitOk : kExitProblem;
}

}  // namespace

Command add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("train", "Train a DQN / Ch-DQN run (or a population of seeds)");
  auto a = std::make_shared<TrainArgs>();
  cmd->add_option("--config", a->config, "run config YAML (e.g. experiments/configs/cartpole.yaml)")
      ->required();
  cmd->add_option("--set", a->sets, "override a key: --set dqn.learning_rate=5e-4 (repeatable)");
  cmd->add_option("--out", a->out, "output directory (overrides out_dir)");
  cmd->add_option("--seeds", a->seeds, "train these seeds as one population: 0,1,2 or 0-9");
  cmd->add_flag("--resume", a->resume, "continue from the run folder's checkpoint");
  cmd->add_flag("--overwrite", a->overwrite, "delete an existing run folder's files first");
  cmd->add_flag("--quiet", a->quiet, "no progress output");
  return {cmd, [a]() { return run_train(*a); }};
}

}  // namespace chdqn::cli
