// Trainer<Env>: DQN as in Algorithm 1 of Yazdannik et al. (Mnih et al. 2015's DQN with
// experience replay and a target network), for a population of K members in lockstep.
//
// One iteration of `run()` is one environment step of every member, read top to bottom:
//
//   epsilon-greedy action from the policy net      (exploration RNG of the member)
//   env step -> r, s', terminated, truncated        (reward shaping applied to the stored r)
//   store (phi(s), a, r, phi(s'), terminated)       (replay memory; phi computed once here)
//   every train_every steps after learning_starts:
//     sample a minibatch per member                 (replay RNG of the member)
//     y = r                          if terminated  (truncation is NOT termination: it bootstraps)
//       = r + gamma max_a' Q(s', a'; theta-)  else
//     one Adam step on mean (y - Q(s, a; theta))^2  (or Huber)
//   every C env steps: theta- <- theta
//   at episode end: log the row, maybe evaluate greedily, maybe checkpoint, reset the env
//
// Members never mix: each has its own environment, replay memory, RNG streams and network
// slice, so a member's curve does not depend on the population it ran in (test_dqn.cpp).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/files.h"
#include "core/rng.h"
#include "core/runtime.h"
#include "core/signals.h"
#include "dqn/checkpoint.h"
#include "dqn/config.h"
#include "dqn/flat_adam.h"
#include "dqn/progress.h"
#include "dqn/replay.h"
#include "dqn/run_files.h"
#include "dqn/train.h"
#include "envs/env.h"
#include "envs/registry.h"
#include "nets/flat_parameters.h"
#include "nets/q_network.h"

namespace chdqn {

// The Q-network options a run config describes (population K).
QNetworkOptions network_options(const RunConfig& config, const EnvSpec& spec, int64_t population);

// Length of the feature vector phi(s) a config's network computes.
int64_t feature_dim(const RunConfig& config, int64_t obs_dim);

template <Environment Env>
class Trainer {
 public:
  static constexpr int kObsDim = std::tuple_size_v<typename Env::Obs>;
  static constexpr int kActions = Env::kSpec.num_actions;

  // resume_step: the env step of the members' checkpoints to continue from (-1: fresh start).
  Trainer(const std::vector<MemberSpec>& members, const TrainOptions& options,
          int64_t resume_step = -1);
  TrainResult run();

  // For tests: the pieces Algorithm 1 is made of.
  ReplayMemory& replay() { return replay_; }
  QNetwork& policy() { return policy_; }
  QNetwork& target() { return target_; }
  // The TD targets of a batch: r where terminated, else r + gamma * max_a' Q_target(s', a').
  torch::Tensor td_targets(const ReplayBatch& batch);
  int64_t global_step() const { return global_step_; }
  // One lockstep iteration (act, step, store, train, target update, episode ends).
  void iterate();
  bool any_active() const;
  // One gradient step of every member: sample, targets, loss, backward, Adam (what
  // `chdqn bench` times; the replay memory must not be empty).
  void train_step();

 private:
  struct Member {
    MemberSpec spec;
    std::filesystem::path dir;
    Env env;
    Env eval_env;
    Rng reset_rng;
    Rng explore_rng;
    Rng eval_rng;
    typename Env::Obs obs{};
    std::vector<float> phi;       // features of obs
    std::vector<float> phi_next;  // features of the observation after the current step
    double height = 0;
    EpisodeAccumulator episode;
    MemberHistory history;
    std::optional<CsvFile> curve;
    std::optional<CsvFile> eval;
    bool active = true;
    RunStatus status = RunStatus::kCompleted;
    std::string message;
    int64_t diverged_at_step = -1;
    int64_t env_steps = 0;         // env steps when it finished (members finish apart)
    int64_t gradient_updates = 0;  // gradient steps when it finished
    int64_t episodes() const { return static_cast<int64_t>(history.returns.size()); }
  };

  const RunConfig& config() const { return members_.front().spec.config; }
  double epsilon(int64_t step) const;
  // Features of the members' `obs` into their `phi_next` (clamp counts into their episode).
  void compute_features(const std::vector<int64_t>& which);
  // phi <- phi_next for these members, also in phi_batch_ (what act() reads).
  void adopt_features(const std::vector<int64_t>& which);
  void act(std::vector<int64_t>& actions);
  void end_episode(Member& m);
  void evaluate(Member& m, int64_t k);
  void finish_member(Member& m, RunStatus status, const std::string& message);
  void write_summary(const Member& m, int64_t k) const;
  void save_model(int64_t k, const std::filesystem::path& file);
  void checkpoint_all();
  void restore(int64_t k, const MemberCheckpoint& c);
  double wall_now() const;
  double shaping(double height_before, double height_after, bool terminated) const;
  ProgressSnapshot snapshot() const;

  std::vector<Member> members_;
  TrainOptions options_;
  int64_t k_;  // population size
  QNetwork policy_{nullptr};
  QNetwork target_{nullptr};
  std::optional<FlatParameters> policy_flat_;
  std::optional<FlatParameters> target_flat_;
  std::optional<FlatAdam> adam_;
  ReplayMemory replay_;
  std::vector<Rng> replay_rngs_;
  torch::Tensor obs_batch_;  // [K, 1, D]
  torch::Tensor phi_batch_;  // [K, 1, F] features of the current observations
  int64_t global_step_ = 0;
  int64_t start_step_ = 0;
  int64_t gradient_updates_ = 0;
  std::vector<float> step_loss_;  // [K] of the last gradient step
  std::vector<float> step_q_;
  std::chrono::steady_clock::time_point start_;
  Progress progress_;
  bool checkpoint_due_ = false;
};

// Compiled once in train.cpp; other translation units only need this header.
extern template class Trainer<CartPole>;
extern template class Trainer<MountainCar>;
extern template class Trainer<Acrobot>;

}  // namespace chdqn
