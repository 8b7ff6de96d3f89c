// Population: the DQN algorithm for K members in lockstep, as the run-management room
// (dqn/run.h) sees it. The algorithm itself is Dqn<Env> (dqn/dqn.h), a template over the
// environment; this interface is what lets everything around it - run folders, CSV files,
// evaluation schedules, checkpoints, progress, signals - be ordinary non-template code.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"

namespace chdqn {

class StateIO;

// A training episode of one member that has just ended (the row curve.csv gets).
struct EpisodeEnd {
  double ret = 0;         // environment return (unshaped)
  double shaped_ret = 0;  // training return (with reward shaping)
  int64_t length = 0;
  std::optional<double> mean_loss;  // over the gradient steps of the episode; none before
  std::optional<double> mean_q;     //   learning starts
  double clamp_fraction = 0;        // observation entries the normaliser clamped
};

// Running sums of a member's current training episode (part of its checkpointed state).
struct EpisodeStats {
  double ret = 0;         // environment return
  double shaped_ret = 0;  // training return (with reward shaping)
  int64_t length = 0;
  double loss_sum = 0;
  int64_t loss_count = 0;
  double q_sum = 0;
  int64_t q_count = 0;
  int64_t clamped = 0;  // observation entries the normaliser clamped
  int64_t entries = 0;  // observation entries seen

  void add_update(double loss, double mean_q) {
    loss_sum += loss;
    ++loss_count;
    q_sum += mean_q;
    ++q_count;
  }
  void add_clamps(int64_t n_clamped, int64_t n_entries) {
    clamped += n_clamped;
    entries += n_entries;
  }
  EpisodeEnd end() const {
    return {.ret = ret,
            .shaped_ret = shaped_ret,
            .length = length,
            .mean_loss = loss_count > 0 ? std::optional(loss_sum / loss_count) : std::nullopt,
            .mean_q = q_count > 0 ? std::optional(q_sum / q_count) : std::nullopt,
            .clamp_fraction = entries > 0 ? static_cast<double>(clamped) / entries : 0.0};
  }
};

// What the algorithm reports while it steps. Called in member order within a step.
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  // Member k's loss or Q-value became non-finite; it has been stopped.
  virtual void diverged(int64_t k, const std::string& why) = 0;
  // Member k's episode ended; return false to stop the member there (no reset).
  virtual bool episode_ended(int64_t k, const EpisodeEnd& episode) = 0;
};

// Sizes of the networks and memories, for summary.json and the memory estimate.
struct PopulationFacts {
  int64_t parameters_per_member = 0;
  int64_t feature_dim = 0;
  int64_t replay_bytes_per_member = 0;
};

class Population {
 public:
  virtual ~Population() = default;
  virtual int64_t size() const = 0;  // K
  virtual int64_t global_step() const = 0;
  virtual int64_t gradient_updates() const = 0;
  virtual double epsilon() const = 0;  // at the current step
  virtual bool active(int64_t k) const = 0;
  virtual void stop(int64_t k) = 0;  // member k takes no further steps
  virtual PopulationFacts facts() const = 0;

  // These members start their first episode (the others were restored from checkpoints).
  virtual void start(const std::vector<int64_t>& fresh) = 0;
  // One lockstep iteration of Algorithm 1 for the active members.
  virtual void step(StepObserver& observer) = 0;

  // Greedy (epsilon = 0) returns of `episodes` evaluation episodes of each of the members
  // `which`, on environments of their own; member which[i]'s resets come from *rngs[i].
  virtual std::vector<std::vector<double>> evaluate(const std::vector<int64_t>& which, int episodes,
                                                    std::vector<Rng*> rngs) = 0;
  // Member k's policy as a standalone (K = 1) QNetwork, torch::save-d to `file`.
  virtual void save_model(int64_t k, const std::filesystem::path& file) = 0;
  // Member k's resumable state (dqn/checkpoint.h); global_step is restored with it.
  virtual void visit_state(int64_t k, StateIO& io) = 0;
};

}  // namespace chdqn
