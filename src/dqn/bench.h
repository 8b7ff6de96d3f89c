// Benchmarks behind `chdqn bench` (no timing thresholds here: the numbers are reported, and
// compared in docs/performance.md, never asserted in tests).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace chdqn {

struct BenchOptions {
  bool envs = true;        // env steps/s per env, random actions
  bool updates = true;     // us per gradient update, per env x model (population 1)
  bool end_to_end = true;  // training SPS (train_every = 1), CartPole mlp and cheb4
  bool population = true;  // agent-updates/s for several population sizes, CartPole cheb4
  bool levers = true;      // the optimisation levers alone: Adam (per tensor vs flat), features
                           //   (per minibatch vs once per env step)
  int64_t env_steps = 2000000;
  int update_reps = 1000;
  int64_t e2e_steps = 20000;
  std::vector<int> populations = {1, 4, 8, 16, 32};
  std::string scratch_dir = "/tmp";  // where throwaway run folders go
};

struct BenchResult {
  std::string metric;  // env_steps_per_s | update_us | train_sps | agent_updates_per_s |
                       // adam_us | features_us
  std::string env;
  std::string model;
  int64_t population = 1;
  double value = 0;
};

// Runs the selected benchmarks; calls `report` after each measurement.
void run_benchmarks(const BenchOptions& options,
                    const std::function<void(const BenchResult&)>& report);

}  // namespace chdqn
