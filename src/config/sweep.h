// Sweeps: a plain YAML file naming a base config per environment, the models to compare (each
// a set of key.path overrides), the seeds, and optional extra grid axes. `expand_sweep` turns
// it into jobs - one population per (env, model, grid point), packing its seeds - each with a
// fully resolved config, so the scheduler (experiments/run_sweep.sh, local or Slurm) only runs
// `chdqn train --config <job config> --seeds <list> --resume`.
//
//   name: paper                       # results go to <out>/<name>/
//   envs: {cartpole: experiments/configs/cartpole.yaml, ...}
//   models: {mlp: {}, cheb4: {network.basis: chebyshev, network.degree: 4}, ...}
//   seeds: [0, 1, 2]                  # or a count, 3 = [0, 1, 2]
//   overrides: {key.path: value}      # every run
//   env_overrides: {acrobot: {key.path: value}}
//   grid: {key.path: [v1, v2]}        # crossed with models; adds "key=value" to folder names
//   skip: [acrobot/fourier_coupled]   # env/model cells not run
//   quick: {key.path: value}          # applied with --quick (smoke preset)
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dqn/config.h"
#include "dqn/run_status.h"

namespace chdqn {

struct SweepRun {
  RunConfig config;                        // resolved, with its seed
  std::string run_dir;                     // <out>/<name>/<env>/<model>[/<grid>]/seed<k>
  RunStatus status = RunStatus::kPending;  // read_run_status (dqn/run_status.h)
};

struct SweepJob {
  std::string id;       // <env>/<model>[/<grid>]
  std::string env;      // env label
  std::string model;    // model label
  std::string variant;  // grid point ("" without grid axes)
  std::vector<SweepRun> runs;
  std::string config_path;      // where write_job_configs puts its config
  int64_t est_steps = 0;        // upper bound of env steps per run (for ETA and load balancing)
  int64_t budget_episodes = 0;  // the runs' episode budget (0: a step budget only)
  int64_t est_memory = 0;       // bytes the population needs (dqn/resources.h)
  double est_seconds = 0;       // rough wall time of the population on one core, from a cost
                                //   model (ordering and the first ETA; measured paces replace it)
  // done: every run done (completed or diverged, nothing left to run); partial: some progress;
  // pending: nothing started.
  std::string status() const;
};

struct SweepPlan {
  std::string name;
  std::string root;  // <out>/<name>
  std::vector<SweepJob> jobs;
};

struct SweepOptions {
  std::string out = "results";
  std::optional<std::vector<uint64_t>> seeds;  // --seeds: instead of the file's seeds
  std::vector<std::string> envs;               // --envs: only these env labels
  std::vector<std::string> models;             // --models: only these model labels
  bool quick = false;                          // apply the quick preset; results under <name>-quick
  int pack = 0;  // at most this many seeds per job (0: all seeds of a cell)
  std::optional<int64_t> memory_per_job;  // bytes a job may use: populations are split to fit
};

// Reads and expands a sweep file into jobs, longest first (by est_seconds). Throws ConfigError
// naming the file, line and key.
SweepPlan expand_sweep(const std::string& path, const SweepOptions& options);

// --seeds as the sweep runner and `chdqn train` take it: a count K (seeds 0..K-1, with
// `count_allowed`) or a list "0,1,2" / "0-9" / "0-4,10" (at most 100,000 seeds). Throws
// ConfigError naming `key` and the text for anything else (0, -3, "a", an empty list).
std::vector<uint64_t> parse_seeds(const std::string& text, const std::string& key,
                                  bool count_allowed);

// "0-9,12,20-29": seeds with consecutive runs abbreviated.
std::string abbreviate_seeds(const std::vector<uint64_t>& seeds);

// The rough population wall time on one core (seconds): est_steps env steps at
// t(K) = 100 us + 63 us x K x parameters / 5,634, the per-step cost measured for CartPole
// Ch-DQN N=4 populations (docs/performance.md), scaled by the network's size.
double estimate_population_seconds(int64_t est_steps, int64_t members, int64_t parameters);

// Writes each job's config to job.config_path (atomically), creating folders.
void write_job_configs(const SweepPlan& plan);

}  // namespace chdqn
