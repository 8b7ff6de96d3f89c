// train(): the entry point of a training run, free of LibTorch and YAML so the command line
// and tests can call it cheaply. It dispatches on the config's env id to Trainer<Env>
// (trainer.h) and runs one population: K members that share a config except their seed (and
// run folder), trained in lockstep, each with its own environment, replay memory, exploration
// and RNG streams, and each writing its own run folder. K = 1 is an ordinary run.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dqn/config.h"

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
  std::string label;       // shown in progress lines (default: the first run's name)
};

enum class RunStatus { kCompleted, kDiverged, kFailed, kInterrupted, kSkipped };
std::string to_string(RunStatus status);

struct MemberResult {
  std::string run_dir;
  RunStatus status = RunStatus::kCompleted;
  std::string message;  // why it diverged / failed / was skipped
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
  bool all_completed() const;  // completed or skipped (already complete)
};

// Trains the population. Throws ConfigError for members that cannot form one population, and
// std::runtime_error for run folders that exist (without resume/overwrite) or checkpoints
// that do not match; nothing is written before those checks pass.
TrainResult train(const std::vector<MemberSpec>& members, const TrainOptions& options);

// The hidden width of an MLP (all hidden layers equally wide, as many layers as
// network.hidden) whose parameter count is closest to the Ch-DQN of `degree` with the
// config's hidden sizes: the capacity-matched baseline (mlp_wide).
int matched_mlp_width(const RunConfig& config, int degree);

// Trainable parameters per member of the network a config builds.
int64_t count_network_parameters(const RunConfig& config);

}  // namespace chdqn
