// chdqn train --config FILE [--set key.path=value ...] [--out DIR] [--seeds LIST] [--resume]
//
// Trains one run, or with --seeds a population of runs that differ only in their seed
// (trained in lockstep in this process; each writes its own run folder). Exit codes by phase
// (dqn/train.h): 2 anything wrong before the first write - the config, the seeds, a run folder
// that exists or is locked by another writer, a checkpoint that cannot be used, not enough
// memory - and nothing is written; after it, 1 a run failed or diverged, 3 interrupted by a
// signal after checkpointing (rerun with --resume); 0 every run completed.
#include <algorithm>
#include <cstdio>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "config/sweep.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "core/runtime.h"
#include "dqn/resources.h"
#include "dqn/train.h"

namespace chdqn::cli {
namespace {

struct TrainArgs {
  std::string config;
  std::vector<std::string> sets;
  std::optional<std::string> out;    // unset: the config's out_dir; "" is refused
  std::optional<std::string> seeds;  // unset: the config's seed; "" is refused
  std::string out_text, seeds_text;  // as CLI11 parses them, into out and seeds when given
  bool resume = false;
  bool overwrite = false;
  bool quiet = false;
};

int run_train(const TrainArgs& a) {
  // Phase 1: everything is checked before anything is written (exit 2).
  std::vector<MemberSpec> members;
  TrainResult result;
  try {
    if (a.resume && a.overwrite) {
      throw ConfigError("--overwrite", "cannot be combined with --resume");
    }
    // Errors name the argument that caused them: "--set dqn.gamma=2: dqn.gamma: ...".
    std::vector<KeyOverride> overrides = command_line_overrides(a.sets);
    if (a.out) overrides.push_back(text_override("out_dir", *a.out, "--out " + *a.out));
    LoadedConfig loaded = read_run_config(a.config, overrides);
    for (const auto& w : loaded.warnings) spdlog::warn("{}", w);  // a migrated config_version
    const RunConfig base = std::move(loaded.config);
    const std::vector<uint64_t> seeds =
        a.seeds ? parse_seeds(*a.seeds, "--seeds", false) : std::vector<uint64_t>{base.seed};
    if (const int cores = usable_cores(); base.threads > cores) {
      // 100,000 threads would make the machine unusable (and SIGTERM wait for them).
      throw ConfigError("threads",
                        fmt::format("{} is more than the {} core{} this process may use",
                                    base.threads, cores, cores == 1 ? "" : "s"),
                        a.config);
    }
    if (seeds.size() > 1 && base.run_name.find("{seed}") == std::string::npos) {
      throw ConfigError(
          "run_name",
          fmt::format("'{}' must contain {{seed}} to train several seeds", base.run_name),
          a.config);
    }
    // train() checks it too; here, before building K members (100,000 seeds must not first
    // build 100,000 resolved configs).
    check_memory(base, static_cast<int64_t>(seeds.size()), a.resume);
    for (const uint64_t s : seeds) {
      RunConfig c = base;
      c.seed = s;
      members.push_back(make_member(c));
    }
    set_compute_threads(base.threads);  // process-wide, so here at the edge
    if (const RuntimeInfo rt = runtime_info();
        rt.blas_kind == "openblas" && !reference_blas_kernels(rt) && !a.quiet) {
      spdlog::warn(
          "OpenBLAS runs its {} kernels, not the {} kernels the committed runs were made with: "
          "the results are as valid but not bit-identical to them (OPENBLAS_CORETYPE={} "
          "reproduces them; docs/performance.md, \"Bit-identity\")",
          rt.blas_core, kReferenceBlasCore, kReferenceBlasCore);
    }
    result = train(members,
                   TrainOptions{.resume = a.resume, .overwrite = a.overwrite, .quiet = a.quiet});
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn train: config error: {}\n", e.what());
    return kExitBadInput;
  } catch (const BadInput& e) {
    fmt::print(stderr, "chdqn train: error: {}\n", e.what());
    return kExitBadInput;
  }
  // Phase 2 happened inside train(): each member's status says how it ended.
  for (const auto& m : result.members) {
    std::string line =
        fmt::format("{}: {}", m.run_dir, m.skipped ? "skipped" : to_string(m.status));
    if (!m.skipped) {
      line += fmt::format(", {} episodes, {} env steps, final score {:.2f}", m.episodes,
                          m.env_steps, m.final_score);
      if (m.final_eval) line += fmt::format(", greedy eval {:.2f}", *m.final_eval);
      if (m.solved_at_episode) line += fmt::format(", solved at episode {}", *m.solved_at_episode);
    }
    if (!m.message.empty()) line += " (" + m.message + ")";
    fmt::print("{}\n", line);
  }
  std::fflush(stdout);
  if (result.failed()) return kExitProblem;
  if (result.interrupted()) return kExitInterrupted;
  // A diverged run stays diverged: skipped as already done, it still exits 1, as it did when it
  // diverged.
  const bool ok = std::all_of(result.members.begin(), result.members.end(),
                              [](const auto& m) { return m.status == RunStatus::kCompleted; });
  return ok ? kExitOk : kExitProblem;
}

}  // namespace

Command add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("train", "Train a DQN / Ch-DQN run (or a population of seeds)");
  auto a = std::make_shared<TrainArgs>();
  cmd->add_option("--config", a->config, "run config YAML (e.g. experiments/configs/cartpole.yaml)")
      ->required();
  cmd->add_option("--set", a->sets, "override a key: --set dqn.learning_rate=5e-4 (repeatable)");
  auto* out = cmd->add_option("--out", a->out_text, "output directory (overrides out_dir)")
                  ->check(non_empty_value());
  auto* seeds =
      cmd->add_option("--seeds", a->seeds_text, "train these seeds as one population: 0,1,2 or 0-9")
          ->check(non_empty_value());
  cmd->add_flag("--resume", a->resume, "continue from the run folder's checkpoint");
  cmd->add_flag("--overwrite", a->overwrite,
                "start over in a run folder that holds a run (its chdqn files are deleted first)");
  cmd->add_flag("--quiet", a->quiet, "no progress output");
  return {cmd, [a, out, seeds]() {
            if (out->count() > 0) a->out = a->out_text;
            if (seeds->count() > 0) a->seeds = a->seeds_text;
            return run_train(*a);
          }};
}

}  // namespace chdqn::cli
