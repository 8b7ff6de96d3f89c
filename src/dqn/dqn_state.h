// The parts of Dqn<Env> (dqn/dqn.h) that serve the run around the algorithm rather than the
// algorithm itself: the list of a member's resumable state, greedy evaluation and model export.
// Included by train.cpp, which instantiates Dqn for the registered environments, and by tests
// that train on hand-made environments.
#pragma once

#include <numeric>
#include <sstream>

#include "core/files.h"
#include "dqn/checkpoint.h"
#include "dqn/dqn.h"

namespace chdqn {

inline void visit_episode(StateIO& io, EpisodeStats& e) {
  io.field("episode.ret", e.ret);
  io.field("episode.shaped_ret", e.shaped_ret);
  io.field("episode.length", e.length);
  io.field("episode.loss_sum", e.loss_sum);
  io.field("episode.loss_count", e.loss_count);
  io.field("episode.q_sum", e.q_sum);
  io.field("episode.q_count", e.q_count);
  io.field("episode.clamped", e.clamped);
  io.field("episode.entries", e.entries);
}

// Member k's state: everything the algorithm needs to continue it bit-exactly. The population-
// wide counters (step, updates, replay cursor) are the same in every member's record.
template <Environment Env>
void Dqn<Env>::visit_state(int64_t k, StateIO& io) {
  Agent& m = agents_[k];
  const auto mismatch = [](const std::string& what) { throw CheckpointMismatch(what); };
  io.field("global_step", global_step_);
  io.field("gradient_updates", gradient_updates_);
  int64_t adam_steps = adam_->steps();
  io.field("adam.steps", adam_steps);
  if (io.applying()) adam_->set_steps(adam_steps);
  io.tensor("policy", policy_flat_->data()[k]);
  io.tensor("target", target_flat_->data()[k]);
  io.tensor("adam.exp_avg", adam_->exp_avg()[k]);
  io.tensor("adam.exp_avg_sq", adam_->exp_avg_sq()[k]);

  int64_t size = replay_.size();
  int64_t position = replay_.position();
  io.field("replay.size", size);
  io.field("replay.position", position);
  if (io.applying()) {
    if (size < 0 || size > replay_.capacity() || position < 0 || position >= replay_.capacity()) {
      mismatch(fmt::format("replay cursor {}/{} does not fit a capacity of {}", size, position,
                           replay_.capacity()));
    }
    replay_.set_cursor(size, position);
  }
  io.tensor("replay.phi", replay_.phi()[k].narrow(0, 0, size));
  io.tensor("replay.next_phi", replay_.next_phi()[k].narrow(0, 0, size));
  io.tensor("replay.action", replay_.action()[k].narrow(0, 0, size));
  io.tensor("replay.reward", replay_.reward()[k].narrow(0, 0, size));
  io.tensor("replay.terminated", replay_.terminated()[k].narrow(0, 0, size));

  io.field("rng.env_reset", m.reset_rng);
  io.field("rng.exploration", m.explore_rng);
  io.field("rng.replay", replay_rngs_[k]);

  std::vector<double> env_state(m.env.state().begin(), m.env.state().end());
  int64_t elapsed = m.env.elapsed_steps();
  io.field("env.state", env_state);
  io.field("env.elapsed", elapsed);
  std::vector<float> obs(m.obs.begin(), m.obs.end());
  io.field("obs", obs);
  io.field("phi", m.phi);
  io.field("height", m.height);
  visit_episode(io, m.episode);
  if (io.applying()) {
    typename Env::State s{};
    if (env_state.size() != s.size() || obs.size() != m.obs.size() ||
        static_cast<int64_t>(m.phi.size()) != replay_.feature_dim()) {
      mismatch("the environment state, observation or features have the wrong size");
    }
    std::copy(env_state.begin(), env_state.end(), s.begin());
    m.env.set_state(s, static_cast<int>(elapsed));
    std::copy(obs.begin(), obs.end(), m.obs.begin());
    std::copy(m.phi.begin(), m.phi.end(), phi_batch_.data() + k * replay_.feature_dim());
  }
}

// Greedy evaluation of several members at once, in lockstep: one forward pass per step serves
// them all (a member's Q-values do not depend on the other rows of the batch), each member on
// its own evaluation environment with resets from its own stream, episode after episode.
template <Environment Env>
std::vector<std::vector<double>> Dqn<Env>::evaluate(const std::vector<int64_t>& which, int episodes,
                                                    std::vector<Rng*> rngs) {
  torch::InferenceMode guard;
  const auto n = which.size();
  std::vector<std::vector<double>> returns(n);
  std::vector<typename Env::Obs> obs(n);
  std::vector<double> ret(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) obs[i] = agents_[which[i]].eval_env.reset(*rngs[i]);
  // The acting path's calls (features_into, greedy_actions: the first argmax of Q), on every
  // member's slot; members not evaluated see zeros.
  std::vector<float> obs_in(static_cast<std::size_t>(k_ * kObsDim), 0.0F);
  std::vector<float> phi(static_cast<std::size_t>(k_ * replay_.feature_dim()));
  std::vector<int64_t> greedy(static_cast<std::size_t>(k_));
  std::size_t running = episodes > 0 ? n : 0;
  while (running > 0) {
    for (std::size_t i = 0; i < n; ++i)
      std::copy_n(obs[i].begin(), kObsDim, obs_in.data() + which[i] * kObsDim);
    policy_->features_into(obs_in.data(), phi.data());
    policy_->greedy_actions(phi.data(), greedy.data());
    for (std::size_t i = 0; i < n; ++i) {
      if (static_cast<int>(returns[i].size()) == episodes) continue;
      Env& env = agents_[which[i]].eval_env;
      const auto r = env.step(static_cast<int>(greedy[which[i]]));
      ret[i] += r.reward;
      obs[i] = r.obs;
      if (r.terminated || r.truncated) {
        returns[i].push_back(ret[i]);
        ret[i] = 0;
        if (static_cast<int>(returns[i].size()) == episodes) {
          --running;
        } else {
          obs[i] = env.reset(*rngs[i]);
        }
      }
    }
  }
  return returns;
}

template <Environment Env>
void Dqn<Env>::save_model(int64_t k, const std::filesystem::path& file) {
  QNetwork single(network_options(config_, Env::kSpec, 1));
  {
    // Member k's parameters and buffers. A per-member one has a leading K dimension ([1, ...]
    // in the single network); a shared one (the normaliser's bounds) has the same shape in both.
    torch::NoGradGuard no_grad;
    const auto copy = [k](std::vector<torch::Tensor> src, std::vector<torch::Tensor> dst) {
      for (std::size_t i = 0; i < src.size(); ++i) {
        dst[i].copy_(src[i].sizes() == dst[i].sizes() ? src[i] : src[i][k].unsqueeze(0));
      }
    };
    copy(policy_->parameters(), single->parameters());
    copy(policy_->buffers(), single->buffers());
  }
  // Serialised in memory, then written like every other file: LibTorch's own file writer ends
  // the process (std::terminate from a destructor) when a write fails, e.g. on a full disk.
  std::ostringstream bytes;
  torch::save(single, bytes);
  atomic_write(file, std::move(bytes).str());
}

template <Environment Env>
PopulationFacts Dqn<Env>::facts() const {
  return {.parameters_per_member = policy_->parameters_per_member(),
          .feature_dim = policy_->basis_output_dim(),
          .replay_bytes_per_member = replay_.bytes() / k_};
}

}  // namespace chdqn
