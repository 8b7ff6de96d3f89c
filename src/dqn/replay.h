// ReplayMemory: uniform experience replay (Lin 1992; Mnih et al. 2015), preallocated, for a
// population of K members that step in lockstep (so all hold the same number of transitions).
//
// A transition is (phi(s), a, r, phi(s'), terminated), where phi is the network's fixed feature
// map (the raw state for the MLP): features are computed once per environment step, not once
// per sampled minibatch (Algorithm 1's "use preprocessed features"). `terminated` only - never
// `truncated` - stops bootstrapping. Memory is allocated up front: 2 * K * capacity * F floats
// plus K * capacity * (int64 + float + bool); `bytes()` reports it.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <torch/types.h>

#include "core/rng.h"

namespace chdqn {

// One sampled minibatch for the whole population (preallocated, overwritten by each sample).
struct ReplayBatch {
  torch::Tensor phi;         // [K, B, F] float
  torch::Tensor action;      // [K, B] int64
  torch::Tensor reward;      // [K, B] float (the training reward: shaped if shaping is on)
  torch::Tensor next_phi;    // [K, B, F] float
  torch::Tensor terminated;  // [K, B] bool
};

class ReplayMemory {
 public:
  ReplayMemory(int64_t population, int64_t capacity, int64_t feature_dim, int64_t batch_size);

  // Stores member k's transition at the shared write position; call for every member, then
  // `advance()` once.
  void store(int64_t k, const float* phi, int64_t action, float reward, const float* next_phi,
             bool terminated);
  void advance();

  // Draws batch_size indices per member, uniformly with replacement from [0, size()), each
  // member from its own generator, and gathers them into the batch.
  const ReplayBatch& sample(std::span<Rng> rngs);

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int64_t position() const { return position_; }
  int64_t population() const { return population_; }
  int64_t feature_dim() const { return feature_dim_; }
  int64_t bytes() const;

  // Storage, for checkpoints and tests: [K, capacity, F], [K, capacity], ...
  torch::Tensor& phi() { return phi_; }
  torch::Tensor& next_phi() { return next_phi_; }
  torch::Tensor& action() { return action_; }
  torch::Tensor& reward() { return reward_; }
  torch::Tensor& terminated() { return terminated_; }
  void set_cursor(int64_t size, int64_t position) {
    size_ = size;
    position_ = position;
  }

 private:
  int64_t population_, capacity_, feature_dim_, batch_size_;
  int64_t size_ = 0;
  int64_t position_ = 0;
  torch::Tensor phi_, next_phi_, action_, reward_, terminated_;
  ReplayBatch batch_;
  std::vector<int64_t> rows_;  // sample()'s draws for one member
};

}  // namespace chdqn
