// Benchmarks behind `chdqn bench` (no timing thresholds here: the numbers are reported, and
// compared in docs/performance.md, never asserted in tests).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dqn/config.h"
#include "dqn/train.h"

namespace chdqn {

struct BenchOptions {
  bool envs = true;         // env steps/s per env, random actions
  bool updates = true;      // us per gradient update, per env x model (population 1)
  bool end_to_end = true;   // training SPS (train_every = 1), CartPole mlp and cheb4
  bool population = true;   // agent-updates/s for several population sizes, CartPole cheb4
  bool levers = true;       // the optimisation levers alone: Adam (per tensor vs flat), features
                            //   (per minibatch vs once per env step)
  bool network = true;      // the network's implementations (reference vs fast), paired:
                            //   head forward + backward, update, acting step and their pieces
  bool network_e2e = true;  // the same end to end: Trainer::run and the fast-path loop, SPS
  int network_repeats = 3;  // interleaved end-to-end runs per implementation (median)
  std::vector<std::string> network_models = {"mlp", "cheb4"};  // CartPole models of --network*
  int64_t env_steps = 2000000;
  int update_reps = 1000;
  int64_t e2e_steps = 20000;
  std::vector<int> populations = {1, 4, 8, 16, 32};
  std::string scratch_dir = "/tmp";  // where throwaway run folders go
};

struct BenchResult;
using BenchReport = std::function<void(const BenchResult&)>;

struct BenchResult {
  std::string metric;  // env_steps_per_s | update_us | train_sps | agent_updates_per_s |
                       // adam_us | features_us | head_fwd_bwd_us | act_us | loop_sps |
                       // fused_mlp_sum_vec_size
  std::string env;
  std::string model;
  int64_t population = 1;
  double value = 0;
};

// Runs the selected benchmarks; calls `report` after each measurement.
void run_benchmarks(const BenchOptions& options,
                    const std::function<void(const BenchResult&)>& report);

// Shared by the benchmark files: the run config they train with (scratch run folders under
// `dir`, no evaluation or checkpoints, lr 2.5e-4, epsilon over 10k steps) and K members of it
// (seeds 0..K-1).
RunConfig bench_config(const std::string& env, const std::string& model,
                       const std::filesystem::path& dir);
std::vector<MemberSpec> members_of(const RunConfig& c, int population);

// The network's implementations, reference vs fast, one lever at a time (bench_network.cpp).
void network_benchmarks(const BenchOptions& options, const std::filesystem::path& dir,
                        const BenchReport& report);

}  // namespace chdqn
