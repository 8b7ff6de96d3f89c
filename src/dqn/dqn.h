// Dqn<Env>: Algorithm 1 of Yazdannik et al. - Mnih et al. (2015)'s DQN with experience replay
// and a target network, on fixed features phi(s) (the raw state for the MLP, a Chebyshev
// expansion for Ch-DQN) - for a population of K members stepping in lockstep. K = 1 is an
// ordinary run. Compare with CleanRL's dqn.py; one call of step() is one pass of its loop:
//
//   a    = epsilon-greedy(Q(phi(s), .; theta))         act()          exploration RNG
//   s', r, terminated, truncated = env.step(a)                        reward shaping on r
//   store (phi(s), a, r, phi(s'), terminated)                         replay memory
//   every train_every steps after learning_starts:                    train_step()
//     sample a minibatch                                              replay RNG
//     y = r                            if terminated                  td_targets()
//       = r + gamma max_a' Q(phi(s'), a'; theta-)   else   (truncation bootstraps)
//     one Adam step on mean (y - Q(phi(s), a; theta))^2 (or Huber)
//   every C env steps: theta- <- theta
//   episode over: report it, reset the environment
//
// Members never mix: each has its own environment, replay rows, RNG streams and network slice
// (the K networks are batched weights [K, in, out], so one op serves K members), so a member's
// curve does not depend on the population it ran in (tests/test_dqn.cpp). Everything around
// the algorithm - run folders, evaluation schedule, checkpoints, progress - is in dqn/run.h;
// the state listing, greedy evaluation and model export are in dqn/dqn_state.h.
//
// The network work is four per-step calls - features_into, greedy_actions, max_q (the targets'
// max), regress (Q(s, a), loss, backward) - that follow network.implementation (`fast`: plain
// loops and direct BLAS calls; `reference`: the torch modules and autograd; bit-identical).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/rng.h"
#include "dqn/config.h"
#include "dqn/flat_adam.h"
#include "dqn/network_options.h"
#include "dqn/population.h"
#include "dqn/replay.h"
#include "dqn/resources.h"
#include "envs/env.h"
#include "envs/registry.h"
#include "nets/flat_parameters.h"
#include "nets/q_network.h"

namespace chdqn {

template <Environment Env>
class Dqn final : public Population {
 public:
  static constexpr int kObsDim = std::tuple_size_v<typename Env::Obs>;

  // members: the members' seeds; every other setting is the config's (shared by all).
  Dqn(const RunConfig& config, const std::vector<uint64_t>& seeds);

  void start(const std::vector<int64_t>& fresh) override;
  void step(StepObserver& observer) override;

  // The pieces of Algorithm 1, public for tests and `chdqn bench`.
  double epsilon() const override;
  std::vector<int64_t> act();
  torch::Tensor td_targets(const ReplayBatch& batch);  // [K, B], valid until the next call
  void train_step();                                   // one gradient step of every member
  ReplayMemory& replay() { return replay_; }
  QNetwork& policy() { return policy_; }
  QNetwork& target() { return target_; }

  int64_t size() const override { return k_; }
  int64_t global_step() const override { return global_step_; }
  int64_t gradient_updates() const override { return gradient_updates_; }
  bool active(int64_t k) const override { return agents_[k].active; }
  void stop(int64_t k) override { agents_[k].active = false; }
  PopulationFacts facts() const override;
  std::vector<std::vector<double>> evaluate(const std::vector<int64_t>& which, int episodes,
                                            std::vector<Rng*> rngs) override;
  void save_model(int64_t k, const std::filesystem::path& file) override;
  void visit_state(int64_t k, StateIO& io) override;

 private:
  // One member's side of the algorithm.
  struct Agent {
    Env env;
    Env eval_env;
    Rng reset_rng;
    Rng explore_rng;
    typename Env::Obs obs{};
    std::vector<float> phi;       // phi(s) of obs
    std::vector<float> phi_next;  // phi(s') of the step being taken
    double height = 0;            // for reward shaping (environments with a height)
    EpisodeStats episode;         // running sums of the current episode
    bool active = true;
  };

  // An environment of the config's (Pendulum: with its torque levels as the actions).
  Env make_env() const {
    if constexpr (std::is_constructible_v<Env, std::vector<double>>) {
      return Env(config_.pendulum.torque_levels);
    } else {
      return Env{};
    }
  }
  void reset(int64_t k);
  // phi of the given members' obs into their phi_next (elementwise: a member gets the same
  // numbers as if computed alone), with the normaliser's clamp counts.
  void compute_features(const std::vector<int64_t>& which);
  void adopt_features(const std::vector<int64_t>& which);  // phi <- phi_next

  RunConfig config_;
  int64_t k_;
  std::vector<Agent> agents_;
  std::vector<Rng> replay_rngs_;  // one per member, contiguous for ReplayMemory::sample
  QNetwork policy_{nullptr};
  QNetwork target_{nullptr};
  std::optional<FlatParameters> policy_flat_, target_flat_;
  std::optional<FlatAdam> adam_;
  ReplayMemory replay_;
  std::vector<float> obs_batch_;       // [K, D]
  std::vector<float> phi_next_batch_;  // [K, F]: phi of obs_batch_
  std::vector<int64_t> clamped_;       // [K]: the normaliser's clamp counts of obs_batch_
  std::vector<float> phi_batch_;       // [K, F]: phi of every member's current obs (act() reads)
  std::vector<int64_t> greedy_;        // [K]: greedy actions
  std::vector<float> next_max_, y_;    // [K, B]: max_a' Q(phi(s'), a'; theta-) and the targets
  std::vector<float> step_loss_, step_q_;  // [K] of the last gradient step
  int64_t global_step_ = 0;
  int64_t gradient_updates_ = 0;
};

template <Environment Env>
Dqn<Env>::Dqn(const RunConfig& config, const std::vector<uint64_t>& seeds)
    : config_(config),
      k_(static_cast<int64_t>(seeds.size())),
      replay_(k_, config.dqn.replay_capacity, stored_feature_dim(config, kObsDim),
              config.dqn.batch_size) {
  policy_ = QNetwork(network_options(config, Env::kSpec, k_));
  std::vector<uint64_t> init_seeds;
  std::vector<Rng> basis_rngs;
  for (const uint64_t seed : seeds) {
    init_seeds.push_back(Rng(seed, Stream::kNetworkInit).next());
    basis_rngs.emplace_back(seed, Stream::kBasis);
    agents_.push_back(Agent{.env = make_env(),
                            .eval_env = make_env(),
                            .reset_rng = Rng(seed, Stream::kEnvReset),
                            .explore_rng = Rng(seed, Stream::kExploration)});
    replay_rngs_.emplace_back(seed, Stream::kReplay);
  }
  policy_->initialize(init_seeds);        // every weight re-drawn from the member's own seed
  policy_->initialize_basis(basis_rngs);  // and the basis' own draws (if it has any)
  target_ = std::dynamic_pointer_cast<QNetworkImpl>(policy_->clone());
  policy_flat_.emplace(*policy_, k_, true);
  target_flat_.emplace(*target_, k_, false);
  target_flat_->data().copy_(policy_flat_->data());  // theta- = theta
  const auto& q = config.dqn;
  adam_.emplace(
      *policy_flat_,
      FlatAdamOptions{
          .lr = q.learning_rate, .beta1 = q.adam_beta1, .beta2 = q.adam_beta2, .eps = q.adam_eps});
  obs_batch_.assign(k_ * kObsDim, 0.0F);
  phi_next_batch_.assign(k_ * replay_.feature_dim(), 0.0F);
  clamped_.assign(k_, 0);
  phi_batch_.assign(k_ * replay_.feature_dim(), 0.0F);
  greedy_.assign(k_, 0);
  step_loss_.assign(k_, 0.0F);
  step_q_.assign(k_, 0.0F);
}

template <Environment Env>
void Dqn<Env>::start(const std::vector<int64_t>& fresh) {
  for (const int64_t k : fresh) reset(k);
  if (fresh.empty()) return;
  compute_features(fresh);
  adopt_features(fresh);
}

template <Environment Env>
double Dqn<Env>::epsilon() const {  // linear from epsilon_start to epsilon_end
  const auto& e = config_.exploration;
  if (e.decay_steps <= 0 || global_step_ >= e.decay_steps) return e.epsilon_end;
  const double frac = static_cast<double>(global_step_) / static_cast<double>(e.decay_steps);
  return e.epsilon_start + (e.epsilon_end - e.epsilon_start) * frac;
}

template <Environment Env>
std::vector<int64_t> Dqn<Env>::act() {
  const double eps = epsilon();
  std::vector<int64_t> actions(k_, 0);
  std::vector<bool> greedy(k_, false);
  for (int64_t k = 0; k < k_; ++k) {
    Agent& m = agents_[k];
    if (!m.active) continue;
    if (m.explore_rng.uniform01() < eps) {
      actions[k] = static_cast<int64_t>(m.explore_rng.uniform_int(m.env.num_actions()));
    } else {
      greedy[k] = true;
    }
  }
  if (std::none_of(greedy.begin(), greedy.end(), [](bool g) { return g; })) return actions;
  policy_->greedy_actions(phi_batch_.data(), greedy_.data());  // the first argmax of Q
  for (int64_t k = 0; k < k_; ++k) {
    if (greedy[k]) actions[k] = greedy_[k];
  }
  return actions;
}

template <Environment Env>
void Dqn<Env>::step(StepObserver& observer) {
  const std::vector<int64_t> actions = act();
  std::vector<StepOf<Env>> results(k_);
  std::vector<int64_t> stepped;
  for (int64_t k = 0; k < k_; ++k) {
    if (!agents_[k].active) continue;
    results[k] = agents_[k].env.step(static_cast<int>(actions[k]));
    agents_[k].obs = results[k].obs;
    stepped.push_back(k);
  }
  compute_features(stepped);  // phi(s')
  for (const int64_t k : stepped) {
    Agent& m = agents_[k];
    const auto& r = results[k];
    double bonus = 0.0;
    if constexpr (HasHeight<Env>) {
      const double h_after = m.env.height();
      bonus =
          shaping_bonus(config_.reward_shaping, config_.dqn.gamma, m.height, h_after, r.terminated);
      m.height = h_after;
    }
    const double train_reward = r.reward + bonus;
    replay_.store(k, m.phi.data(), actions[k], static_cast<float>(train_reward), m.phi_next.data(),
                  r.terminated);  // only `terminated` stops bootstrapping
    m.episode.ret += r.reward;
    m.episode.shaped_ret += train_reward;
    ++m.episode.length;
  }
  replay_.advance();
  adopt_features(stepped);  // s <- s'
  ++global_step_;

  const auto& q = config_.dqn;
  if (global_step_ >= q.learning_starts && global_step_ % q.train_every == 0) {
    train_step();
    for (const int64_t k : stepped) {
      Agent& m = agents_[k];
      if (!std::isfinite(step_loss_[k]) || !std::isfinite(step_q_[k])) {
        m.active = false;
        observer.diverged(
            k, fmt::format("non-finite {} at env step {}",
                           std::isfinite(step_loss_[k]) ? "Q-value" : "loss", global_step_));
        continue;
      }
      m.episode.add_update(step_loss_[k], step_q_[k]);
    }
  }
  if (global_step_ % q.target_update_every == 0) {  // theta- <- theta
    torch::NoGradGuard no_grad;
    target_flat_->data().copy_(policy_flat_->data());
  }

  std::vector<int64_t> reset_members;
  for (const int64_t k : stepped) {
    Agent& m = agents_[k];
    if (!m.active || !(results[k].terminated || results[k].truncated)) continue;
    const EpisodeEnd end = m.episode.end();
    m.episode = EpisodeStats{};
    if (observer.episode_ended(k, end)) {
      reset(k);
      reset_members.push_back(k);
    } else {
      m.active = false;
    }
  }
  if (!reset_members.empty()) {
    compute_features(reset_members);
    adopt_features(reset_members);
  }
}

template <Environment Env>
torch::Tensor Dqn<Env>::td_targets(const ReplayBatch& batch) {
  const auto n = static_cast<std::size_t>(batch.reward.numel());
  next_max_.resize(n);
  y_.resize(n);
  target_->max_q(batch.next_phi, next_max_.data());  // no autograd
  const torch::Tensor reward = batch.reward.contiguous(), done = batch.terminated.contiguous();
  const float* r = reward.data_ptr<float>();
  const bool* terminated = done.data_ptr<bool>();
  const auto gamma = static_cast<float>(config_.dqn.gamma);  // in float, as LibTorch computes it
  for (std::size_t i = 0; i < n; ++i) {
    y_[i] = terminated[i] ? r[i] : r[i] + gamma * next_max_[i];
  }
  return torch::from_blob(y_.data(), batch.reward.sizes());
}

template <Environment Env>
void Dqn<Env>::train_step() {
  const auto& q = config_.dqn;
  const ReplayBatch& batch = replay_.sample(replay_rngs_);
  const torch::Tensor y = td_targets(batch);
  adam_->begin_step();
  const bool clip = q.max_grad_norm > 0;
  // Each member's mean loss l(Q(s, a; theta) - y) over its minibatch into step_loss_, its
  // gradient into the flat buffer (its row zeroed first), mean Q(s, a) into step_q_. Without
  // clipping, a member's Adam update runs as soon as its gradient is complete (while it is in
  // cache; the same numbers as one step after all members).
  MemberHooks hooks{.before = [this](int64_t k) { policy_flat_->zero_grad(k); }};
  if (!clip) hooks.after = [this](int64_t k) { adam_->update_member(k); };
  try {
    policy_->regress(batch.phi, batch.action, y,
                     {.huber = q.loss == LossKind::kHuber, .huber_delta = q.huber_delta},
                     step_loss_.data(), step_q_.data(), hooks);
  } catch (...) {
    adam_->cancel_step();  // not left mid-step: the error propagates, the run fails
    throw;
  }
  if (clip) {  // clip each member's gradient norm
    torch::NoGradGuard no_grad;
    auto& g = policy_flat_->grad();
    g.mul_(torch::clamp_max(q.max_grad_norm / (g.square().sum(1, true).sqrt() + 1e-6), 1.0));
  }
  adam_->end_step();  // every member not updated yet
  ++gradient_updates_;
}

template <Environment Env>
void Dqn<Env>::reset(int64_t k) {
  Agent& m = agents_[k];
  m.obs = m.env.reset(m.reset_rng);
  if constexpr (HasHeight<Env>) m.height = m.env.height();
}

template <Environment Env>
void Dqn<Env>::compute_features(const std::vector<int64_t>& which) {
  float* obs = obs_batch_.data();
  for (const int64_t k : which) std::copy_n(agents_[k].obs.begin(), kObsDim, obs + k * kObsDim);
  policy_->features_into(obs, phi_next_batch_.data(), clamped_.data());
  const int64_t f = replay_.feature_dim();
  const float* src = phi_next_batch_.data();
  for (const int64_t k : which) {
    agents_[k].phi_next.assign(src + k * f, src + (k + 1) * f);
    agents_[k].episode.add_clamps(clamped_[k], kObsDim);
  }
}

template <Environment Env>
void Dqn<Env>::adopt_features(const std::vector<int64_t>& which) {
  const int64_t f = replay_.feature_dim();
  float* dst = phi_batch_.data();
  for (const int64_t k : which) {
    agents_[k].phi.swap(agents_[k].phi_next);
    std::copy_n(agents_[k].phi.begin(), f, dst + k * f);
  }
}

}  // namespace chdqn
