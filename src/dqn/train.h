// train(): the entry point of a training run, free of LibTorch and YAML so the command line
// and tests can call it cheaply. It runs populations: K members that share a config except
// their seed (and run folder), trained in lockstep, each with its own environment, replay
// memory, exploration and RNG streams, each writing its own run folder. K = 1 is an ordinary
// run.
//
// Phases, which decide the exit code (docs/architecture.md):
//   1. check  - everything that can be checked before the first write: the members form a
//               population, each run folder is locked (a second writer is refused), the folder
//               state fits the options (--resume / --overwrite), checkpoints are intact (a bad
//               latest one falls back to the previous one) and fit the config and budget, and
//               the memory the populations need is available. Any problem: BadInput / ConfigError
//               (exit 2), nothing written.
//   2. run    - from the first write on, a problem ends the affected members as `failed`
//               (exit 1) and a signal as `interrupted` (exit 3); train() does not throw.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dqn/config.h"
#include "dqn/run_status.h"

namespace chdqn {

// One member of a population: its config and the YAML texts the config layer made from it.
struct MemberSpec {
  RunConfig config;
  std::string resolved_yaml;  // written as <run>/config.yaml (every key, defaults filled in)
  std::string fingerprint;    // what a checkpoint must match to be resumed (no budget, paths)
};

struct TrainOptions {
  bool resume = false;     // continue from checkpoints (start fresh where there is none)
  bool overwrite = false;  // start over in a run folder that already has files
  bool quiet = false;      // no progress output
};

// Phase 1 found a problem with the input (a run folder, a checkpoint, the memory needed).
class BadInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MemberResult {
  std::string run_dir;
  RunStatus status = RunStatus::kPending;
  bool skipped = false;  // --resume found it done already
  std::string message;   // why it diverged / failed / was skipped
  int64_t episodes = 0;
  int64_t env_steps = 0;
  double final_score = 0;  // mean return of the last score_window episodes
  std::optional<double> final_eval;
  std::optional<int64_t> solved_at_episode;
};

struct TrainResult {
  std::vector<MemberResult> members;
  double wall_s = 0;
  bool interrupted() const;
  bool failed() const;
  bool all_completed() const;  // completed (or skipped because already completed)
};

// Trains the members. Throws ConfigError or BadInput from phase 1 (nothing written).
TrainResult train(const std::vector<MemberSpec>& members, const TrainOptions& options);

}  // namespace chdqn
