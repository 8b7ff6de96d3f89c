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

namespace chdqn {

struct SweepRun {
  RunConfig config;     // resolved, with its seed
  std::string run_dir;  // <out>/<name>/<env>/<model>[/<grid>]/seed<k>
  std::string status;   // completed | diverged | failed | interrupted | partial | pending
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
  // done: every run completed or diverged (nothing left to run); partial: some progress;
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
  std::optional<int> seeds;         // --seeds K: seeds 0..K-1
  std::vector<std::string> envs;    // --envs: only these env labels
  std::vector<std::string> models;  // --models: only these model labels
  bool quick = false;               // apply the quick preset; results under <name>-quick
  int pack = 0;                     // seeds per job (0: all seeds of a cell in one job)
};

// Reads and expands a sweep file. Throws ConfigError naming the file, line and key.
SweepPlan expand_sweep(const std::string& path, const SweepOptions& options);

// Writes each job's config to job.config_path (atomically), creating folders.
void write_job_configs(const SweepPlan& plan);

}  // namespace chdqn
