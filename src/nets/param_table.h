// The paper's Table 2 (trainable parameters per environment and model) beside the counts of
// the networks this project builds with the paper's stated architecture (Section 4.2: two
// hidden ReLU layers of 64 for CartPole/MountainCar, 128 for Acrobot; Ch-DQN N in {4, 6, 8}).
// docs/networks.md explains why the MountainCar and Acrobot rows differ.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace chdqn {

struct ParamRow {
  std::string env_id;
  std::string model;             // "mlp", "cheb4", ...
  std::string architecture;      // e.g. "20-64-64-2" (feature dim - hidden - actions)
  int64_t ours = 0;              // sum of numel over the built module's parameters
  std::optional<int64_t> paper;  // Table 2 of the paper
  bool differs() const { return paper && *paper != ours; }
};

std::vector<ParamRow> paper_parameter_table();

// The hidden sizes the paper states for an environment.
std::vector<int64_t> paper_hidden_sizes(const std::string& env_id);

}  // namespace chdqn
