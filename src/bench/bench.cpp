#include "bench/bench.h"

#include <unistd.h>
#include <chrono>

#include <filesystem>
#include <numeric>

#include <fmt/format.h>

#include <torch/torch.h>

#include "dqn/dqn.h"
#include "dqn/flat_adam.h"
#include "dqn/train.h"
#include "envs/registry.h"

namespace chdqn {

RunConfig bench_config(const std::string& env, const std::string& model,
                       const std::filesystem::path& dir) {
  RunConfig c = default_run_config(env);
  c.out_dir = dir.string();
  c.run_name = "{env}/{model}/seed{seed}";
  apply_model_label(c.network, model);
  c.evaluation = {.every_episodes = 0, .episodes = 0};
  c.checkpoint.every_episodes = 0;
  c.dqn.learning_rate = 2.5e-4;
  c.exploration.decay_steps = 10000;
  return c;
}

std::vector<MemberSpec> members_of(const RunConfig& c, int population) {
  std::vector<MemberSpec> out;
  for (int k = 0; k < population; ++k) {
    RunConfig m = c;
    m.seed = static_cast<uint64_t>(k);
    out.push_back(MemberSpec{.config = m, .resolved_yaml = "", .fingerprint = ""});
  }
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

template <Environment E>
double env_steps_per_s(int64_t steps) {
  Rng reset(1, Stream::kEnvReset);
  Rng actions(1, Stream::kExploration);
  E env;
  env.reset(reset);
  double checksum = 0;
  const auto t0 = Clock::now();
  for (int64_t i = 0; i < steps; ++i) {
    const auto r = env.step(static_cast<int>(actions.uniform_int(env.num_actions())));
    checksum += r.obs[0];
    if (r.terminated || r.truncated) env.reset(reset);
  }
  const double s = seconds_since(t0);
  if (checksum == 12345.678) fmt::print("");  // keep the loop
  return static_cast<double>(steps) / s;
}

// Steps a population with no run around it: every episode end continues.
class Continue final : public StepObserver {
  void diverged(int64_t /*k*/, const std::string& /*why*/) override {}
  bool episode_ended(int64_t /*k*/, const EpisodeEnd& /*e*/) override { return true; }
};

// Microseconds per population gradient step (sample + target forward + forward + backward +
// Adam), after filling the replay memory with 2,000 env steps.
template <Environment E>
double update_us(const RunConfig& c, int population, int reps) {
  RunConfig cfg = c;
  cfg.dqn.learning_starts = 1 << 30;  // step() only collects
  std::vector<uint64_t> seeds;
  for (int k = 0; k < population; ++k) seeds.push_back(static_cast<uint64_t>(k));
  Dqn<E> dqn(cfg, seeds);
  std::vector<int64_t> all(seeds.size());
  std::iota(all.begin(), all.end(), 0);
  dqn.start(all);
  Continue observer;
  for (int i = 0; i < 2000; ++i) dqn.step(observer);
  for (int i = 0; i < 50; ++i) dqn.train_step();  // warm up
  const auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) dqn.train_step();
  return seconds_since(t0) / reps * 1e6;
}

template <class F>
double time_us(int reps, F&& f) {
  for (int i = 0; i < std::max(1, reps / 10); ++i) f();  // warm up
  const auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) f();
  return seconds_since(t0) / reps * 1e6;
}

// One Adam step over the CartPole networks: torch::optim::Adam (a handful of ops per parameter
// tensor) vs FlatAdam (the same arithmetic on one flat buffer).
void adam_levers(const std::function<void(const BenchResult&)>& report, int reps) {
  for (const char* model : {"mlp", "cheb4"}) {
    QNetworkOptions o(4, 2);
    if (std::string(model) == "cheb4") {
      o.basis(std::string(kChebyshev)).degree(4).low({-1, -1, -1, -1}).high({1, 1, 1, 1});
    }
    QNetwork a(o);
    auto b = std::dynamic_pointer_cast<QNetworkImpl>(a->clone());
    for (auto& p : b->parameters()) p.mutable_grad() = torch::randn_like(p);
    torch::optim::Adam per_tensor(b->parameters(), torch::optim::AdamOptions(1e-4));
    report({"adam_us", "CartPole-v1", std::string(model) + "/torch::optim::Adam", 1,
            time_us(reps, [&] { per_tensor.step(); })});
    FlatParameters flat(*a, 1, true);
    flat.grad().normal_();
    FlatAdam adam(flat, {.lr = 1e-4});
    report({"adam_us", "CartPole-v1", std::string(model) + "/FlatAdam", 1,
            time_us(reps, [&] { adam.step(); })});
  }
}

// Chebyshev features (N = 4, with the clamp count): per minibatch (phi(s) and phi(s') of 64
// sampled states, every gradient step) vs once per env step (one observation).
void feature_levers(const std::function<void(const BenchResult&)>& report, int reps) {
  QNetwork q(QNetworkOptions(4, 2)
                 .basis(std::string(kChebyshev))
                 .degree(4)
                 .low({-2.4, -3, -0.21, -3.5})
                 .high({2.4, 3, 0.21, 3.5}));
  torch::InferenceMode guard;
  const auto batch = torch::randn({1, 64, 4});
  const auto one = torch::randn({1, 1, 4});
  report({"features_us", "CartPole-v1", "cheb4/per_minibatch(2x64)", 1, time_us(reps, [&] {
            q->features(batch);
            q->features(batch);
          })});
  report({"features_us", "CartPole-v1", "cheb4/per_env_step(1)", 1,
          time_us(reps, [&] { q->features_with_stats(one); })});
}

}  // namespace

void run_benchmarks(const BenchOptions& o, const std::function<void(const BenchResult&)>& report) {
  const std::filesystem::path dir =
      std::filesystem::path(o.scratch_dir) / fmt::format("chdqn-bench-{}", ::getpid());
  if (o.envs) {
    for (const auto id : kEnvIds) {
      const double v =
          visit_env(id, [&]<Environment E>() { return env_steps_per_s<E>(o.env_steps); });
      report({"env_steps_per_s", std::string(id), "-", 1, v});
    }
  }
  if (o.updates) {
    for (const auto id : kEnvIds) {
      for (const char* model : {"mlp", "cheb4", "cheb6", "cheb8"}) {
        const RunConfig c = bench_config(std::string(id), model, dir);
        const double us =
            visit_env(id, [&]<Environment E>() { return update_us<E>(c, 1, o.update_reps); });
        report({"update_us", std::string(id), model, 1, us});
        std::filesystem::remove_all(dir);
      }
    }
  }
  if (o.end_to_end) {
    for (const char* model : {"mlp", "cheb4"}) {
      RunConfig c = bench_config("CartPole-v1", model, dir);
      c.budget.steps = o.e2e_steps;
      const TrainResult r = train({MemberSpec{.config = c, .resolved_yaml = "", .fingerprint = ""}},
                                  TrainOptions{.overwrite = true, .quiet = true});
      report({"train_sps", "CartPole-v1", model, 1, static_cast<double>(o.e2e_steps) / r.wall_s});
      std::filesystem::remove_all(dir);
    }
  }
  if (o.population) {
    for (const int k : o.populations) {
      for (const auto impl : {NetworkImplementation::kReference, NetworkImplementation::kFast}) {
        RunConfig c = bench_config("CartPole-v1", "cheb4", dir);
        c.network.implementation = impl;
        const int reps = std::max(50, o.update_reps / std::max(1, k / 4));
        const double us = update_us<CartPole>(c, k, reps);
        report({"agent_updates_per_s", "CartPole-v1", "cheb4/" + to_string(impl), k, k / us * 1e6});
        std::filesystem::remove_all(dir);
      }
    }
  }
  if (o.levers) {
    adam_levers(report, o.update_reps * 5);
    feature_levers(report, o.update_reps * 5);
  }
  if (o.network || o.network_e2e) network_benchmarks(o, dir, report);
  std::filesystem::remove_all(dir);
}

}  // namespace chdqn
