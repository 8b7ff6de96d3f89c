// chdqn sweep plan SWEEP.yaml [--out DIR] [--seeds K|LIST] [--envs a,b] [--models a,b] [--quick]
//                             [--pack N] [--mem-per-job SIZE | --slots N] [--write]
//                             [--format tsv|text]
// chdqn sweep status PLAN.tsv [--update]
// chdqn sweep eta PLAN.tsv [--slots N] [--seconds]
//
// `plan` expands a sweep into jobs (one population of seeds per env x model x grid point,
// split to fit the memory a job may use and --pack), longest first, and prints them; with
// --write also writes each job's resolved config. It writes nothing else: the runner saves
// its output as plan.tsv. TSV: a line "# sweep NAME ROOT", a header, then one job per line
// with the columns (read them by name)
//   job           <env>/<model>[/<grid point>][#<part>]
//   status        done (every run completed or diverged) | partial | pending
//   env, model    labels
//   seeds         the population's seeds, comma separated
//   est_steps     upper bound of env steps per run
//   config        the job's resolved config (job.yaml)
//   run_dirs      the runs' folders, comma separated, in seed order
//   run_statuses  their statuses (dqn/run_status.h), in the same order
//   budget_episodes  the episode budget (0: a step budget only)
//   est_memory    bytes the population needs (dqn/resources.h)
//   est_seconds   rough population wall time on one core (ordering; the first ETA)
// `status` recomputes the status columns of a plan from its run folders (--update: in place).
// `eta` prints the remaining wall time of a plan's unfinished jobs with N in parallel.
// Those two need no LibTorch: cli/sweep_follow.h (also built into chdqn-follow).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.h"
#include "cli/sweep_follow.h"
#include "config/sweep.h"
#include "config/sweep_progress.h"
#include "core/errors.h"
#include "dqn/resources.h"

namespace chdqn::cli {
namespace {

struct SweepArgs {
  std::string file;
  SweepOptions options;
  std::string envs;
  std::string models;
  std::string seeds;
  std::string mem_per_job;
  int slots = 0;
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

// "4G", "4000M" (Slurm's units: K, M, G, T; a plain number is MB, as in sbatch --mem), "123B".
int64_t parse_size(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const std::string unit = text.substr(used);
  const double scale = unit.empty() || unit == "M" || unit == "MB" ? 1024.0 * 1024
                       : unit == "G" || unit == "GB"               ? 1024.0 * 1024 * 1024
                       : unit == "T" || unit == "TB"               ? 1024.0 * 1024 * 1024 * 1024
                       : unit == "K" || unit == "KB"               ? 1024.0
                       : unit == "B"                               ? 1.0
                                                                   : -1.0;
  if (used == 0 || scale < 0 || !(v > 0)) {
    throw ConfigError("--mem-per-job",
                      fmt::format("'{}' is not a size like 4G, 4000M or 512 (MB)", text));
  }
  return static_cast<int64_t>(v * scale);
}

int run_plan(SweepArgs a) {
  SweepPlan plan;
  try {
    a.options.envs = split(a.envs);
    a.options.models = split(a.models);
    if (!a.seeds.empty()) a.options.seeds = parse_seeds(a.seeds, "--seeds", true);
    if (!a.mem_per_job.empty()) {
      a.options.memory_per_job = parse_size(a.mem_per_job);
    } else if (a.slots > 0) {  // this machine's memory, shared by `slots` jobs at a time
      if (const auto avail = available_memory()) a.options.memory_per_job = *avail / a.slots;
    }
    plan = expand_sweep(a.file, a.options);
    if (a.write) write_job_configs(plan);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn sweep: config error: {}\n", e.what());
    return kExitBadInput;
  }
  if (a.format == "tsv") {
    PlanTable t{.name = plan.name, .root = plan.root, .header = plan_columns()};
    for (const auto& job : plan.jobs) {
      std::vector<uint64_t> seeds;
      std::vector<std::string> dirs, statuses;
      for (const auto& r : job.runs) {
        seeds.push_back(r.config.seed);
        dirs.push_back(r.run_dir);
        statuses.push_back(to_string(r.status));
      }
      t.rows.push_back(
          {job.id, job.status(), job.env, job.model, fmt::format("{}", fmt::join(seeds, ",")),
           std::to_string(job.est_steps), job.config_path, fmt::format("{}", fmt::join(dirs, ",")),
           fmt::format("{}", fmt::join(statuses, ",")), std::to_string(job.budget_episodes),
           std::to_string(job.est_memory), fmt::format("{:.1f}", job.est_seconds)});
    }
    fmt::print("{}", format_plan(t));
  } else {
    fmt::print("sweep {}: {} jobs -> {}\n", plan.name, plan.jobs.size(), plan.root);
    for (const auto& job : plan.jobs) {
      std::vector<uint64_t> seeds;
      for (const auto& r : job.runs) seeds.push_back(r.config.seed);
      fmt::print("  {:<32} {:<8} seeds {:<12} <= {} steps/run, ~{}, {}\n", job.id, job.status(),
                 abbreviate_seeds(seeds), job.est_steps, format_bytes(job.est_memory),
                 format_eta(job.est_seconds).substr(1));
    }
  }
  return kExitOk;
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("sweep", "Plan and follow sweeps (experiments/run_sweep.sh runs them)");
  cmd->require_subcommand(1);
  auto a = std::make_shared<SweepArgs>();
  auto* plan = cmd->add_subcommand("plan", "Expand a sweep file into jobs");
  plan->add_option("sweep", a->file, "sweep YAML (experiments/sweeps/*.yaml)")->required();
  plan->add_option("--out", a->options.out, "results root (default: results)")
      ->check(non_empty_value());
  plan->add_option("--seeds", a->seeds,
                   "instead of the file's seeds: a count K (0..K-1) or a list (0-29)")
      ->check(non_empty_value());
  plan->add_option("--envs", a->envs, "only these env labels (comma-separated)");
  plan->add_option("--models", a->models, "only these model labels (comma-separated)");
  plan->add_flag("--quick", a->options.quick, "apply the sweep's quick preset (<name>-quick)");
  plan->add_option("--pack", a->options.pack, "at most N seeds per job (default: all of a cell's)")
      ->check(integer_in(1, 100000));
  plan->add_option("--mem-per-job", a->mem_per_job,
                   "memory a job may use (4G, 4000M): populations are split to fit");
  plan->add_option("--slots", a->slots,
                   "jobs that run at once on this machine: each may use 1/N of its memory")
      ->check(integer_in(1, 4096));
  plan->add_flag("--write", a->write, "write each job's resolved config (job.yaml)");
  plan->add_option("--format", a->format, "tsv (default) or text")
      ->check(CLI::IsMember({"tsv", "text"}));
  const SweepFollowCommands follow = add_sweep_follow_commands(*cmd);  // status, eta
  return {cmd, [a, plan, follow]() { return plan->parsed() ? run_plan(*a) : follow.run(); }};
}

}  // namespace chdqn::cli
