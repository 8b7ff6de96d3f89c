// The DQN engine ([DQN]): Adam arithmetic, replay memory, the time-limit rule on hand-made
// environments whose targets are known, reward shaping, determinism, population invariance,
// divergence, and training from the command line.
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include <torch/torch.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "config/yaml_config.h"
#include "core/runtime.h"
#include "dqn/dqn_state.h"
#include "dqn/network_options.h"
#include "dqn/train.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

namespace {

// A counter: the state is the elapsed step count, reward +1 per step, terminated at step
// TerminateAt (0: never), truncated at step Limit; height() = state, for shaping tests.
template <int TerminateAt, int Limit>
class CounterEnv {
 public:
  using State = std::array<double, 1>;
  using Obs = std::array<float, 1>;
  static constexpr std::array<float, 1> kLow = {0.0F};
  static constexpr std::array<float, 1> kHigh = {100.0F};
  static constexpr EnvSpec kSpec{.id = "Counter",
                                 .obs_dim = 1,
                                 .num_actions = 2,
                                 .max_episode_steps = Limit,
                                 .obs_low = kLow,
                                 .obs_high = kHigh,
                                 .reward_threshold = 0};
  Obs reset(Rng& /*rng*/) {
    state_ = {0.0};
    clock_.restart();
    return observation();
  }
  StepResult<1> step(int action) {
    if (action < 0 || action > 1) throw_bad_action(kSpec.id, action, 2);
    clock_.check_can_step(kSpec.id);
    state_[0] += 1;
    const bool terminated = TerminateAt > 0 && state_[0] == TerminateAt;
    const bool truncated = clock_.tick(terminated, Limit);
    return {observation(), 1.0, terminated, truncated};
  }
  void set_state(const State& s, int elapsed = 0) {
    state_ = s;
    clock_.restart(elapsed);
  }
  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const { return {static_cast<float>(state_[0])}; }
  int num_actions() const { return kSpec.num_actions; }
  double height() const { return state_[0]; }

 private:
  State state_{};
  EpisodeClock clock_;
};

RunConfig counter_config(const fs::path& out) {
  RunConfig c;
  c.env = "Counter";
  c.out_dir = out.string();
  c.run_name = "counter";
  c.network.hidden = {8};
  c.normalizer = {{0.0}, {100.0}};
  c.dqn.learning_starts = 1000000;  // never train: only look at what is stored
  c.dqn.replay_capacity = 64;
  c.dqn.batch_size = 4;
  c.budget.steps = 1000;
  c.evaluation.episodes = 0;
  return c;
}

// Records what the run-management room would get from the algorithm.
struct Recorder final : StepObserver {
  std::vector<EpisodeEnd> episodes;
  std::vector<std::string> diverged_because;
  void diverged(int64_t /*k*/, const std::string& why) override { diverged_because.push_back(why); }
  bool episode_ended(int64_t /*k*/, const EpisodeEnd& e) override {
    episodes.push_back(e);
    return true;
  }
};

// The algorithm alone on a hand-made environment: no run folder, no files.
template <class Env>
struct Bare {
  explicit Bare(const RunConfig& c) : dqn(c, {c.seed}) { dqn.start({0}); }
  void steps(int n) {
    for (int i = 0; i < n; ++i) dqn.step(recorder);
  }
  Dqn<Env> dqn;
  Recorder recorder;
};

// The stored transitions 0..n-1 of member 0 as a batch.
ReplayBatch stored(ReplayMemory& r, int64_t n) {
  return {r.phi().narrow(1, 0, n), r.action().narrow(1, 0, n), r.reward().narrow(1, 0, n),
          r.next_phi().narrow(1, 0, n), r.terminated().narrow(1, 0, n)};
}

RunConfig cartpole(const fs::path& out, const std::string& model = "mlp") {
  RunConfig c = load_run_config(fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/cartpole.yaml");
  c.out_dir = out.string();
  c.run_name = "{model}/seed{seed}";
  apply_model_label(c.network, model);
  c.budget = {.episodes = 0, .steps = 3000};
  c.dqn.learning_starts = 500;
  c.evaluation = {.every_episodes = 20, .episodes = 3};
  c.checkpoint.every_episodes = 10;
  return c;
}

}  // namespace

TEST_CASE("FlatAdam computes exactly what torch::optim::Adam does", "[dqn][adam]") {
  set_compute_threads(1);  // the fused step is used with one LibTorch thread
  torch::manual_seed(0);
  QNetwork a(QNetworkOptions(4, 2).hidden({16, 16}));
  auto b = std::dynamic_pointer_cast<QNetworkImpl>(a->clone());
  torch::optim::Adam reference(b->parameters(), torch::optim::AdamOptions(3e-3));
  FlatParameters flat(*a, 1, true);
  FlatAdam adam(flat, {.lr = 3e-3});
  for (int step = 0; step < 25; ++step) {
    const auto x = torch::randn({32, 4});
    const auto y = torch::randn({32, 2});
    flat.zero_grad();
    (a->forward(x) - y).square().mean().backward();
    adam.step();
    reference.zero_grad();
    (b->forward(x) - y).square().mean().backward();
    reference.step();
  }
  if (__builtin_cpu_supports("avx512f")) CHECK(adam.fused());  // the fused pass was checked
  const auto pa = a->parameters();
  const auto pb = b->parameters();
  for (std::size_t i = 0; i < pa.size(); ++i) CHECK(torch::equal(pa[i], pb[i]));
}

TEST_CASE("FlatParameters: parameters are views of one buffer, gradients accumulate into it",
          "[dqn][flat]") {
  QNetwork q(QNetworkOptions(3, 2).hidden({5}).population(2));
  const auto x = torch::randn({2, 4, 3});
  const auto before = q->forward(x).detach().clone();
  FlatParameters flat(*q, 2, true);
  CHECK(flat.per_member() == (3 * 5 + 5 + 5 * 2 + 2));
  CHECK(torch::equal(q->forward(x), before));  // moving into the buffer changes nothing
  q->forward(x).sum().backward();
  CHECK(flat.grad().abs().sum().item<float>() > 0);
  {
    torch::NoGradGuard no_grad;
    flat.data()[1].zero_();  // member 1's network now outputs 0; member 0 is untouched
  }
  const auto after = q->forward(x).detach();
  CHECK(torch::equal(after[0], before[0]));
  CHECK(after[1].abs().sum().item<float>() == 0.0F);
}

TEST_CASE("ReplayMemory: ring buffer, per-member uniform sampling", "[dqn][replay]") {
  ReplayMemory r(2, 3, 2, 5000);
  for (int t = 0; t < 5; ++t) {  // wraps after 3
    for (int k = 0; k < 2; ++k) {
      const float phi[2] = {static_cast<float>(t), static_cast<float>(k)};
      const float next[2] = {static_cast<float>(t + 1), static_cast<float>(k)};
      r.store(k, phi, t % 2, static_cast<float>(10 * t + k), next, t == 4);
    }
    r.advance();
  }
  CHECK(r.size() == 3);
  CHECK(r.position() == 2);
  std::vector<Rng> rngs = {Rng(1), Rng(2)};
  const ReplayBatch& b = r.sample(rngs);
  std::set<float> seen;
  for (int64_t i = 0; i < 5000; ++i) {
    const float t = b.phi[0][i][0].item<float>();
    seen.insert(t);
    CHECK(b.reward[0][i].item<float>() == 10 * t);  // rows stay together
    CHECK(b.next_phi[0][i][0].item<float>() == t + 1);
    CHECK(b.terminated[0][i].item<bool>() == (t == 4));
    CHECK(b.phi[1][i][1].item<float>() == 1.0F);  // member 1 samples its own memory
  }
  CHECK(seen == std::set<float>{2, 3, 4});  // t = 0, 1 were overwritten
  CHECK(r.bytes() == 2 * 3 * (2 * 2 * 4 + 8 + 4 + 1));
}

TEST_CASE("time limits: truncation bootstraps, termination does not", "[dqn][time_limit]") {
  test::TempDir tmp;
  const double gamma = 0.99;
  SECTION("truncated at step 3, never terminated: y = r + gamma max Q-(s')") {
    Bare<CounterEnv<0, 3>> t(counter_config(tmp.path()));
    t.steps(3);
    const ReplayBatch b = stored(t.dqn.replay(), 3);
    CHECK_FALSE(b.terminated.any().item<bool>());
    const auto y = t.dqn.td_targets(b);
    torch::NoGradGuard no_grad;
    const auto next_max = std::get<0>(t.dqn.target()->head(b.next_phi).max(2));
    CHECK(torch::equal(y, b.reward + gamma * next_max));
    CHECK(y[0][2].item<float>() != 1.0F);
    CHECK(b.next_phi[0][2][0].item<float>() == 3.0F);  // the real final state, not a reset
  }
  SECTION("terminated on the time-limit step (both flags): y = r") {
    Bare<CounterEnv<3, 3>> t(counter_config(tmp.path()));
    t.steps(3);
    const ReplayBatch b = stored(t.dqn.replay(), 3);
    CHECK(b.terminated[0][2].item<bool>());
    CHECK_FALSE(b.terminated[0][1].item<bool>());
    const auto y = t.dqn.td_targets(b);
    CHECK(y[0][2].item<float>() == 1.0F);
    CHECK(y[0][1].item<float>() != 1.0F);
  }
  SECTION("terminated before the limit: y = r") {
    Bare<CounterEnv<2, 5>> t(counter_config(tmp.path()));
    t.steps(4);  // two episodes of 2 steps
    const ReplayBatch b = stored(t.dqn.replay(), 4);
    CHECK(torch::equal(b.terminated[0], torch::tensor({false, true, false, true})));
    const auto y = t.dqn.td_targets(b);
    CHECK(y[0][1].item<float>() == 1.0F);
    CHECK(y[0][3].item<float>() == 1.0F);
  }
}

TEST_CASE("reward shaping: stored rewards, logged returns", "[dqn][shaping]") {
  test::TempDir tmp;
  RunConfig c = counter_config(tmp.path());
  c.budget.steps = 4;
  SECTION("height_bonus: r + coef * h(s')") {
    c.reward_shaping = {.kind = ShapingKind::kHeightBonus, .coef = 0.5};
    Bare<CounterEnv<0, 4>> t(c);
    t.steps(4);
    const auto r = t.dqn.replay().reward()[0];
    for (int i = 0; i < 4; ++i) CHECK(r[i].item<float>() == Approx(1.0 + 0.5 * (i + 1)));
    REQUIRE(t.recorder.episodes.size() == 1);
    CHECK(t.recorder.episodes[0].ret == 4);         // the logged return is unshaped
    CHECK(t.recorder.episodes[0].shaped_ret == 9);  // 4 + 0.5 (1 + 2 + 3 + 4)
    CHECK(t.recorder.episodes[0].length == 4);
  }
  SECTION("potential: r + gamma Phi(s') - Phi(s), Phi(terminal) = 0") {
    c.reward_shaping = {.kind = ShapingKind::kPotential, .coef = 0.5};
    Bare<CounterEnv<4, 10>> t(c);
    t.steps(4);
    const auto r = t.dqn.replay().reward()[0];
    for (int i = 0; i < 3; ++i) {
      CHECK(r[i].item<float>() == Approx(1.0 + 0.99 * 0.5 * (i + 1) - 0.5 * i));
    }
    CHECK(r[3].item<float>() == Approx(1.0 + 0.0 - 0.5 * 3));  // terminal: Phi(s') = 0
    REQUIRE(t.recorder.episodes.size() == 1);
    CHECK(t.recorder.episodes[0].ret == 4);
  }
}

TEST_CASE("same config and seed give byte-identical curves; another seed does not",
          "[dqn][determinism]") {
  test::TempDir a, b, c;
  const auto run = [](const RunConfig& cfg) { return train({make_member(cfg)}, {.quiet = true}); };
  RunConfig ca = cartpole(a.path(), "cheb4");
  RunConfig cc = cartpole(c.path(), "cheb4");
  cc.seed = 1;
  REQUIRE(run(ca).all_completed());
  REQUIRE(run(cartpole(b.path(), "cheb4")).all_completed());
  REQUIRE(run(cc).all_completed());
  const auto curve = [](const test::TempDir& d, int seed) {
    return test::without_last_column(
        test::slurp(d.path() / fmt::format("cheb4/seed{}/curve.csv", seed)));
  };
  CHECK(curve(a, 0) == curve(b, 0));
  CHECK(curve(a, 0).size() > 200);
  CHECK(curve(a, 0) != curve(c, 1));
  CHECK(test::without_last_column(test::slurp(a.path() / "cheb4/seed0/eval.csv")) ==
        test::without_last_column(test::slurp(b.path() / "cheb4/seed0/eval.csv")));
}

TEST_CASE("a member's curve does not depend on the population it ran in", "[dqn][population]") {
  const std::string model = GENERATE("mlp", "cheb4");
  CAPTURE(model);
  test::TempDir pop, solo;
  std::vector<MemberSpec> members;
  for (uint64_t s : {0, 1, 2}) {
    RunConfig c = cartpole(pop.path(), model);
    c.seed = s;
    members.push_back(make_member(c));
  }
  REQUIRE(train(members, {.quiet = true}).all_completed());
  RunConfig one = cartpole(solo.path(), model);
  one.seed = 1;
  REQUIRE(train({make_member(one)}, {.quiet = true}).all_completed());
  for (const char* file : {"curve.csv", "eval.csv"}) {
    const auto p = test::without_last_column(test::slurp(pop.path() / model / "seed1" / file));
    const auto s = test::without_last_column(test::slurp(solo.path() / model / "seed1" / file));
    CHECK(p == s);
    CHECK(p.size() > 50);
  }
}

TEST_CASE("every network variant trains, and its members do not depend on the population",
          "[dqn][population][variants]") {
  // The ablation controls go through the same trainer as mlp and cheb<N>: feature sizes,
  // replay rows and parameter counts must follow the variant (fourier_coupled: 625 features).
  const std::string variant = GENERATE("mlp_norm", "mlp_wide", "fourier", "fourier_coupled");
  CAPTURE(variant);
  const auto config = [&](const fs::path& out, uint64_t seed) {
    RunConfig c = cartpole(out, "cheb4");
    c.network.model = variant;
    c.network.basis = variant.starts_with("fourier") ? variant : std::string(kNoBasis);
    c.network.normalize_input = variant == "mlp_norm";
    c.network.match_chebyshev_parameters = variant == "mlp_wide";
    c.budget = {.episodes = 0, .steps = 1500};
    c.seed = seed;
    return c;
  };
  test::TempDir pop, solo;
  REQUIRE(train({make_member(config(pop.path(), 0)), make_member(config(pop.path(), 1))},
                {.quiet = true})
              .all_completed());
  REQUIRE(train({make_member(config(solo.path(), 1))}, {.quiet = true}).all_completed());
  const auto p = test::without_last_column(test::slurp(pop.path() / variant / "seed1/curve.csv"));
  CHECK(p == test::without_last_column(test::slurp(solo.path() / variant / "seed1/curve.csv")));
  CHECK(p.size() > 50);
  const auto summary =
      nlohmann::json::parse(test::slurp(solo.path() / variant / "seed1/summary.json"));
  const RunConfig solo_config = config(solo.path(), 1);
  QNetwork net(network_options(solo_config, env_spec(solo_config.env), 1));
  CHECK(summary.at("feature_dim") == net->feature_dim());
  CHECK(summary.at("parameters") == net->parameters_per_member());
  const std::map<std::string, int64_t> expected_params = {
      {"mlp_norm", 4610}, {"mlp_wide", 5611}, {"fourier", 5634}, {"fourier_coupled", 44354}};
  CHECK(summary.at("parameters") == expected_params.at(variant));
}

TEST_CASE("fixed-step greedy evaluation: one row per point, whatever the population",
          "[dqn][eval][population]") {
  // The v2 protocol's primary metric: evaluation points at every multiple of every_steps (the
  // last at the budget, not repeated by the final evaluation), each on a stream of its own.
  const auto config = [](const fs::path& out, uint64_t seed) {
    RunConfig c = cartpole(out, "cheb4");
    c.evaluation = {.every_episodes = 0, .every_steps = 1000, .episodes = 4};
    c.seed = seed;
    return c;
  };
  test::TempDir pop, solo;
  REQUIRE(train({make_member(config(pop.path(), 0)), make_member(config(pop.path(), 1)),
                 make_member(config(pop.path(), 2))},
                {.quiet = true})
              .all_completed());
  REQUIRE(train({make_member(config(solo.path(), 1))}, {.quiet = true}).all_completed());
  const auto eval = test::without_last_column(test::slurp(pop.path() / "cheb4/seed1/eval.csv"));
  CHECK(eval == test::without_last_column(test::slurp(solo.path() / "cheb4/seed1/eval.csv")));
  const auto rows = test::lines_of(eval);
  REQUIRE(rows.size() == 4);  // header + 1000, 2000, 3000
  for (int i = 1; i <= 3; ++i) {
    CAPTURE(rows[i]);
    CHECK(rows[i].find(fmt::format(",{},", 1000 * i)) != std::string::npos);
    CHECK(rows[i].substr(rows[i].rfind(',') + 1) == "4");  // eval_episodes
  }
  const auto summary = nlohmann::json::parse(test::slurp(pop.path() / "cheb4/seed1/summary.json"));
  CHECK(summary.at("status") == "completed");
}

TEST_CASE("Pendulum trains on its torque levels: the network has one output per level",
          "[dqn][pendulum]") {
  test::TempDir tmp;
  RunConfig c = load_run_config(fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/pendulum.yaml");
  c.out_dir = tmp.path().string();
  c.run_name = "{model}/seed{seed}";
  c.pendulum.torque_levels = {-2.0, 0.5, 2.0};
  c.budget = {.episodes = 0, .steps = 1400};
  c.dqn.learning_starts = 500;
  c.evaluation = {.every_episodes = 0, .every_steps = 700, .episodes = 2};
  REQUIRE(train({make_member(c)}, {.quiet = true}).all_completed());
  const fs::path run = tmp.path() / "mlp/seed0";
  const auto summary = nlohmann::json::parse(test::slurp(run / "summary.json"));
  CHECK(summary.at("parameters") == (3 * 64 + 64) + (64 * 64 + 64) + (64 * 3 + 3));
  CHECK(test::slurp(run / "config.yaml").find("torque_levels: [-2, 0.5, 2]") != std::string::npos);
  const auto curve = test::lines_of(test::slurp(run / "curve.csv"));
  REQUIRE(curve.size() == 1 + 7);  // 200-step episodes, truncated (Pendulum never terminates)
  CHECK(curve.back().find(",200,") != std::string::npos);
  CHECK(curve.back().find(",,") == std::string::npos);  // mean_loss and mean_q past learning_starts
  CHECK(test::lines_of(test::slurp(run / "eval.csv")).size() == 1 + 2);
  // Back from its config.yaml, the run is the same run.
  CHECK(load_run_config(run / "config.yaml").pendulum.torque_levels == c.pendulum.torque_levels);
}

TEST_CASE("a non-finite loss stops the member as diverged and keeps its CSV", "[dqn][divergence]") {
  test::TempDir tmp;
  RunConfig c = cartpole(tmp.path());
  c.dqn.learning_rate = 1e30;  // Adam moves every weight by ~1e30 per step
  const TrainResult r = train({make_member(c)}, {.quiet = true});
  REQUIRE(r.members.size() == 1);
  CHECK(r.members[0].status == RunStatus::kDiverged);
  const std::string summary = test::slurp(tmp.path() / "mlp/seed0/summary.json");
  CHECK_THAT(summary, Catch::Contains("\"status\": \"diverged\""));
  CHECK_THAT(summary, Catch::Contains("\"diverged_at_step\": 50"));  // learning starts at 500
  CHECK(fs::exists(tmp.path() / "mlp/seed0/curve.csv"));
  CHECK_FALSE(fs::exists(tmp.path() / "mlp/seed0/checkpoint.pt"));
}

TEST_CASE("chdqn train: runs, refuses to clobber, and is skipped once complete", "[dqn][cli]") {
  test::TempDir tmp;
  const std::string cfg = fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/cartpole.yaml";
  const std::string args =
      "train --config " + cfg + " --out " + (tmp / "r") +
      " --set budget.episodes=0 --set budget.steps=1500 --set dqn.learning_starts=200 --quiet";
  std::string out;
  CHECK(test::run_cli(args, &out) == 0);
  const fs::path dir = tmp.path() / "r/cartpole/mlp/seed0";
  for (const char* f : {"config.yaml", "curve.csv", "eval.csv", "summary.json", "model.pt"}) {
    CAPTURE(f);
    CHECK(fs::exists(dir / f));
  }
  CHECK_THAT(test::slurp(dir / "summary.json"), Catch::Contains("\"status\": \"completed\""));
  CHECK_THAT(test::slurp(dir / "curve.csv"),
             Catch::StartsWith("episode,env_steps,return,shaped_return,length,epsilon,mean_loss,"
                               "mean_q,clamp_fraction,wall_s\n"));
  const std::string before = test::slurp(dir / "curve.csv");
  CHECK(test::run_cli(args, &out) == 2);
  CHECK_THAT(out, Catch::Contains("already holds a run (completed); pass --resume"));
  CHECK(test::run_cli(args + " --resume", &out) == 0);
  CHECK_THAT(out, Catch::Contains("skipped (already completed)"));
  CHECK(test::slurp(dir / "curve.csv") == before);
  // The resolved config is a valid config that gives the same run.
  const RunConfig resolved = load_run_config((dir / "config.yaml").string());
  CHECK(resolved.budget.steps == 1500);
}

TEST_CASE("it learns: Ch-DQN N=4 and the MLP reach a 20-episode average of 150 on CartPole",
          "[dqn][learning]") {
  // Asserts learning, not an exact curve: the best 20-episode training average within a
  // 30,000-step budget (about 10 s per model on one core).
  const std::string model = GENERATE("cheb4", "mlp");
  CAPTURE(model);
  test::TempDir tmp;
  RunConfig c = cartpole(tmp.path(), model);
  c.seed = 1;
  c.budget = {.episodes = 0, .steps = 30000};
  c.dqn.learning_starts = 1000;
  c.evaluation = {.every_episodes = 0, .episodes = 0};
  const TrainResult r = train({make_member(c)}, {.quiet = true});
  REQUIRE(r.all_completed());
  std::stringstream csv(test::slurp(tmp.path() / model / "seed1/curve.csv"));
  std::string line;
  std::getline(csv, line);  // header
  std::vector<double> returns;
  while (std::getline(csv, line)) {
    const auto a = line.find(',', line.find(',') + 1);
    returns.push_back(std::stod(line.substr(a + 1, line.find(',', a + 1) - a - 1)));
  }
  double best = 0;
  for (std::size_t i = 20; i <= returns.size(); ++i) {
    double s = 0;
    for (std::size_t j = i - 20; j < i; ++j) s += returns[j];
    best = std::max(best, s / 20);
  }
  CAPTURE(returns.size(), best);
  CHECK(best >= 150.0);
}

TEST_CASE("chdqn bench runs and reports the BLAS it loaded (not a timing test)",
          "[dqn][cli][bench]") {
  std::string out;
  CHECK(test::run_cli("bench --quick --envs", &out) == 0);
  CHECK_THAT(out, Catch::Contains("blas ") && Catch::Contains("torch_threads=1"));
  for (const char* env : {"CartPole-v1", "MountainCar-v0", "Acrobot-v1"}) {
    CHECK_THAT(out, Catch::Contains(std::string("env_steps_per_s ") + env + " - K=1 "));
  }
}
