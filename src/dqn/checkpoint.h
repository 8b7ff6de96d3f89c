// A member's checkpoint: everything needed to continue its run exactly where it stopped -
// policy and target weights, Adam state, replay memory, every RNG state, the environment's
// state, the current episode's accumulators, the episode history, and how many bytes of
// curve.csv / eval.csv belong to it (so rows written after it are cut on resume).
//
// One file per member (<run>/checkpoint.pt, a LibTorch archive). The previous checkpoint is
// kept as checkpoint.prev.pt until the next one is complete, so a population whose members
// were not all saved before a SIGKILL can still resume from the step they all share.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <torch/types.h>

#include "core/rng.h"

namespace chdqn {

// Running statistics of the current (unfinished) episode.
struct EpisodeAccumulator {
  double ret = 0;         // environment return
  double shaped_ret = 0;  // training return (with reward shaping)
  int64_t length = 0;
  double loss_sum = 0;
  int64_t loss_count = 0;
  double q_sum = 0;
  int64_t q_count = 0;
  int64_t clamped = 0;  // observation entries the normaliser clamped
  int64_t entries = 0;  // observation entries seen
};

// Per-member history and counters (also what summary.json is made from).
struct MemberHistory {
  std::vector<double> returns;  // environment return of every finished episode
  double best_avg = -1e300;     // best mean over solve.window consecutive episodes
  std::optional<int64_t> solved_at_episode;
  std::optional<double> last_eval;
  int64_t last_eval_episode = -1;  // training episodes done when last_eval ran
  double wall_s = 0;               // training wall time before this session
};

struct MemberCheckpoint {
  std::string fingerprint;  // resolved config without budget and paths
  int64_t global_step = 0;  // env steps taken (shared by the population)
  int64_t gradient_updates = 0;
  int64_t adam_steps = 0;
  torch::Tensor policy, target, adam_m, adam_v;  // [P]
  int64_t replay_size = 0, replay_position = 0;
  torch::Tensor replay_phi, replay_next_phi, replay_action, replay_reward, replay_terminated;
  std::array<Rng::State, 4> rng{};  // env reset, exploration, replay, eval
  std::vector<double> env_state;
  int64_t env_elapsed = 0;
  std::vector<float> obs;  // current observation
  std::vector<float> phi;  // its features
  double height = 0;       // env height at the current state (reward shaping)
  EpisodeAccumulator episode;
  MemberHistory history;
  int64_t curve_bytes = 0, eval_bytes = 0;
};

// Atomic: writes checkpoint.pt.tmp, fsyncs, rotates checkpoint.pt -> checkpoint.prev.pt,
// renames the new one into place.
void save_checkpoint(const std::filesystem::path& run_dir, const MemberCheckpoint& c);

// The checkpoint files of a run folder, newest first (checkpoint.pt, checkpoint.prev.pt).
std::vector<std::filesystem::path> checkpoint_files(const std::filesystem::path& run_dir);

// Reads a checkpoint; throws std::runtime_error naming the file if it is corrupt.
MemberCheckpoint load_checkpoint(const std::filesystem::path& file);

// Reads only the step and fingerprint of a checkpoint (throws like load_checkpoint).
struct CheckpointInfo {
  int64_t global_step = 0;
  std::string fingerprint;
};
CheckpointInfo checkpoint_info(const std::filesystem::path& file);

}  // namespace chdqn
