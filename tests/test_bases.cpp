// What every registered feature basis (nets/basis.h, nets/bases/) must do, checked for each one
// the registry lists - a new basis gets these tests without a line of its own:
//   - its module's gradients (autograd) agree with finite differences, for z and for its own
//     parameters;
//   - the fast implementation computes exactly the reference's numbers: stored features (its
//     plain-loop kernel, if it has one), Q-values, TD maxima, losses and gradients;
//   - its parameter count (the spec's, the memory estimate's) is the built module's;
//   - per-member state: a member's draws do not depend on the population, clone() and model.pt
//     carry them;
//   - it trains: a few hundred steps on each registered environment, finite losses, through
//     `train()` as `chdqn train` runs it.
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "config/yaml_config.h"
#include "dqn/dqn_state.h"
#include "dqn/network_options.h"
#include "dqn/resources.h"
#include "dqn/train.h"
#include "envs/registry.h"
#include "nets/basis.h"
#include "nets/feature_layer.h"
#include "nets/q_network.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> registered_bases() {
  std::vector<std::string> names;
  for (const BasisSpec* b : bases()) names.emplace_back(b->name);
  return names;
}

// A CartPole config of `basis` at N = 4 (defaults for its keys), small hidden layers.
RunConfig cartpole_config(const std::string& basis, bool layer_norm = false) {
  RunConfig c = default_run_config("CartPole-v1");
  c.network.basis = basis;
  c.network.layer_norm = layer_norm;
  c.network.hidden = {16, 16};
  c.network.basis_values = canonical_basis_values(c);
  return c;
}

QNetwork network(const RunConfig& c, int64_t population, NetworkImplementation impl) {
  QNetworkOptions o = network_options(c, env_spec(c.env), population);
  o.implementation(impl);
  QNetwork q(o);
  std::vector<uint64_t> seeds;
  std::vector<Rng> rngs;
  for (int64_t k = 0; k < population; ++k) {
    seeds.push_back(10 + k);
    rngs.emplace_back(20 + k, Stream::kBasis);
  }
  q->initialize(seeds);
  q->initialize_basis(rngs);
  return q;
}

torch::Tensor cartpole_states(int64_t population, int64_t batch) {
  const auto scale = torch::tensor({3.0F, 4.0F, 0.3F, 4.5F});
  return (torch::rand({population, batch, 4}) * 2 - 1) * scale;
}

bool same(const torch::Tensor& a, const torch::Tensor& b) { return torch::equal(a, b); }

}  // namespace

TEST_CASE("every registered basis: a spec that describes its module", "[bases]") {
  const auto names = registered_bases();
  REQUIRE(names.size() >= 9);
  for (const auto& name : names) {
    CAPTURE(name);
    const BasisSpec& spec = basis_spec(name);
    CHECK(&spec == find_basis(name));
    CHECK_FALSE(spec.label.empty());
    CHECK_FALSE(spec.doc.empty());
    REQUIRE(spec.feature_count != nullptr);
    CHECK((spec.make_module == nullptr) == (spec.name == kNoBasis));
    CHECK((spec.make_module == nullptr || !spec.module_name.empty()));
    CHECK_FALSE((spec.first_hidden_layer && !spec.learned));
    for (const BasisKey& k : spec.keys) {
      const double d = key_default(k, 4);
      CHECK((k.lo_open ? d > k.lo : d >= k.lo));
      CHECK(d <= k.hi);
    }
  }
  // Labels are distinct, so a label names one basis.
  std::vector<std::string_view> labels;
  for (const BasisSpec* b : bases()) labels.push_back(b->label);
  std::sort(labels.begin(), labels.end());
  CHECK(std::adjacent_find(labels.begin(), labels.end()) == labels.end());
  CHECK_THROWS_WITH(basis_spec("hermite"),
                    Catch::Contains("unknown basis 'hermite'") && Catch::Contains(basis_names()));
}

TEST_CASE("every registered basis: autograd agrees with finite differences", "[bases]") {
  for (const BasisSpec* spec : bases()) {
    if (spec->make_module == nullptr) continue;
    CAPTURE(spec->name);
    const int64_t k_pop = 2, d = 3;
    const BasisArgs args = make_basis_args(*spec, d, 4, 5);
    BasisModule m = make_basis_module(*spec, {.basis = args, .population = k_pop});
    std::vector<Rng> rngs = {Rng(1, Stream::kBasis), Rng(2, Stream::kBasis)};
    m.layer->initialize(rngs);
    m.module->to(torch::kFloat64);
    auto z = (torch::rand({k_pop, 4, d}, torch::kFloat64) * 1.8 - 0.9).requires_grad_(true);
    const auto phi = m.layer->forward(z);
    REQUIRE(phi.size(-1) == spec->feature_count(args));
    const auto w = torch::randn_like(phi);
    const auto f = [&](const torch::Tensor& in) { return (m.layer->forward(in) * w).sum(); };
    std::vector<torch::Tensor> inputs = {z};
    for (const auto& p : m.module->parameters()) inputs.push_back(p);
    const auto grads = torch::autograd::grad({f(z)}, inputs);
    const double h = 1e-6;
    const auto check = [&](torch::Tensor t, const torch::Tensor& g) {
      torch::NoGradGuard no_grad;
      auto flat = t.view({-1});
      const auto gflat = g.reshape({-1});
      for (int64_t i = 0; i < std::min<int64_t>(flat.numel(), 40); ++i) {
        const double x0 = flat[i].item<double>();
        flat[i] = x0 + h;
        const double plus = f(z.detach()).item<double>();
        flat[i] = x0 - h;
        const double minus = f(z.detach()).item<double>();
        flat[i] = x0;
        CHECK(gflat[i].item<double>() ==
              Approx((plus - minus) / (2 * h)).epsilon(1e-5).margin(1e-6));
      }
    };
    {
      // z: perturb a detached copy the closure reads.
      torch::NoGradGuard no_grad;
      auto zz = z.detach().clone();
      const auto fz = [&](const torch::Tensor& in) { return (m.layer->forward(in) * w).sum(); };
      auto flat = zz.view({-1});
      const auto gz = grads[0].reshape({-1});
      for (int64_t i = 0; i < flat.numel(); ++i) {
        const double x0 = flat[i].item<double>();
        flat[i] = x0 + h;
        const double plus = fz(zz).item<double>();
        flat[i] = x0 - h;
        const double minus = fz(zz).item<double>();
        flat[i] = x0;
        CHECK(gz[i].item<double>() == Approx((plus - minus) / (2 * h)).epsilon(1e-5).margin(1e-6));
      }
    }
    auto params = m.module->parameters();
    CHECK(params.empty() != spec->learned);
    for (std::size_t p = 0; p < params.size(); ++p) check(params[p], grads[p + 1]);
  }
}

TEST_CASE("every registered basis: the fast implementation computes the reference's numbers",
          "[bases][fast]") {
  for (const std::string& name : registered_bases()) {
    for (const bool ln : {false, true}) {
      CAPTURE(name, ln);
      const RunConfig c = cartpole_config(name, ln);
      const int64_t k_pop = 3;
      QNetwork ref = network(c, k_pop, NetworkImplementation::kReference);
      QNetwork fast = network(c, k_pop, NetworkImplementation::kFast);
      const auto obs = cartpole_states(k_pop, 64);
      const FeatureBatch r = ref->features_with_stats(obs);
      FeatureBatch f;
      {
        torch::InferenceMode guard;
        f = fast->features_with_stats(obs);
      }
      CHECK(same(r.features, f.features));
      CHECK(same(r.clamped, f.clamped));
      // One state per member: features_into, greedy actions and their Q-values.
      const auto one = obs.select(1, 0).contiguous();
      const int64_t s = ref->feature_dim();
      std::vector<float> pr(k_pop * s), pf(k_pop * s);
      std::vector<int64_t> cr(k_pop), cf(k_pop), ar(k_pop), af(k_pop);
      ref->features_into(one.data_ptr<float>(), pr.data(), cr.data());
      fast->features_into(one.data_ptr<float>(), pf.data(), cf.data());
      CHECK(pr == pf);
      CHECK(cr == cf);
      const int64_t a = 2;  // CartPole's actions
      std::vector<float> qr(k_pop * a), qf(k_pop * a);
      ref->greedy_actions(pr.data(), ar.data(), qr.data());
      fast->greedy_actions(pf.data(), af.data(), qf.data());
      CHECK(qr == qf);
      CHECK(ar == af);
      // TD maxima and a regression step: losses, mean Q and every gradient.
      const auto phi = r.features.contiguous();
      std::vector<float> mr(k_pop * 64), mf(k_pop * 64);
      ref->max_q(phi, mr.data());
      fast->max_q(phi, mf.data());
      CHECK(mr == mf);
      const auto action = torch::randint(0, 2, {k_pop, 64}, torch::kInt64);
      const auto target = torch::randn({k_pop, 64});
      std::vector<float> lr(k_pop), lf(k_pop), qmr(k_pop), qmf(k_pop);
      for (auto* q : {&ref, &fast}) {
        for (auto& p : (*q)->parameters()) p.mutable_grad() = torch::zeros_like(p);
      }
      ref->regress(phi, action, target, {}, lr.data(), qmr.data());
      fast->regress(phi, action, target, {}, lf.data(), qmf.data());
      CHECK(lr == lf);
      CHECK(qmr == qmf);
      const auto gr = ref->parameters();
      const auto gf = fast->parameters();
      REQUIRE(gr.size() == gf.size());
      for (std::size_t i = 0; i < gr.size(); ++i) CHECK(same(gr[i].grad(), gf[i].grad()));
    }
  }
}

TEST_CASE("every registered basis: parameter counts, per-member draws, clone and model.pt",
          "[bases]") {
  for (const std::string& name : registered_bases()) {
    for (const bool ln : {false, true}) {
      CAPTURE(name, ln);
      const RunConfig c = cartpole_config(name, ln);
      QNetwork one = network(c, 1, NetworkImplementation::kReference);
      // The memory estimate's count and the module's.
      CHECK(network_parameters(c) == one->parameters_per_member());
      CHECK(count_network_parameters(c) == network_parameters(c));
      CHECK(feature_dim(c, 4) == one->basis_output_dim());
      CHECK(stored_feature_dim(c, 4) == one->feature_dim());
      // Member 1 of a population draws what a lone network with its stream draws.
      QNetworkOptions o = network_options(c, env_spec(c.env), 2);
      QNetwork pop(o);
      std::vector<Rng> two = {Rng(7, Stream::kBasis), Rng(8, Stream::kBasis)};
      pop->initialize(std::vector<uint64_t>{3, 4});
      pop->initialize_basis(two);
      QNetwork alone(network_options(c, env_spec(c.env), 1));
      std::vector<Rng> eight = {Rng(8, Stream::kBasis)};
      alone->initialize(std::vector<uint64_t>{4});
      alone->initialize_basis(eight);
      const auto obs = cartpole_states(2, 16);
      torch::NoGradGuard no_grad;
      CHECK(same(pop->forward(obs)[1], alone->forward(obs.slice(0, 1, 2))[0]));
      // clone() carries every parameter and buffer.
      auto copy = std::dynamic_pointer_cast<QNetworkImpl>(pop->clone());
      CHECK(same(copy->forward(obs), pop->forward(obs)));
    }
  }
}

TEST_CASE("every registered basis: model.pt holds the member's network, buffers included",
          "[bases]") {
  test::TempDir tmp;
  for (const std::string& name : registered_bases()) {
    CAPTURE(name);
    RunConfig c = cartpole_config(name);
    c.dqn.learning_starts = 50;
    Dqn<CartPole> dqn(c, {5, 6});
    dqn.start({0, 1});
    struct Quiet : StepObserver {
      bool episode_ended(int64_t, const EpisodeEnd&) override { return true; }
      void diverged(int64_t, const std::string&) override {}
    } observer;
    for (int i = 0; i < 120; ++i) dqn.step(observer);
    const fs::path file = tmp.path() / (name + ".pt");
    dqn.save_model(1, file);
    QNetwork loaded(network_options(c, CartPole::kSpec, 1));
    torch::load(loaded, file.string());
    const auto obs = cartpole_states(2, 8);
    torch::NoGradGuard no_grad;
    CHECK(same(loaded->forward(obs.slice(0, 1, 2)), dqn.policy()->forward(obs)[1].unsqueeze(0)));
  }
}

TEST_CASE("every registered basis trains on every registered environment", "[bases][train]") {
  test::TempDir tmp;
  for (const std::string& name : registered_bases()) {
    for (const auto env : kEnvIds) {
      CAPTURE(name, env);
      RunConfig c = default_run_config(std::string(env));
      c.network.basis = name;
      c.network.degree = name == "fourier_coupled" ? 2 : 3;  // 3^6 = 729 features on Acrobot
      c.network.hidden = {32};
      c.network.basis_values = canonical_basis_values(c);
      c.dqn.learning_starts = 100;
      c.dqn.replay_capacity = 1000;
      c.budget = {.episodes = 0, .steps = 400};
      c.evaluation = {.every_episodes = 0, .episodes = 1};
      c.checkpoint.every_episodes = 0;
      c.out_dir = tmp.path().string();
      c.run_name = fmt::format("{}/{}", name, short_env_name(c.env));
      validate(c);
      const TrainResult r = train({make_member(c)}, TrainOptions{.quiet = true});
      REQUIRE(r.members.size() == 1);
      CHECK(r.members[0].status == RunStatus::kCompleted);
      CHECK(r.members[0].env_steps == 400);
      const std::string curve = test::slurp(tmp.path() / c.run_name / "curve.csv");
      CHECK(curve.find("nan") == std::string::npos);
    }
  }
}
