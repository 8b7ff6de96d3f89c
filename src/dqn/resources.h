// What a run needs, computed from its config alone (no LibTorch, nothing allocated): the feature
// and parameter counts of its network, and the memory a population of it takes - checked
// against the machine before anything is allocated (`chdqn train`: exit 2 with the estimate),
// and used by the sweep planner to size populations.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "dqn/config.h"

namespace chdqn {

// The arguments of the config's basis (nets/basis.h): sizes, degree, its keys' values, for a
// state of obs_dim dimensions (default: the config's env's).
BasisArgs network_basis_args(const RunConfig& config, int64_t obs_dim);
BasisArgs network_basis_args(const RunConfig& config);

// Length of phi, the basis' output (the MLP's input width; a first-hidden-layer basis: that
// layer's width).
int64_t feature_dim(const RunConfig& config, int64_t obs_dim);

// Length of what the replay memory stores per state: phi for a fixed basis, the normalised
// state z (obs_dim values) for a learned one.
int64_t stored_feature_dim(const RunConfig& config, int64_t obs_dim);

// Discrete actions of the config's environment (Pendulum: its torque levels).
int64_t num_actions(const RunConfig& config);

// The hidden sizes the network is built with (network.match_chebyshev_parameters widens them).
std::vector<int64_t> hidden_sizes(const RunConfig& config);

// Trainable parameters per member of the network a config builds.
int64_t network_parameters(const RunConfig& config);

// The hidden width of an MLP (all hidden layers equally wide, as many layers as
// network.hidden) whose parameter count is closest to the Ch-DQN of `degree` with the
// config's hidden sizes: the capacity-matched baseline (mlp_wide).
int matched_mlp_width(const RunConfig& config, int degree);

struct MemoryEstimate {
  int64_t replay_per_member = 0;     // the preallocated replay memory
  int64_t networks_per_member = 0;   // policy, target, gradients, Adam moments, activations
  int64_t checkpoint_transient = 0;  // a member's state copied and serialised while saving
  int64_t process = 0;               // LibTorch and the program itself
  // Saturating (an absurd config gives INT64_MAX, never a wrapped, small number).
  int64_t per_member() const;
  int64_t total(int64_t population) const;
};
MemoryEstimate estimate_memory(const RunConfig& config);

// Throws BadInput (dqn/train.h) with the estimate and its parts if `population` runs of the
// config (resuming: reading their checkpoints too) need more memory than is available.
void check_memory(const RunConfig& config, int64_t population, bool resume);

// Memory this process may still use: the smaller of /proc/meminfo's MemAvailable and the
// cgroup's limit minus its usage; `source` says which. nullopt if neither can be read.
std::optional<int64_t> available_memory(std::string* source = nullptr);

// "1.4 GB", "812 MB", "96 KB".
std::string format_bytes(int64_t bytes);

}  // namespace chdqn
