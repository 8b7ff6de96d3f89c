// The definitions of Trainer<Env> (trainer.h). Included by train.cpp, which instantiates it for
// the registered environments, and by tests that train on hand-made environments.
#pragma once

#include <spdlog/spdlog.h>

#include "dqn/trainer.h"

namespace chdqn {

template <Environment Env>
Trainer<Env>::Trainer(const std::vector<MemberSpec>& members, const TrainOptions& options,
                      int64_t resume_step)
    : options_(options),
      k_(static_cast<int64_t>(members.size())),
      replay_(static_cast<int64_t>(members.size()), members.at(0).config.dqn.replay_capacity,
              feature_dim(members.at(0).config, kObsDim), members.at(0).config.dqn.batch_size),
      progress_(options.label.empty() ? resolved_run_name(members.at(0).config) : options.label,
                options.quiet) {
  const RunConfig& c0 = members.front().config;
  set_compute_threads(c0.threads);
  install_torch_warning_filter();
  torch::manual_seed(c0.seed);  // only reset()'s throwaway init uses it; initialize() re-draws

  policy_ = QNetwork(network_options(c0, Env::kSpec, k_));
  std::vector<uint64_t> seeds;
  for (const auto& m : members) {
    const uint64_t seed = m.config.seed;
    seeds.push_back(Rng(seed, Stream::kNetworkInit).next());
    members_.push_back(
        Member{.spec = m,
               .dir = std::filesystem::path(m.config.out_dir) / resolved_run_name(m.config),
               .env = Env{},
               .eval_env = Env{},
               .reset_rng = Rng(seed, Stream::kEnvReset),
               .explore_rng = Rng(seed, Stream::kExploration),
               .eval_rng = Rng(seed, Stream::kEvalReset)});
    replay_rngs_.emplace_back(seed, Stream::kReplay);
  }
  policy_->initialize(seeds);
  target_ = std::dynamic_pointer_cast<QNetworkImpl>(policy_->clone());
  policy_flat_.emplace(*policy_, k_, true);
  target_flat_.emplace(*target_, k_, false);
  target_flat_->data().copy_(policy_flat_->data());  // theta- = theta
  const auto& q = c0.dqn;
  adam_.emplace(
      *policy_flat_,
      FlatAdamOptions{
          .lr = q.learning_rate, .beta1 = q.adam_beta1, .beta2 = q.adam_beta2, .eps = q.adam_eps});
  obs_batch_ = torch::zeros({k_, 1, kObsDim});
  phi_batch_ = torch::zeros({k_, 1, replay_.feature_dim()});
  step_loss_.assign(k_, 0.0F);
  step_q_.assign(k_, 0.0F);

  // Fresh start or resume, member by member.
  std::vector<int64_t> fresh;
  for (int64_t k = 0; k < k_; ++k) {
    Member& m = members_[k];
    std::optional<MemberCheckpoint> ckpt;
    if (resume_step >= 0) {
      for (const auto& file : checkpoint_files(m.dir)) {
        if (checkpoint_info(file).global_step == resume_step) {
          ckpt = load_checkpoint(file);
          break;
        }
      }
      if (!ckpt) {
        throw std::runtime_error(
            fmt::format("{}: no checkpoint at env step {}", m.dir.string(), resume_step));
      }
    }
    if (ckpt) {
      restore(k, *ckpt);
    } else {
      std::filesystem::create_directories(m.dir);
      m.curve.emplace(m.dir / "curve.csv", kCurveHeader, 0);
      m.eval.emplace(m.dir / "eval.csv", kEvalHeader, 0);
      m.obs = m.env.reset(m.reset_rng);
      if constexpr (HasHeight<Env>) m.height = m.env.height();
      fresh.push_back(k);
    }
  }
  if (!fresh.empty()) {
    compute_features(fresh);
    adopt_features(fresh);
  }
  for (Member& m : members_) {
    atomic_write(m.dir / "config.yaml", m.spec.resolved_yaml);
    std::filesystem::remove(m.dir / "summary.json");
  }
  global_step_ = std::max<int64_t>(resume_step, 0);
}

template <Environment Env>
double Trainer<Env>::epsilon(int64_t step) const {
  const auto& e = config().exploration;
  if (e.decay_steps <= 0) return e.epsilon_end;
  if (step >= e.decay_steps) return e.epsilon_end;
  const double frac = static_cast<double>(step) / static_cast<double>(e.decay_steps);
  return e.epsilon_start + (e.epsilon_end - e.epsilon_start) * frac;
}

template <Environment Env>
double Trainer<Env>::shaping(double h_before, double h_after, bool terminated) const {
  const auto& s = config().reward_shaping;
  switch (s.kind) {
    case ShapingKind::kNone:
      return 0.0;
    case ShapingKind::kHeightBonus:
      return s.coef * h_after;
    case ShapingKind::kPotential: {
      // F = gamma Phi(s') - Phi(s), Phi = coef * height; Phi(terminal) = 0 so the optimal
      // policy is unchanged (Ng et al. 1999).
      const double phi_after = terminated ? 0.0 : s.coef * h_after;
      return config().dqn.gamma * phi_after - s.coef * h_before;
    }
  }
  return 0.0;
}

// The normaliser and bases are elementwise, so computing all K members at once gives each
// member the same numbers as computing it alone.
template <Environment Env>
void Trainer<Env>::compute_features(const std::vector<int64_t>& which) {
  torch::InferenceMode guard;
  float* obs = obs_batch_.data_ptr<float>();
  for (const int64_t k : which) std::copy_n(members_[k].obs.begin(), kObsDim, obs + k * kObsDim);
  const FeatureBatch fb = policy_->features_with_stats(obs_batch_);
  const auto f = replay_.feature_dim();
  const float* src = fb.features.data_ptr<float>();
  const int64_t* clamped = fb.clamped.data_ptr<int64_t>();
  for (const int64_t k : which) {
    Member& m = members_[k];
    m.phi_next.assign(src + k * f, src + (k + 1) * f);
    m.episode.clamped += clamped[k];
    m.episode.entries += kObsDim;
  }
}

template <Environment Env>
void Trainer<Env>::adopt_features(const std::vector<int64_t>& which) {
  const auto f = replay_.feature_dim();
  float* dst = phi_batch_.data_ptr<float>();
  for (const int64_t k : which) {
    Member& m = members_[k];
    m.phi.swap(m.phi_next);
    std::copy_n(m.phi.begin(), f, dst + k * f);
  }
}

template <Environment Env>
void Trainer<Env>::act(std::vector<int64_t>& actions) {
  const double eps = epsilon(global_step_);
  bool any_greedy = false;
  std::vector<bool> greedy(k_, false);
  for (int64_t k = 0; k < k_; ++k) {
    Member& m = members_[k];
    if (!m.active) continue;
    if (m.explore_rng.uniform01() < eps) {
      actions[k] = static_cast<int64_t>(m.explore_rng.uniform_int(kActions));
    } else {
      greedy[k] = true;
      any_greedy = true;
    }
  }
  if (!any_greedy) return;
  torch::InferenceMode guard;
  const torch::Tensor q = policy_->head(phi_batch_);  // [K, 1, A]
  const float* qv = q.data_ptr<float>();
  for (int64_t k = 0; k < k_; ++k) {
    if (greedy[k])
      actions[k] =
          std::max_element(qv + k * kActions, qv + (k + 1) * kActions) - (qv + k * kActions);
  }
}

template <Environment Env>
torch::Tensor Trainer<Env>::td_targets(const ReplayBatch& batch) {
  torch::InferenceMode guard;  // no autograd bookkeeping at all for the target network
  const torch::Tensor next_max = target_->head(batch.next_phi).amax(2);  // [K, B]
  // Algorithm 1: y = r if the episode terminated at j+1, else r + gamma max Q(s', a'; theta-).
  return torch::where(batch.terminated, batch.reward, batch.reward + config().dqn.gamma * next_max);
}

template <Environment Env>
void Trainer<Env>::train_step() {
  const auto& q = config().dqn;
  const ReplayBatch& batch = replay_.sample(replay_rngs_);
  const torch::Tensor y = td_targets(batch);
  const torch::Tensor q_sa =
      policy_->head(batch.phi).gather(2, batch.action.unsqueeze(2)).squeeze(2);
  const torch::Tensor per_member =
      q.loss == LossKind::kMse
          ? (q_sa - y).square().mean(1)
          : torch::huber_loss(q_sa, y, at::Reduction::None, q.huber_delta).mean(1);  // [K]
  policy_flat_->zero_grad();
  per_member.sum().backward();
  if (q.max_grad_norm > 0) {
    torch::NoGradGuard no_grad;
    auto& g = policy_flat_->grad();
    const auto norm = g.square().sum(1, true).sqrt();  // per member
    g.mul_(torch::clamp_max(q.max_grad_norm / (norm + 1e-6), 1.0));
  }
  adam_->step();
  ++gradient_updates_;
  const torch::Tensor mean_q = q_sa.detach().mean(1);
  std::copy_n(per_member.detach().data_ptr<float>(), k_, step_loss_.begin());
  std::copy_n(mean_q.data_ptr<float>(), k_, step_q_.begin());
}

template <Environment Env>
bool Trainer<Env>::any_active() const {
  return std::any_of(members_.begin(), members_.end(), [](const Member& m) { return m.active; });
}

template <Environment Env>
void Trainer<Env>::iterate() {
  const auto& c = config();
  std::vector<int64_t> actions(k_, 0);
  act(actions);

  // Environment step; store (phi(s), a, r, phi(s'), terminated).
  std::vector<StepOf<Env>> results(k_);
  std::vector<int64_t> stepped;
  for (int64_t k = 0; k < k_; ++k) {
    Member& m = members_[k];
    if (!m.active) continue;
    results[k] = m.env.step(static_cast<int>(actions[k]));
    m.obs = results[k].obs;
    stepped.push_back(k);
  }
  compute_features(stepped);
  for (const int64_t k : stepped) {
    Member& m = members_[k];
    const auto& r = results[k];
    double bonus = 0.0;
    if constexpr (HasHeight<Env>) {
      const double h_after = m.env.height();
      bonus = shaping(m.height, h_after, r.terminated);
      m.height = h_after;
    }
    const double train_reward = r.reward + bonus;
    replay_.store(k, m.phi.data(), actions[k], static_cast<float>(train_reward), m.phi_next.data(),
                  r.terminated);
    m.episode.ret += r.reward;
    m.episode.shaped_ret += train_reward;
    ++m.episode.length;
  }
  replay_.advance();
  adopt_features(stepped);
  ++global_step_;

  // Learn.
  if (global_step_ >= c.dqn.learning_starts && global_step_ % c.dqn.train_every == 0) {
    train_step();
    for (const int64_t k : stepped) {
      Member& m = members_[k];
      if (!std::isfinite(step_loss_[k]) || !std::isfinite(step_q_[k])) {
        m.diverged_at_step = global_step_;
        finish_member(m, RunStatus::kDiverged,
                      fmt::format("non-finite {} at env step {}",
                                  std::isfinite(step_loss_[k]) ? "Q-value" : "loss", global_step_));
        continue;
      }
      m.episode.loss_sum += step_loss_[k];
      ++m.episode.loss_count;
      m.episode.q_sum += step_q_[k];
      ++m.episode.q_count;
    }
  }
  if (global_step_ % c.dqn.target_update_every == 0) {
    torch::NoGradGuard no_grad;
    target_flat_->data().copy_(policy_flat_->data());
  }

  // Episode ends. Checkpoints follow the episodes of the lead (first active) member.
  const int64_t lead = stepped.empty() ? -1 : stepped.front();
  std::vector<int64_t> reset;
  for (const int64_t k : stepped) {
    Member& m = members_[k];
    if (!m.active) continue;
    if (results[k].terminated || results[k].truncated) {
      end_episode(m);
      if (k == lead && c.checkpoint.every_episodes > 0 &&
          m.episodes() % c.checkpoint.every_episodes == 0) {
        checkpoint_due_ = true;
      }
      if (m.active) {
        m.obs = m.env.reset(m.reset_rng);
        if constexpr (HasHeight<Env>) m.height = m.env.height();
        reset.push_back(k);
      }
    }
    if (m.active && c.budget.steps > 0 && global_step_ >= c.budget.steps) {
      finish_member(m, RunStatus::kCompleted, "");
    }
  }
  if (!reset.empty()) {
    compute_features(reset);
    adopt_features(reset);
  }
}

template <Environment Env>
void Trainer<Env>::end_episode(Member& m) {
  const auto& c = config();
  const int64_t k = &m - members_.data();
  auto& e = m.episode;
  m.history.returns.push_back(e.ret);
  const int64_t episode = m.episodes();
  const auto window = static_cast<std::size_t>(c.solve.window);
  if (m.history.returns.size() >= window) {
    const double avg = tail_mean(m.history.returns, window);
    m.history.best_avg = std::max(m.history.best_avg, avg);
    if (!m.history.solved_at_episode && avg >= c.solve.threshold)
      m.history.solved_at_episode = episode;
  }
  m.curve->row(format_row(CurveRow{
      .episode = episode,
      .env_steps = global_step_,
      .ret = e.ret,
      .shaped_ret = e.shaped_ret,
      .length = e.length,
      .epsilon = epsilon(global_step_),
      .mean_loss = e.loss_count > 0 ? std::optional(e.loss_sum / e.loss_count) : std::nullopt,
      .mean_q = e.q_count > 0 ? std::optional(e.q_sum / e.q_count) : std::nullopt,
      .clamp_fraction = e.entries > 0 ? static_cast<double>(e.clamped) / e.entries : 0.0,
      .wall_s = wall_now() + m.history.wall_s}));
  e = EpisodeAccumulator{};
  if (c.evaluation.episodes > 0 && c.evaluation.every_episodes > 0 &&
      episode % c.evaluation.every_episodes == 0) {
    evaluate(m, k);
  }
  if (c.budget.episodes > 0 && episode >= c.budget.episodes)
    finish_member(m, RunStatus::kCompleted, "");
}

template <Environment Env>
void Trainer<Env>::evaluate(Member& m, int64_t k) {
  const auto& c = config();
  torch::InferenceMode guard;
  torch::Tensor obs = torch::zeros({1, 1, kObsDim});
  torch::Tensor phi_in = torch::zeros({k_, 1, replay_.feature_dim()});
  std::vector<double> returns;
  for (int i = 0; i < c.evaluation.episodes; ++i) {
    auto o = m.eval_env.reset(m.eval_rng);
    double ret = 0;
    for (;;) {
      std::copy_n(o.begin(), kObsDim, obs.data_ptr<float>());
      const torch::Tensor f = policy_->features(obs);  // [1, 1, F]
      phi_in[k].copy_(f[0]);
      const torch::Tensor q = policy_->head(phi_in);
      const float* qv = q.data_ptr<float>() + k * kActions;
      const auto a = static_cast<int>(std::max_element(qv, qv + kActions) - qv);
      const auto r = m.eval_env.step(a);
      ret += r.reward;
      o = r.obs;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(ret);
  }
  const double mean = std::accumulate(returns.begin(), returns.end(), 0.0) / returns.size();
  double var = 0;
  for (const double r : returns) var += (r - mean) * (r - mean);
  m.history.last_eval = mean;
  m.history.last_eval_episode = m.episodes();
  m.eval->row(format_row(EvalRow{.episode = m.episodes(),
                                 .env_steps = global_step_,
                                 .mean = mean,
                                 .std = std::sqrt(var / returns.size()),
                                 .min = *std::min_element(returns.begin(), returns.end()),
                                 .max = *std::max_element(returns.begin(), returns.end()),
                                 .episodes = c.evaluation.episodes,
                                 .wall_s = wall_now() + m.history.wall_s}));
}

template <Environment Env>
void Trainer<Env>::finish_member(Member& m, RunStatus status, const std::string& message) {
  const int64_t k = &m - members_.data();
  m.active = false;
  m.status = status;
  m.message = message;
  m.env_steps = global_step_;
  m.gradient_updates = gradient_updates_;
  const auto& c = config();
  if (status == RunStatus::kCompleted && c.evaluation.episodes > 0) {
    // The final greedy evaluation, unless one just ran after this very episode.
    if (!(m.history.last_eval_episode == m.episodes() && m.episode.length == 0)) evaluate(m, k);
  }
  m.curve->sync();
  m.eval->sync();
  if (status != RunStatus::kInterrupted) save_model(k, m.dir / "model.pt");
  write_summary(m, k);
  if (status != RunStatus::kInterrupted) {  // finished runs are not resumed
    for (const auto& f : checkpoint_files(m.dir)) std::filesystem::remove(f);
  }
}

template <Environment Env>
void Trainer<Env>::save_model(int64_t k, const std::filesystem::path& file) {
  QNetwork single(network_options(config(), Env::kSpec, 1));
  torch::NoGradGuard no_grad;
  auto src = policy_->parameters();
  auto dst = single->parameters();
  for (std::size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i][k].unsqueeze(0));
  const auto tmp = file.string() + ".tmp";
  torch::save(single, tmp);
  fsync_path(tmp);
  atomic_rename(tmp, file);
}

template <Environment Env>
void Trainer<Env>::write_summary(const Member& m, int64_t k) const {
  const auto& c = m.spec.config;
  const double wall = wall_now() + m.history.wall_s;
  RunSummary s{
      .status = to_string(m.status),
      .message = m.message,
      .env = c.env,
      .model = c.network.model,
      .seed = c.seed,
      .episodes = m.episodes(),
      .env_steps = global_step_,
      .gradient_updates = gradient_updates_,
      .wall_s = wall,
      .steps_per_s = wall > 0 ? static_cast<double>(global_step_) / wall : 0,
      .parameters = policy_->parameters_per_member(),
      .feature_dim = replay_.feature_dim(),
      .replay_bytes = replay_.bytes() / k_,
      .population = k_,
      .score_window = c.score_window,
      .final_score = tail_mean(m.history.returns, static_cast<std::size_t>(c.score_window)),
      .final_eval = m.history.last_eval,
      .best_avg = m.history.best_avg > -1e299 ? std::optional(m.history.best_avg) : std::nullopt,
      .solve_threshold = c.solve.threshold,
      .solve_window = c.solve.window,
      .solved_at_episode = m.history.solved_at_episode,
      .diverged_at_step = m.diverged_at_step};
  atomic_write(m.dir / "summary.json", summary_json(s));
}

template <Environment Env>
void Trainer<Env>::checkpoint_all() {
  checkpoint_due_ = false;
  const double wall = wall_now();
  for (int64_t k = 0; k < k_; ++k) {
    Member& m = members_[k];
    if (!m.active) continue;
    m.curve->sync();
    m.eval->sync();
    const int64_t n = replay_.size();
    MemberCheckpoint c{.fingerprint = m.spec.fingerprint,
                       .global_step = global_step_,
                       .gradient_updates = gradient_updates_,
                       .adam_steps = adam_->steps(),
                       .policy = policy_flat_->data()[k],
                       .target = target_flat_->data()[k],
                       .adam_m = adam_->exp_avg()[k],
                       .adam_v = adam_->exp_avg_sq()[k],
                       .replay_size = n,
                       .replay_position = replay_.position(),
                       .replay_phi = replay_.phi()[k].narrow(0, 0, n),
                       .replay_next_phi = replay_.next_phi()[k].narrow(0, 0, n),
                       .replay_action = replay_.action()[k].narrow(0, 0, n),
                       .replay_reward = replay_.reward()[k].narrow(0, 0, n),
                       .replay_terminated = replay_.terminated()[k].narrow(0, 0, n),
                       .rng = {m.reset_rng.state(), m.explore_rng.state(), replay_rngs_[k].state(),
                               m.eval_rng.state()},
                       .env_state = std::vector<double>(m.env.state().begin(), m.env.state().end()),
                       .env_elapsed = m.env.elapsed_steps(),
                       .obs = std::vector<float>(m.obs.begin(), m.obs.end()),
                       .phi = m.phi,
                       .height = m.height,
                       .episode = m.episode,
                       .history = m.history,
                       .curve_bytes = m.curve->bytes(),
                       .eval_bytes = m.eval->bytes()};
    c.history.wall_s += wall;
    save_checkpoint(m.dir, c);
  }
}

template <Environment Env>
void Trainer<Env>::restore(int64_t k, const MemberCheckpoint& c) {
  Member& m = members_[k];
  if (c.fingerprint != m.spec.fingerprint) {
    throw std::runtime_error(fmt::format(
        "{}: the checkpoint was made with a different config; start over with --overwrite or "
        "use the config.yaml saved in the run folder",
        m.dir.string()));
  }
  const int64_t n = c.replay_size;
  if (c.policy.numel() != policy_flat_->per_member() || c.replay_phi.size(0) != n ||
      (n > 0 && c.replay_phi.size(1) != replay_.feature_dim()) ||
      c.env_state.size() != std::tuple_size_v<typename Env::State> ||
      c.phi.size() != static_cast<std::size_t>(replay_.feature_dim())) {
    throw std::runtime_error(
        fmt::format("{}: checkpoint does not match this network", m.dir.string()));
  }
  torch::NoGradGuard no_grad;
  policy_flat_->data()[k].copy_(c.policy);
  target_flat_->data()[k].copy_(c.target);
  adam_->exp_avg()[k].copy_(c.adam_m);
  adam_->exp_avg_sq()[k].copy_(c.adam_v);
  adam_->set_steps(c.adam_steps);
  gradient_updates_ = c.gradient_updates;
  if (n > 0) {
    replay_.phi()[k].narrow(0, 0, n).copy_(c.replay_phi);
    replay_.next_phi()[k].narrow(0, 0, n).copy_(c.replay_next_phi);
    replay_.action()[k].narrow(0, 0, n).copy_(c.replay_action);
    replay_.reward()[k].narrow(0, 0, n).copy_(c.replay_reward);
    replay_.terminated()[k].narrow(0, 0, n).copy_(c.replay_terminated);
  }
  replay_.set_cursor(n, c.replay_position);
  m.reset_rng.set_state(c.rng[0]);
  m.explore_rng.set_state(c.rng[1]);
  replay_rngs_[k].set_state(c.rng[2]);
  m.eval_rng.set_state(c.rng[3]);
  typename Env::State s{};
  std::copy(c.env_state.begin(), c.env_state.end(), s.begin());
  m.env.set_state(s, static_cast<int>(c.env_elapsed));
  std::copy(c.obs.begin(), c.obs.end(), m.obs.begin());
  m.phi_next = c.phi;
  adopt_features({k});
  m.height = c.height;
  m.episode = c.episode;
  m.history = c.history;
  m.curve.emplace(m.dir / "curve.csv", kCurveHeader, c.curve_bytes);
  m.eval.emplace(m.dir / "eval.csv", kEvalHeader, c.eval_bytes);
}

template <Environment Env>
double Trainer<Env>::wall_now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

template <Environment Env>
ProgressSnapshot Trainer<Env>::snapshot() const {
  const auto& c = config();
  ProgressSnapshot s;
  int64_t min_ep = std::numeric_limits<int64_t>::max();
  double avg = 0;
  int active = 0;
  for (const Member& m : members_) {
    if (!m.active) continue;
    ++active;
    min_ep = std::min(min_ep, m.episodes());
    avg += m.history.returns.empty() ? 0.0 : tail_mean(m.history.returns, 100);
  }
  s.members = static_cast<int>(k_);
  s.episodes = active > 0 ? min_ep : 0;
  s.avg_return = active > 0 ? avg / active : 0;
  s.env_steps = global_step_;
  s.epsilon = epsilon(global_step_);
  const double wall = wall_now();
  s.steps_per_s = wall > 0 ? static_cast<double>(global_step_ - start_step_) / wall : 0;
  double remaining = -1;
  if (c.budget.steps > 0) remaining = static_cast<double>(c.budget.steps - global_step_);
  if (c.budget.episodes > 0 && s.episodes > 0) {
    const double per_episode = static_cast<double>(global_step_) / static_cast<double>(s.episodes);
    const double by_ep = per_episode * static_cast<double>(c.budget.episodes - s.episodes);
    remaining = remaining < 0 ? by_ep : std::min(remaining, by_ep);
  }
  s.eta_s = remaining >= 0 && s.steps_per_s > 0 ? remaining / s.steps_per_s : -1;
  return s;
}

template <Environment Env>
TrainResult Trainer<Env>::run() {
  start_ = std::chrono::steady_clock::now();
  start_step_ = global_step_;
  StopRequest::install();
  bool interrupted = false;
  while (any_active()) {
    iterate();
    if (StopRequest::requested()) {
      interrupted = true;
      break;
    }
    if (checkpoint_due_) checkpoint_all();
    progress_.update(snapshot());
  }
  if (interrupted) {
    checkpoint_all();
    for (auto& m : members_) {
      if (m.active)
        finish_member(m, RunStatus::kInterrupted,
                      fmt::format("signal {} at env step {}; rerun with --resume",
                                  StopRequest::signal_number(), global_step_));
    }
  }
  TrainResult result;
  result.wall_s = wall_now();
  for (const Member& m : members_) {
    const auto& c = m.spec.config;
    result.members.push_back(MemberResult{
        .run_dir = m.dir.string(),
        .status = m.status,
        .message = m.message,
        .episodes = m.episodes(),
        .env_steps = m.env_steps,
        .final_score = tail_mean(m.history.returns, static_cast<std::size_t>(c.score_window)),
        .final_eval = m.history.last_eval,
        .solved_at_episode = m.history.solved_at_episode});
  }
  progress_.finish(fmt::format("{} after {} env steps, {}", interrupted ? "interrupted" : "done",
                               global_step_, format_duration(result.wall_s)));
  return result;
}

}  // namespace chdqn
