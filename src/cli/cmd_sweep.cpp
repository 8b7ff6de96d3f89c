// chdqn sweep plan SWEEP.yaml [--out DIR] [--seeds K] [--envs a,b] [--models a,b] [--quick]
//                             [--pack N] [--write] [--format tsv|text]
//
// Expands a sweep into jobs (one population of seeds per env x model x grid point) and prints
// them; with --write also writes each job's resolved config. experiments/run_sweep.sh runs
// the jobs; this command only plans. TSV: a line "# sweep NAME ROOT", a header, then one job
// per line with the columns
//   job  status  env  model  seeds  est_steps  config  run_dirs  budget_episodes
// status: done (every run completed or diverged), partial (some progress), pending.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.h"
#include "config/sweep.h"
#include "core/errors.h"

namespace chdqn::cli {
namespace {

struct SweepArgs {
  std::string file;
  SweepOptions options;
  std::string envs;
  std::string models;
  int seeds = 0;
  bool write = false;
  std::string format = "tsv";
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (const char c : s + ",") {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  return out;
}

int run_plan(SweepArgs a) {
  SweepPlan plan;
  try {
    a.options.envs = split(a.envs);
    a.options.models = split(a.models);
    if (a.seeds > 0) a.options.seeds = a.seeds;
    plan = expand_sweep(a.file, a.options);
    if (a.write) write_job_configs(plan);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn sweep: config error: {}\n", e.what());
    return kExitBadInput;
  }
  if (a.format == "tsv") {
    fmt::print("# sweep {} {}\n", plan.name, plan.root);
    fmt::print("job\tstatus\tenv\tmodel\tseeds\test_steps\tconfig\trun_dirs\tbudget_episodes\n");
  } else {
    fmt::print("sweep {}: {} jobs -> {}\n", plan.name, plan.jobs.size(), plan.root);
  }
  for (const auto& job : plan.jobs) {
    std::vector<uint64_t> seeds;
    std::vector<std::string> dirs;
    for (const auto& r : job.runs) {
      seeds.push_back(r.config.seed);
      dirs.push_back(r.run_dir);
    }
    if (a.format == "tsv") {
      fmt::print("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", job.id, job.status(), job.env, job.model,
                 fmt::join(seeds, ","), job.est_steps, job.config_path, fmt::join(dirs, ","),
                 job.budget_episodes);
    } else {
      fmt::print("  {:<32} {:<8} seeds {:<12} <= {} steps/run\n", job.id, job.status(),
                 fmt::format("{}", fmt::join(seeds, ",")), job.est_steps);
    }
  }
  return kExitOk;
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sweep", "Plan a sweep (experiments/run_sweep.sh runs it)");
  cmd->require_subcommand(1);
  auto* plan = cmd->add_subcommand("plan", "Expand a sweep file into jobs");
  auto a = std::make_shared<SweepArgs>();
  plan->add_option("sweep", a->file, "sweep YAML (experiments/sweeps/*.yaml)")->required();
  plan->add_option("--out", a->options.out, "results root (default: results)");
  plan->add_option("--seeds", a->seeds, "use seeds 0..K-1 instead of the file's");
  plan->add_option("--envs", a->envs, "only these env labels (comma-separated)");
  plan->add_option("--models", a->models, "only these model labels (comma-separated)");
  plan->add_flag("--quick", a->options.quick, "apply the sweep's quick preset (<name>-quick)");
  plan->add_option("--pack", a->options.pack, "seeds per job (default: all seeds of a cell)");
  plan->add_flag("--write", a->write, "write each job's resolved config (job.yaml)");
  plan->add_option("--format", a->format, "tsv (default) or text")
      ->check(CLI::IsMember({"tsv", "text"}));
  return {cmd, [a]() { return run_plan(*a); }};
}

}  // namespace chdqn::cli
