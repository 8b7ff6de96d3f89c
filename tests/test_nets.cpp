// Module tests for the feature maps and Q-networks ([NET]): values against closed forms,
// gradients against analytic derivatives, layout against the paper's Phi(s), clone and
// save/load, seeding, parameter counts, and population members equal to single networks.
#include <dlfcn.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "core/runtime.h"
#include "dqn/flat_adam.h"
#include "dqn/network_options.h"
#include "dqn/replay.h"
#include "dqn/resources.h"
#include "dqn/train.h"
#include "envs/registry.h"
#include "nets/bases/chebyshev.h"
#include "nets/bases/fourier.h"
#include "nets/bases/fourier_coupled.h"
#include "nets/basis.h"
#include "nets/flat_parameters.h"
#include "nets/fused_mlp.h"
#include "nets/input_normalizer.h"
#include "nets/kernels/mlp_kernels.h"
#include "nets/kernels/sgemm_haswell.h"
#include "nets/param_table.h"
#include "nets/q_network.h"
#include "test_util.h"

using namespace chdqn;

namespace {

torch::Tensor grid_with_ends() {
  auto x = torch::linspace(-1.0, 1.0, 201, torch::kFloat32);
  return x;  // includes exactly -1 and +1
}

double chebyshev_u(int n, double x) {  // second kind, U_n
  if (n < 0) return 0.0;
  double u0 = 1.0;
  double u1 = 2.0 * x;
  if (n == 0) return u0;
  for (int k = 2; k <= n; ++k) {
    const double u2 = 2.0 * x * u1 - u0;
    u0 = u1;
    u1 = u2;
  }
  return u1;
}

// A basis module's arguments: D state dimensions, degree N, its keys' values.
FeatureLayerArgs layer_args(int64_t obs_dim, int64_t degree, int64_t population = 1) {
  return {.basis = {.obs_dim = obs_dim, .degree = degree}, .population = population};
}

QNetworkOptions cartpole_options(const std::string& basis, int degree, int64_t population = 1) {
  QNetworkOptions o(4, 2);
  o.hidden({64, 64}).basis(basis).degree(degree).population(population);
  o.low({-2.4, -3.0, -0.2095, -3.5}).high({2.4, 3.0, 0.2095, 3.5});
  return o;
}

bool same(const torch::Tensor& a, const torch::Tensor& b) { return torch::equal(a, b); }

}  // namespace

TEST_CASE("ChebyshevLayer: T_n(x) = cos(n arccos x) on [-1, 1]", "[nets][chebyshev]") {
  const int degree = GENERATE(0, 1, 2, 4, 8);
  CAPTURE(degree);
  ChebyshevLayer layer(layer_args(1, degree));
  const auto x = grid_with_ends();
  const auto phi = layer->forward(x.unsqueeze(-1));  // [201, N + 1]
  REQUIRE(phi.sizes() == torch::IntArrayRef({201, degree + 1}));
  auto acc = phi.accessor<float, 2>();
  for (int64_t i = 0; i < x.size(0); ++i) {
    const double xi = x[i].item<double>();
    for (int n = 0; n <= degree; ++n) {
      const double expected = std::cos(n * std::acos(xi));
      REQUIRE(acc[i][n] == Approx(expected).margin(2e-6 * (n + 1) * (n + 1)));
    }
  }
  // The ends are exact: T_n(1) = 1, T_n(-1) = (-1)^n.
  for (int n = 0; n <= degree; ++n) {
    CHECK(acc[200][n] == 1.0F);
    CHECK(acc[0][n] == (n % 2 == 0 ? 1.0F : -1.0F));
  }
}

TEST_CASE("ChebyshevLayer: autograd gives dT_n/dx = n U_{n-1}(x)", "[nets][chebyshev]") {
  const int degree = 8;
  ChebyshevLayer layer(layer_args(1, degree));
  auto x = torch::linspace(-0.99, 0.99, 37, torch::kFloat64).requires_grad_(true);
  const auto phi = layer->forward(x.unsqueeze(-1));  // [37, 9]
  for (int n = 0; n <= degree; ++n) {
    const auto grad = torch::autograd::grad({phi.select(1, n).sum()}, {x}, {}, true)[0];
    for (int64_t i = 0; i < x.size(0); ++i) {
      const double xi = x[i].item<double>();
      CHECK(grad[i].item<double>() == Approx(n * chebyshev_u(n - 1, xi)).margin(1e-9));
    }
  }
  // Finite differences (float64) on the whole layer.
  auto xs = torch::rand({5, 3}, torch::kFloat64) * 1.8 - 0.9;
  xs.requires_grad_(true);
  const auto w = torch::randn({5, 3 * (degree + 1)}, torch::kFloat64);
  const auto f = [&](const torch::Tensor& in) { return (layer->forward(in) * w).sum(); };
  const auto g = torch::autograd::grad({f(xs)}, {xs})[0];
  const double h = 1e-6;
  for (int64_t i = 0; i < 5; ++i) {
    for (int64_t j = 0; j < 3; ++j) {
      auto plus = xs.detach().clone();
      auto minus = xs.detach().clone();
      plus[i][j] += h;
      minus[i][j] -= h;
      const double fd = (f(plus).item<double>() - f(minus).item<double>()) / (2 * h);
      CHECK(g[i][j].item<double>() == Approx(fd).epsilon(1e-5).margin(1e-6));
    }
  }
}

TEST_CASE("ChebyshevLayer: output is ordered like the paper's Phi(s)", "[nets][chebyshev]") {
  // Phi(s) = [T0(s1) .. TN(s1), T0(s2) .. TN(s2), ...]; for s = (0.5, -0.25), N = 3:
  // T(0.5) = 1, 0.5, -0.5, -1;  T(-0.25) = 1, -0.25, -0.875, 0.6875.
  ChebyshevLayer layer(layer_args(2, 3));
  const auto phi = layer->forward(torch::tensor({0.5F, -0.25F}));
  const auto expected = torch::tensor({1.0F, 0.5F, -0.5F, -1.0F, 1.0F, -0.25F, -0.875F, 0.6875F});
  CHECK(same(phi, expected));
  // Shapes: single [D], batched [B, D], population [K, B, D].
  CHECK(layer->forward(torch::zeros({7, 2})).sizes() == torch::IntArrayRef({7, 8}));
  CHECK(layer->forward(torch::zeros({3, 7, 2})).sizes() == torch::IntArrayRef({3, 7, 8}));
  CHECK(layer->parameters().empty());
  CHECK_THROWS_AS(ChebyshevLayer(layer_args(1, -1)), std::invalid_argument);
}

TEST_CASE("FourierLayer: cos(n pi (x + 1) / 2), same layout and size", "[nets][fourier]") {
  FourierLayer layer(layer_args(3, 4));
  const auto x = torch::tensor({-1.0F, 0.0F, 0.3F});
  const auto phi = layer->forward(x);  // [15]
  REQUIRE(phi.size(0) == 15);
  for (int d = 0; d < 3; ++d) {
    for (int n = 0; n <= 4; ++n) {
      const double u = (x[d].item<double>() + 1.0) / 2.0;
      CHECK(phi[d * 5 + n].item<double>() ==
            Approx(std::cos(n * std::numbers::pi * u)).margin(1e-6));
    }
  }
  CHECK(layer->parameters().empty());
}

TEST_CASE("CoupledFourierLayer: cos(pi c . u) over every c in {0..N}^D", "[nets][fourier]") {
  CoupledFourierLayer layer(layer_args(2, 2));
  REQUIRE(layer->output_dim() == 9);
  const auto x = torch::tensor({{-1.0F, 0.4F}, {0.2F, -0.6F}});
  const auto phi = layer->forward(x);  // [2, 9]
  REQUIRE(phi.sizes() == torch::IntArrayRef({2, 9}));
  for (int b = 0; b < 2; ++b) {
    const double u1 = (x[b][0].item<double>() + 1.0) / 2.0;
    const double u2 = (x[b][1].item<double>() + 1.0) / 2.0;
    for (int c1 = 0; c1 <= 2; ++c1) {
      for (int c2 = 0; c2 <= 2; ++c2) {  // the first dimension is the most significant digit
        CAPTURE(b, c1, c2);
        CHECK(phi[b][c1 * 3 + c2].item<double>() ==
              Approx(std::cos(std::numbers::pi * (c1 * u1 + c2 * u2))).margin(1e-6));
      }
    }
  }
  // It contains the uncoupled basis: c = (n, 0) are FourierLayer's terms of dimension 1.
  const auto uncoupled = FourierLayer(layer_args(2, 2))->forward(x);  // [2, 6]
  for (int n = 0; n <= 2; ++n) {
    CHECK(torch::allclose(phi.select(1, n * 3), uncoupled.select(1, n), 1e-6, 1e-6));
  }
  CHECK(layer->parameters().empty());
  // Population layout [K, B, D] works like any batch dimension.
  CHECK(layer->forward(torch::zeros({3, 5, 2})).sizes() == torch::IntArrayRef({3, 5, 9}));
  CHECK(CoupledFourierLayer(layer_args(4, 4))->output_dim() == 625);
  CHECK_THROWS_AS(CoupledFourierLayer(layer_args(6, 8)), std::invalid_argument);  // 9^6 = 531,441
  CHECK_THROWS_AS(CoupledFourierLayer(layer_args(0, 2)), std::invalid_argument);
  CHECK(coupled_fourier_feature_count(64, 64) > kMaxCoupledFourierFeatures);
  // CartPole, N = 4: 625 features into the paper's 64-64 MLP.
  CHECK(QNetwork(cartpole_options("fourier_coupled", 4))->parameters_per_member() ==
        625 * 64 + 64 + 64 * 64 + 64 + 64 * 2 + 2);
}

TEST_CASE("InputNormalizer: maps [low, high] to [-1, 1], clamps, counts, keeps NaN",
          "[nets][normalizer]") {
  InputNormalizer norm(InputNormalizerOptions({-2.0, 0.0}, {2.0, 10.0}));
  const auto x = torch::tensor({{-2.0F, 0.0F}, {2.0F, 10.0F}, {0.0F, 5.0F}, {4.0F, -5.0F}});
  const auto z = norm->forward(x);
  const auto expected = torch::tensor({{-1.0F, -1.0F}, {1.0F, 1.0F}, {0.0F, 0.0F}, {1.0F, -1.0F}});
  CHECK(same(z, expected));
  CHECK(same(norm->count_clamped(x), torch::tensor({0, 0, 0, 2}, torch::kInt64)));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK(std::isnan(norm->forward(torch::tensor({nan, 1.0F}))[0].item<float>()));
  CHECK_THROWS_AS(InputNormalizer(InputNormalizerOptions({0.0}, {0.0})), std::invalid_argument);
  CHECK_THROWS_AS(InputNormalizer(InputNormalizerOptions({0.0, 1.0}, {1.0})),
                  std::invalid_argument);
}

TEST_CASE("QNetwork: shapes, single and batched", "[nets][qnetwork]") {
  const auto basis = GENERATE(as<std::string>{}, "none", "chebyshev", "fourier", "fourier_coupled");
  CAPTURE(basis);
  QNetwork q(cartpole_options(basis, 4));
  CHECK(q->forward(torch::zeros({5, 4})).sizes() == torch::IntArrayRef({5, 2}));
  CHECK(q->forward(torch::zeros({1, 4})).sizes() == torch::IntArrayRef({1, 2}));
  CHECK(q->forward(torch::zeros({1, 5, 4})).sizes() == torch::IntArrayRef({1, 5, 2}));
  CHECK(q->feature_dim() == (basis == "none" ? 4 : basis == "fourier_coupled" ? 625 : 20));
  CHECK(q->feature_dim() ==
        basis_spec(basis).feature_count(make_basis_args(basis_spec(basis), 4, 4, 64)));
  QNetwork pop(cartpole_options(basis, 4, 3));
  CHECK(pop->forward(torch::zeros({3, 5, 4})).sizes() == torch::IntArrayRef({3, 5, 2}));
  CHECK_THROWS_AS(pop->forward(torch::zeros({5, 4})), std::invalid_argument);
}

TEST_CASE("QNetwork: clone() is an independent deep copy", "[nets][qnetwork]") {
  QNetwork q(cartpole_options("chebyshev", 4));
  auto target = std::dynamic_pointer_cast<QNetworkImpl>(q->clone());
  REQUIRE(target);
  const auto x = torch::rand({8, 4});
  CHECK(same(q->forward(x), target->forward(x)));
  {
    torch::NoGradGuard no_grad;
    for (auto& p : target->parameters()) p.add_(1.0);
  }
  CHECK_FALSE(same(q->forward(x), target->forward(x)));
  const auto before = q->forward(x).clone();
  {
    torch::NoGradGuard no_grad;
    for (auto& p : q->parameters()) p.mul_(0.5);
  }
  CHECK_FALSE(same(before, q->forward(x)));
  // The clone has its own buffers too.
  CHECK(target->named_buffers()["normalizer.scale"].data_ptr() !=
        q->named_buffers()["normalizer.scale"].data_ptr());
}

TEST_CASE("QNetwork: save/load round trip gives identical outputs", "[nets][qnetwork]") {
  QNetwork q(cartpole_options("chebyshev", 6));
  const auto path = (std::filesystem::temp_directory_path() / "chdqn-test-qnet.pt").string();
  torch::save(q, path);
  torch::manual_seed(123);
  QNetwork loaded(cartpole_options("chebyshev", 6));
  const auto x = torch::rand({16, 4}) * 4 - 2;
  CHECK_FALSE(same(q->forward(x), loaded->forward(x)));
  torch::load(loaded, path);
  CHECK(same(q->forward(x), loaded->forward(x)));
  std::filesystem::remove(path);
}

TEST_CASE("QNetwork: seeding", "[nets][qnetwork]") {
  const auto params = [](const QNetwork& q) {
    std::vector<torch::Tensor> out;
    for (const auto& p : q->parameters()) out.push_back(p.detach().clone());
    return out;
  };
  const auto equal = [](const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!torch::equal(a[i], b[i])) return false;
    }
    return a.size() == b.size();
  };
  SECTION("the same torch::manual_seed gives identical initial weights") {
    torch::manual_seed(7);
    QNetwork a(cartpole_options("chebyshev", 4));
    torch::manual_seed(7);
    QNetwork b(cartpole_options("chebyshev", 4));
    torch::manual_seed(8);
    QNetwork c(cartpole_options("chebyshev", 4));
    CHECK(equal(params(a), params(b)));
    CHECK_FALSE(equal(params(a), params(c)));
  }
  SECTION("initialize(seeds) is reproducible and per member") {
    QNetwork a(cartpole_options("none", 0));
    QNetwork b(cartpole_options("none", 0));
    const std::vector<uint64_t> s1 = {11};
    a->initialize(s1);
    b->initialize(s1);
    CHECK(equal(params(a), params(b)));
    // Member k of a population is initialised exactly like a single network with its seed.
    QNetwork pop(cartpole_options("none", 0, 3));
    const std::vector<uint64_t> seeds = {5, 11, 17};
    pop->initialize(seeds);
    const auto pp = params(pop);
    const auto ap = params(a);
    for (std::size_t i = 0; i < ap.size(); ++i) CHECK(torch::equal(pp[i][1], ap[i][0]));
    CHECK_FALSE(torch::equal(pp[0][0], ap[0][0]));
  }
  SECTION("LibTorch's default Linear init range: U(-1/sqrt(fan_in), 1/sqrt(fan_in))") {
    QNetwork q(cartpole_options("chebyshev", 4));
    const auto named = q->named_parameters();
    const double bound = 1.0 / std::sqrt(20.0);
    CHECK(named["fc0.weight"].abs().max().item<double>() <= bound);
    CHECK(named["fc0.weight"].abs().max().item<double>() > 0.9 * bound);
    CHECK(named["fc0.bias"].abs().max().item<double>() <= bound);
  }
}

TEST_CASE("QNetwork: a population member computes exactly what a single network does",
          "[nets][qnetwork][population]") {
  const auto basis = GENERATE(as<std::string>{}, "none", "chebyshev");
  QNetwork single(cartpole_options(basis, 4, 1));
  QNetwork pop(cartpole_options(basis, 4, 4));
  const std::vector<uint64_t> seeds = {1, 2, 3, 4};
  const std::vector<uint64_t> three = {3};
  pop->initialize(seeds);
  single->initialize(three);
  for (const int64_t batch : {1, 64}) {
    const auto x = torch::rand({4, batch, 4}) * 4 - 2;
    const auto qp = pop->forward(x);
    const auto qs = single->forward(x.slice(0, 2, 3));
    CHECK(same(qp[2], qs[0]));
  }
}

TEST_CASE("QNetwork: parameter counts follow the analytic formula", "[nets][params]") {
  // F*h1 + h1 + h1*h2 + h2 + h2*A + A, F = D (MLP) or D*(N+1) (Ch-DQN).
  const auto formula = [](int64_t f, int64_t h, int64_t a) {
    return f * h + h + h * h + h + h * a + a;
  };
  for (const auto& row : paper_parameter_table()) {
    CAPTURE(row.env_id, row.model);
    const int64_t d = row.env_id == "CartPole-v1" ? 4 : row.env_id == "MountainCar-v0" ? 2 : 6;
    const int64_t a = row.env_id == "CartPole-v1" ? 2 : 3;
    const int64_t h = row.env_id == "Acrobot-v1" ? 128 : 64;
    const int64_t n = row.model == "mlp" ? -1 : std::stoi(row.model.substr(4));
    CHECK(row.ours == formula(n < 0 ? d : d * (n + 1), h, a));
  }
  // CartPole matches the paper exactly.
  for (const auto& row : paper_parameter_table()) {
    if (row.env_id == "CartPole-v1") CHECK_FALSE(row.differs());
  }
  QNetwork pop(cartpole_options("chebyshev", 4, 5));
  CHECK(pop->parameters_per_member() == 5634);
}

TEST_CASE("QNetwork: non-finite input is visible in the output", "[nets][qnetwork]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  QNetwork cheb(cartpole_options("chebyshev", 4));
  QNetwork mlp(cartpole_options("none", 0));
  const auto bad = torch::tensor({{0.0F, nan, 0.0F, 0.0F}, {inf, 0.0F, 0.0F, 0.0F}});
  // NaN is not clamped away by the normaliser; +inf is (it is a legal, if extreme, value).
  CHECK_FALSE(torch::isfinite(cheb->forward(bad)[0]).all().item<bool>());
  CHECK_FALSE(torch::isfinite(mlp->forward(bad)).all().item<bool>());
}

TEST_CASE("controls: mlp_norm sees the normalised input, mlp_wide matches Ch-DQN's capacity",
          "[nets][controls]") {
  SECTION("mlp_norm: basis none + normalize_input") {
    QNetworkOptions o = cartpole_options("none", 0);
    o.normalize_input(true);
    QNetwork q(o);
    CHECK(q->uses_normalizer());
    CHECK(q->feature_dim() == 4);
    const auto x = torch::tensor({{2.4F, 6.0F, 0.0F, -3.5F}});
    CHECK(torch::equal(q->features(x), torch::tensor({{1.0F, 1.0F, 0.0F, -1.0F}})));
    CHECK(count_parameters(*q) == 4610);  // the same network as the MLP
    QNetwork raw(cartpole_options("none", 0));
    CHECK_FALSE(raw->uses_normalizer());
    CHECK(torch::equal(raw->features(x), x));
  }
  SECTION("mlp_wide: the closest width, for every env and degree") {
    for (const char* env : {"CartPole-v1", "MountainCar-v0", "Acrobot-v1"}) {
      for (const int degree : {4, 6, 8}) {
        CAPTURE(env, degree);
        RunConfig c = default_run_config(env);
        c.network.degree = degree;
        RunConfig cheb = c;
        cheb.network.basis = "chebyshev";
        c.network.match_chebyshev_parameters = true;
        const int w = matched_mlp_width(c, degree);
        const int64_t target = count_network_parameters(cheb);
        const int64_t ours = count_network_parameters(c);
        RunConfig narrower = c;
        narrower.network.match_chebyshev_parameters = false;
        narrower.network.hidden = {w - 1, w - 1};
        RunConfig wider = narrower;
        wider.network.hidden = {w + 1, w + 1};
        CHECK(std::abs(ours - target) <= std::abs(count_network_parameters(narrower) - target));
        CHECK(std::abs(ours - target) <= std::abs(count_network_parameters(wider) - target));
        CHECK(network_options(c, env_spec(env), 1).hidden() == std::vector<int64_t>{w, w});
      }
    }
    RunConfig c = default_run_config("CartPole-v1");
    CHECK(matched_mlp_width(c, 4) == 71);  // 4-71-71-2: 5,611 parameters vs Ch-DQN's 5,634
  }
}

// ---- The fast implementation against the reference ------------------------------------------

namespace {

struct Variant {
  const char* name;
  std::string basis;
  bool normalize_input;
  int degree;
};

// Every feature map a QNetwork can have (fourier_coupled at N = 2 keeps it small: 81 features).
const std::vector<Variant> kVariants = {
    {"none", "none", false, 4},           {"normalize_input", "none", true, 4},
    {"chebyshev", "chebyshev", false, 4}, {"chebyshev N=8", "chebyshev", false, 8},
    {"fourier", "fourier", false, 4},     {"fourier_coupled", "fourier_coupled", false, 2}};

QNetwork make_network(const Variant& v, int64_t population, NetworkImplementation impl) {
  QNetworkOptions o = cartpole_options(v.basis, v.degree, population);
  o.normalize_input(v.normalize_input).implementation(impl);
  QNetwork q(o);
  std::vector<uint64_t> seeds;
  for (int64_t k = 0; k < population; ++k) seeds.push_back(100 + 7 * k);
  q->initialize(seeds);
  return q;
}

// CartPole-like states, some beyond the normaliser's bounds (so the clamp is exercised).
torch::Tensor cartpole_states(int64_t population, int64_t batch) {
  const auto scale = torch::tensor({3.0F, 4.0F, 0.3F, 4.5F});
  return (torch::rand({population, batch, 4}) * 2 - 1) * scale;
}

// The DQN loss of Dqn::train_step (MSE) on given Q-values: mean over the batch of (y - Q(s, a))^2
// per member, summed over members.
torch::Tensor dqn_loss(const torch::Tensor& q, const torch::Tensor& action,
                       const torch::Tensor& y) {
  const auto q_sa = q.gather(2, action.unsqueeze(2)).squeeze(2);
  return (q_sa - y).square().mean(1).sum();
}

}  // namespace

TEST_CASE("fast implementation: the kernels compute what LibTorch's bmm / baddbmm compute",
          "[nets][fast]") {
  // Shapes on both sides of LibTorch's 400-multiply-add threshold, square and odd.
  const std::vector<std::array<int64_t, 3>> shapes = {
      {64, 20, 64}, {64, 64, 64}, {64, 64, 2}, {1, 4, 64},    {1, 64, 2},    {1, 20, 64},
      {64, 4, 64},  {3, 5, 7},    {2, 3, 2},   {64, 625, 64}, {32, 12, 128}, {128, 128, 3}};
  for (const auto& [m, k, n] : shapes) {
    CAPTURE(m, k, n);
    for (int trial = 0; trial < 3; ++trial) {
      const auto a = torch::randn({1, m, k});
      const auto w = torch::randn({1, k, n});
      const auto bias = torch::randn({1, 1, n});
      const auto g = torch::randn({1, m, n});
      auto c = torch::empty({1, m, n});
      kernels::linear_forward(m, k, n, a.data_ptr<float>(), w.data_ptr<float>(),
                              bias.data_ptr<float>(), c.data_ptr<float>());
      CHECK(same(c, torch::baddbmm(bias, a, w)));
      auto gw = torch::empty({1, k, n});
      kernels::matmul_at_b(m, k, n, a.data_ptr<float>(), g.data_ptr<float>(), gw.data_ptr<float>());
      CHECK(same(gw, a.transpose(1, 2).bmm(g)));
      auto ga = torch::empty({1, m, k});
      kernels::matmul_a_bt(m, n, k, g.data_ptr<float>(), w.data_ptr<float>(), ga.data_ptr<float>());
      CHECK(same(ga, g.bmm(w.transpose(1, 2))));
    }
  }
  const auto x = torch::tensor({-1.0F, -0.0F, 0.0F, 2.0F, std::numeric_limits<float>::quiet_NaN()});
  auto r = x.clone();
  kernels::relu_inplace(r.data_ptr<float>(), 5);
  const auto ref = torch::relu(x);
  for (int i = 0; i < 5; ++i) {
    const float u = r[i].item<float>(), v = ref[i].item<float>();
    CHECK((std::isnan(u) ? std::isnan(v) : u == v && std::signbit(u) == std::signbit(v)));
  }
  const auto grad = torch::randn({5});
  auto gr = grad.clone();
  kernels::relu_backward_inplace(gr.data_ptr<float>(), ref.data_ptr<float>(), 5);
  CHECK(same(gr, torch::threshold_backward(grad, ref, 0)));
}

namespace {

// The process's sgemm_ (the function LibTorch calls), column-major as BLAS sees it.
void blas_sgemm(char ta, char tb, int64_t m, int64_t n, int64_t k, const float* a, int64_t lda,
                const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  using Fn = void (*)(const char*, const char*, const int*, const int*, const int*, const float*,
                      const float*, const int*, const float*, const int*, const float*, float*,
                      const int*);
  static const auto fn = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "sgemm_"));
  REQUIRE(fn != nullptr);
  const int mi = static_cast<int>(m), ni = static_cast<int>(n), ki = static_cast<int>(k);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const float alpha = 1.0F;
  fn(&ta, &tb, &mi, &ni, &ki, &alpha, a, &la, b, &lb, &beta, c, &lc);
}

// Whether the loaded BLAS is the one sgemm_haswell reproduces (OpenBLAS 0.3.21, Haswell kernels).
bool openblas_haswell() {
  if (!reference_blas_kernels(runtime_info())) return false;  // the kernels: core/runtime.h
  using Str = char* (*)();
  const auto config = reinterpret_cast<Str>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  return config != nullptr && std::string(config()).find("0.3.21") != std::string::npos;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

// The products the emulation is checked on: the networks' shapes (batch 64 or 1; 2-625
// features; 64 / 128 hidden; 2-5 actions), the driver's blocking edges (contraction above Q =
// 320 and 2 Q, rows above P = 320), and random ones.
std::vector<std::array<int64_t, 3>> emulation_shapes(std::mt19937& gen) {
  std::vector<std::array<int64_t, 3>> shapes = {
      {64, 2, 64},   {64, 10, 64},  {64, 64, 64}, {64, 64, 3},   {64, 54, 128}, {64, 128, 128},
      {64, 128, 3},  {64, 625, 64}, {64, 64, 5},  {1, 64, 3},    {1, 54, 128},  {1, 625, 64},
      {64, 321, 17}, {64, 641, 24}, {64, 700, 9}, {20, 30, 333}, {70, 12, 700}, {64, 6, 128}};
  std::uniform_int_distribution<int64_t> size(1, 140), depth(1, 700);
  for (int t = 0; t < 150; ++t) shapes.push_back({size(gen), depth(gen), size(gen)});
  return shapes;
}

TEST_CASE("sgemm_haswell: gemm_scalar (no AVX-512 needed) gives OpenBLAS's Haswell sgemm bits",
          "[nets][fast][gemm_scalar]") {
  if (!openblas_haswell()) test::skip_binary("not OpenBLAS 0.3.21 with its Haswell kernels");
  set_compute_threads(1);
  std::mt19937 gen(7);
  std::normal_distribution<float> normal;
  auto fill = [&](std::vector<float>& v) {
    for (float& x : v) x = normal(gen) * std::exp2(static_cast<float>(gen() % 16) - 8.0F);
  };
  for (const auto& [m, k, n] : emulation_shapes(gen)) {
    CAPTURE(m, k, n);
    std::vector<float> a(m * k), w(k * n), bias(n);
    fill(a), fill(w), fill(bias);
    std::vector<float> expected(m * n), scalar(m * n);
    for (int64_t i = 0; i < m; ++i) std::copy_n(bias.data(), n, expected.data() + i * n);
    blas_sgemm('N', 'N', n, m, k, w.data(), n, a.data(), k, 1.0F, expected.data(), n);
    sgemm_haswell::gemm_scalar(m, n, k, a.data(), k, 1, w.data(), n, bias.data(), scalar.data());
    CHECK(same_bits(scalar, expected));
  }
}

TEST_CASE("fast implementation: sgemm_haswell gives OpenBLAS's Haswell sgemm bits",
          "[nets][fast][avx512]") {
  if (!sgemm_haswell::supported()) test::skip_binary("no AVX-512: the emulation is not used here");
  if (!openblas_haswell()) test::skip_binary("not OpenBLAS 0.3.21 with its Haswell kernels");
  set_compute_threads(1);  // one BLAS thread: the only case the emulation covers
  std::mt19937 gen(7);
  std::normal_distribution<float> normal;
  auto fill = [&](std::vector<float>& v) {
    for (float& x : v) x = normal(gen) * std::exp2(static_cast<float>(gen() % 16) - 8.0F);
  };
  for (const auto& [m, k, n] : emulation_shapes(gen)) {
    CAPTURE(m, k, n);
    std::vector<float> a(m * k), w(k * n), bias(n), g(m * n);
    fill(a), fill(w), fill(bias), fill(g);
    // Forward, baddbmm(bias, a, w): sgemm("N", "N", n, m, k, w, a) on a bias-filled result.
    std::vector<float> expected(m * n), mine(m * n);
    for (int64_t i = 0; i < m; ++i) std::copy_n(bias.data(), n, expected.data() + i * n);
    blas_sgemm('N', 'N', n, m, k, w.data(), n, a.data(), k, 1.0F, expected.data(), n);
    const auto forward = sgemm_haswell::make_plan(m, n);
    sgemm_haswell::gemm(forward, k, a.data(), k, 1, w.data(), n, bias.data(), mine.data());
    CHECK(same_bits(mine, expected));
    // Weight gradient a^T g: sgemm("N", "T", n, k, m, g, a), beta = 0.
    std::vector<float> gw_expected(k * n), gw(k * n);
    blas_sgemm('N', 'T', n, k, m, g.data(), n, a.data(), k, 0.0F, gw_expected.data(), n);
    sgemm_haswell::gemm(sgemm_haswell::make_plan(k, n), m, a.data(), 1, k, g.data(), n, nullptr,
                        gw.data());
    CHECK(same_bits(gw, gw_expected));
    // Input gradient g w^T: sgemm("T", "N", k, m, n, w, g), with w transposed for the loops.
    std::vector<float> gi_expected(m * k), gi(m * k), wt(n * k);
    blas_sgemm('T', 'N', k, m, n, w.data(), n, g.data(), n, 0.0F, gi_expected.data(), k);
    sgemm_haswell::transpose(w.data(), k, n, wt.data());
    for (int64_t j = 0; j < k; ++j) {
      for (int64_t p = 0; p < n; ++p) REQUIRE(wt[p * k + j] == w[j * n + p]);
    }
    sgemm_haswell::gemm(sgemm_haswell::make_plan(m, k), n, g.data(), n, 1, wt.data(), k, nullptr,
                        gi.data());
    CHECK(same_bits(gi, gi_expected));
    // The epilogues are the separate ReLU and ReLU-gradient loops, fused.
    std::vector<float> relu_expected = expected, relu_mine(m * n);
    kernels::relu_inplace(relu_expected.data(), m * n);
    sgemm_haswell::gemm(forward, k, a.data(), k, 1, w.data(), n, bias.data(), relu_mine.data(),
                        sgemm_haswell::Epilogue::kRelu);
    CHECK(same_bits(relu_mine, relu_expected));
    std::vector<float> y = a, grad_expected = gi_expected, grad_mine(m * k);
    for (std::size_t i = 0; i < y.size(); i += 3) y[i] = i % 2 == 0 ? 0.0F : -0.0F;  // ReLU zeros
    kernels::relu_inplace(y.data(), m * k);
    kernels::relu_backward_inplace(grad_expected.data(), y.data(), m * k);
    sgemm_haswell::gemm(sgemm_haswell::make_plan(m, k), n, g.data(), n, 1, wt.data(), k, nullptr,
                        grad_mine.data(), sgemm_haswell::Epilogue::kReluGrad, y.data());
    CHECK(same_bits(grad_mine, grad_expected));
  }
  // And the kernels:: functions use it above the naive threshold (their results are checked
  // against LibTorch in the test above and by the training-curve tests).
  CHECK(kernels::forward_path(64, 64, 64) == kernels::ProductPath::kEmulated);
  CHECK(kernels::forward_path(64, 64, 3) == kernels::ProductPath::kEmulated);
  CHECK(kernels::forward_path(2, 3, 2) == kernels::ProductPath::kNaive);
  // A multi-threaded OpenBLAS splits the work differently: then sgemm_ itself.
  set_compute_threads(2);
  CHECK(kernels::forward_path(64, 64, 64) == kernels::ProductPath::kBlas);
  set_compute_threads(1);
  CHECK(kernels::forward_path(64, 64, 64) == kernels::ProductPath::kEmulated);
}

TEST_CASE("sgemm_haswell: the split elements follow the kernel's tiles", "[nets][fast]") {
  // Result 64 x 64 (the BLAS call's M = N = 64): kernel calls of 12 columns (our rows) x 5, then
  // 4. In a 12-row group the left six rows sum their first and last 8-column panels in two
  // chains (H_m8n6, T_m8n6) and the right six none; the last 4 rows (m8n4) every panel.
  const auto split = sgemm_haswell::split_map(64, 64);
  auto at = [&](int64_t i, int64_t j) { return split[i * 64 + j] != 0; };
  for (int64_t i = 0; i < 60; ++i) {
    const bool left = i % 12 < 6;
    CAPTURE(i);
    CHECK(at(i, 0) == left);
    CHECK(at(i, 7) == left);
    CHECK_FALSE(at(i, 8));
    CHECK_FALSE(at(i, 55));
    CHECK(at(i, 56) == left);
    CHECK(at(i, 63) == left);
  }
  for (int64_t i = 60; i < 64; ++i) {
    for (int64_t j = 0; j < 64; ++j) CHECK(at(i, j));
  }
  // Below 8 columns (the BLAS call's M < 8) there is no 8-row panel: one chain everywhere.
  const auto narrow = sgemm_haswell::split_map(64, 5);
  CHECK(std::count(narrow.begin(), narrow.end(), 1) == 0);
  // Contraction blocks: Q = 320; a remainder between Q and 2 Q is halved (multiple of 8).
  using Blocks = std::vector<std::pair<int64_t, int64_t>>;
  CHECK(sgemm_haswell::depth_blocks(320) == Blocks{{0, 320}});
  CHECK(sgemm_haswell::depth_blocks(625) == Blocks{{0, 312}, {312, 313}});
  CHECK(sgemm_haswell::depth_blocks(700) == Blocks{{0, 320}, {320, 192}, {512, 188}});
}

TEST_CASE("fast implementation: the bias gradient's sum is LibTorch's, in its order",
          "[nets][fast]") {
  // kernels::sum_rows reproduces at::sum over the rows of [rows, cols] blocks for the vector
  // width of LibTorch's kernels on this CPU; shapes well beyond the ones it is checked on at
  // start-up, magnitudes spread so that a different order would show.
  const std::vector<int64_t> all_rows = {2, 3, 7, 16, 17, 63, 64, 65, 256, 1000};
  const std::vector<int64_t> all_cols = {2,  3,  5,  8,   16,  24,  31, 32,
                                         33, 64, 71, 100, 128, 129, 200};
  bool some_width_matches = false;
  for (const int64_t vec : {8, 16}) {
    bool all = true;
    for (const int64_t rows : all_rows) {
      for (const int64_t cols : all_cols) {
        const auto t =
            torch::randn({2, rows, cols}) * torch::exp(torch::randn({2, rows, cols}) * 3);
        const auto expected = t.sum(1, true);
        auto got = torch::empty_like(expected);
        for (int64_t k = 0; k < 2; ++k) {
          kernels::sum_rows(t.data_ptr<float>() + k * rows * cols, rows, cols, vec,
                            got.data_ptr<float>() + k * cols);
        }
        all = all && same(got, expected);
      }
    }
    some_width_matches = some_width_matches || all;
  }
  CHECK(some_width_matches);
  // The start-up check found the width too (else the fast path sums with at::sum: still exact,
  // slower).
  CHECK(fused_mlp_sum_vec_size() > 0);
}

TEST_CASE("fast implementation: the plain-loop features are the tensor feature map",
          "[nets][fast]") {
  for (const auto& v : kVariants) {
    CAPTURE(v.name);
    QNetwork ref = make_network(v, 1, NetworkImplementation::kReference);
    QNetwork fast = make_network(v, 1, NetworkImplementation::kFast);
    const auto obs = cartpole_states(1, 500).squeeze(0);  // [500, 4]
    const FeatureBatch expected = ref->features_with_stats(obs);
    torch::InferenceMode guard;
    const FeatureBatch loops = fast->features_with_stats(obs);
    CHECK(same(loops.clamped, expected.clamped));
    CHECK(same(loops.features, expected.features));  // the same float operations: bit-identical
    std::vector<float> phi(static_cast<std::size_t>(500 * ref->feature_dim()));
    std::vector<int64_t> clamped(500);
    for (int64_t i = 0; i < 500; ++i) {
      fast->features_into(obs[i].data_ptr<float>(), phi.data() + i * ref->feature_dim(),
                          clamped.data() + i);
    }
    CHECK(same(torch::tensor(clamped), expected.clamped));
    CHECK(same(torch::tensor(phi).reshape({500, ref->feature_dim()}), expected.features));
  }
  // Non-finite states: NaN propagates and counts as clamped, +-inf clamps.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  QNetwork cheb = make_network(kVariants[2], 1, NetworkImplementation::kReference);
  const auto bad = torch::tensor({{nan, inf, -inf, 0.0F}});
  const auto expected = cheb->features_with_stats(bad);
  std::vector<float> phi(20);
  int64_t clamped = 0;
  cheb->features_into(bad.data_ptr<float>(), phi.data(), &clamped);
  CHECK(clamped == expected.clamped.item<int64_t>());
  CHECK(clamped == 3);
  for (int i = 0; i < 20; ++i) {
    const float e = expected.features[0][i].item<float>();
    CHECK((std::isnan(e) ? std::isnan(phi[i]) : phi[i] == e));
  }
  // cos is LibTorch's, on the arguments the bases produce.
  const auto args = torch::rand({100000}) * 40 - 10;
  std::vector<float> c(100000);
  const float* a = args.data_ptr<float>();
  for (int i = 0; i < 100000; ++i) c[i] = kernels::cos(a[i]);
  CHECK(same(torch::tensor(c), torch::cos(args)));
  // cos_n (16 at a time where SLEEF's AVX-512 cosf checked out) gives cos()'s bits, on vector
  // bodies and tails alike, in place or not.
  // Vectorized wherever it can be (kernels::cos_n's own conditions): an AVX-512 CPU, cos() being
  // SLEEF's (not under ATEN_CPU_CAPABILITY=default) and SLEEF's 16-lane cosf in the process.
  const char* capability = std::getenv("ATEN_CPU_CAPABILITY");
  const bool sleef_cos = capability == nullptr || std::string_view(capability) != "default";
  if (__builtin_cpu_supports("avx512f") && sleef_cos &&
      dlsym(RTLD_DEFAULT, "Sleef_cosf16_u10avx512f") != nullptr) {
    CHECK(kernels::cos_n_vectorized());
  }
  for (const int64_t n : {int64_t{1}, int64_t{15}, int64_t{16}, int64_t{17}, int64_t{100000}}) {
    CAPTURE(n);
    std::vector<float> v(a, a + n);
    std::vector<float> out(n);
    kernels::cos_n(v.data(), out.data(), n);
    CHECK(std::memcmp(out.data(), c.data(), n * sizeof(float)) == 0);
    kernels::cos_n(v.data(), v.data(), n);
    CHECK(std::memcmp(v.data(), out.data(), n * sizeof(float)) == 0);
  }
  // SLEEF's vector cosf is not lane-independent: one lane out of its fast range (|x| >= 125) or
  // NaN sends every lane down the slow reduction, which can change the last bit of the others.
  // cos_n must still give cos()'s bits lane by lane, whatever the vector's other lanes hold.
  for (const float odd :
       {125.0F, -125.0F, 200.5F, 1e6F, -3e38F, nan, std::numeric_limits<float>::infinity()}) {
    for (const int lane : {0, 7, 15, 16, 40}) {
      CAPTURE(odd, lane);
      std::vector<float> v(a, a + 48);
      v[lane] = odd;
      std::vector<float> out(48);
      kernels::cos_n(v.data(), out.data(), 48);
      for (int i = 0; i < 48; ++i) {
        CAPTURE(i);
        const float e = kernels::cos(v[i]);
        CHECK((std::isnan(e) ? std::isnan(out[i]) : std::memcmp(&out[i], &e, sizeof e) == 0));
      }
    }
  }
  // The frequency tables are the layers' buffers.
  CHECK(same(torch::tensor(fourier_frequencies(6)), FourierLayer(layer_args(1, 6))->frequencies));
  CHECK(same(torch::tensor(coupled_fourier_frequencies(3, 2)).reshape({3, 27}),
             CoupledFourierLayer(layer_args(3, 2))->frequencies));
}

TEST_CASE("fast implementation: the same Q-values and gradients as the reference", "[nets][fast]") {
  const int64_t population = GENERATE(1, 3);
  const bool flat = GENERATE(false, true);  // gradients into a FlatParameters buffer, or not
  for (const auto& v : kVariants) {
    CAPTURE(v.name, population, flat);
    QNetwork ref = make_network(v, population, NetworkImplementation::kReference);
    QNetwork fast = make_network(v, population, NetworkImplementation::kFast);
    std::optional<FlatParameters> ref_flat, fast_flat;
    if (flat) {
      ref_flat.emplace(*ref, population, true);
      fast_flat.emplace(*fast, population, true);
    }
    const auto obs = cartpole_states(population, 64);
    const auto phi = ref->features(obs).detach();  // the same input to both heads
    const auto action = torch::randint(0, 2, {population, 64}, torch::kInt64);
    const auto y = torch::randn({population, 64});

    // Forward, with autograd recording and without.
    const auto q_ref = ref->head(phi);
    const auto q_fast = fast->head(phi);
    CHECK(same(q_ref, q_fast));
    CHECK(q_fast.requires_grad());
    {
      torch::InferenceMode guard;
      const auto q_inf = fast->head(phi);
      CHECK_FALSE(q_inf.requires_grad());
      CHECK(same(q_inf, q_ref.detach()));
    }
    if (population == 1) CHECK(same(fast->head(phi[0]), q_ref[0]));  // [B, F] input

    // Gradients of the DQN loss, twice (the second backward accumulates onto the first).
    for (int pass = 0; pass < 2; ++pass) {
      CAPTURE(pass);
      dqn_loss(ref->head(phi), action, y).backward();
      dqn_loss(fast->head(phi), action, y).backward();
      const auto pr = ref->named_parameters();
      const auto pf = fast->named_parameters();
      for (const auto& item : pr) {
        CAPTURE(item.key());
        REQUIRE(pf[item.key()].grad().defined());
        CHECK(same(item.value().grad(), pf[item.key()].grad()));
      }
    }
    if (flat) CHECK(same(ref_flat->grad(), fast_flat->grad()));

    // A member of the population computes what it computes alone.
    if (population > 1) {
      QNetwork single = make_network(v, 1, NetworkImplementation::kFast);
      const std::vector<uint64_t> seed = {107};
      single->initialize(seed);
      torch::InferenceMode guard;
      CHECK(same(single->head(phi.slice(0, 1, 2))[0], q_ref.detach()[1]));
    }

    // Acting: one state per member.
    const auto one = obs.slice(1, 0, 1).contiguous();  // [K, 1, 4]
    const auto phi_one = ref->features(one).contiguous();
    std::vector<float> q(population * 2), q_ref_calls(population * 2);
    std::vector<int64_t> actions(population), actions_ref(population);
    fast->greedy_actions(phi_one.data_ptr<float>(), actions.data(), q.data());
    ref->greedy_actions(phi_one.data_ptr<float>(), actions_ref.data(), q_ref_calls.data());
    CHECK(q == q_ref_calls);
    CHECK(actions == actions_ref);
    torch::Tensor q_expected;
    {
      torch::InferenceMode guard;
      q_expected = ref->head(phi_one).reshape({population * 2});
    }
    CHECK(same(torch::tensor(q), q_expected));
    for (int64_t k = 0; k < population; ++k) {
      CHECK(actions[k] == (q[2 * k + 1] > q[2 * k] ? 1 : 0));  // the first argmax
    }
    // features_into: one state per member, into a caller buffer.
    std::vector<float> phi_into(population * ref->feature_dim());
    std::vector<int64_t> clamped(population);
    fast->features_into(one.data_ptr<float>(), phi_into.data(), clamped.data());
    std::vector<float> phi_ref_calls(population * ref->feature_dim());
    std::vector<int64_t> clamped_ref(population);
    ref->features_into(one.data_ptr<float>(), phi_ref_calls.data(), clamped_ref.data());
    CHECK(phi_into == phi_ref_calls);
    CHECK(clamped == clamped_ref);
    const auto fb = ref->features_with_stats(one);
    CHECK(same(torch::tensor(clamped), fb.clamped.reshape({population})));
    CHECK(same(torch::tensor(phi_into).reshape(fb.features.sizes()), fb.features));
  }
}

TEST_CASE("fast implementation: regress and max_q are the trainer's loss, backward and targets",
          "[nets][fast]") {
  const int64_t population = GENERATE(1, 3);
  const bool huber = GENERATE(false, true);
  const bool flat = GENERATE(false, true);
  for (const auto& v : kVariants) {
    CAPTURE(v.name, population, huber, flat);
    QNetwork ref = make_network(v, population, NetworkImplementation::kReference);
    QNetwork fast = make_network(v, population, NetworkImplementation::kFast);
    std::optional<FlatParameters> ref_flat, fast_flat;
    if (flat) {
      ref_flat.emplace(*ref, population, true);
      fast_flat.emplace(*fast, population, true);
    }
    const auto phi = ref->features(cartpole_states(population, 64)).detach();
    const auto action = torch::randint(0, 2, {population, 64}, torch::kInt64);
    const auto y = torch::randn({population, 64}) * 3;  // both sides of the Huber threshold
    const RegressionLoss kind{.huber = huber, .huber_delta = 1.0};
    std::vector<float> loss_ref(population), loss_fast(population), q_ref(population),
        q_fast(population);
    for (int pass = 0; pass < 2; ++pass) {  // the second accumulates onto the first
      ref->regress(phi, action, y, kind, loss_ref.data(), q_ref.data());
      fast->regress(phi, action, y, kind, loss_fast.data(), q_fast.data());
      CHECK(loss_ref == loss_fast);
      CHECK(q_ref == q_fast);
      const auto pr = ref->named_parameters();
      const auto pf = fast->named_parameters();
      for (const auto& item : pr) {
        CAPTURE(item.key(), pass);
        CHECK(same(item.value().grad(), pf[item.key()].grad()));
      }
    }
    // The trainer's own expressions give the same loss.
    const auto q_sa = ref->head(phi).gather(2, action.unsqueeze(2)).squeeze(2).detach();
    const auto expected = huber ? torch::huber_loss(q_sa, y, at::Reduction::None, 1.0).mean(1)
                                : (q_sa - y).square().mean(1);
    CHECK(same(torch::tensor(loss_fast), expected));
    // Targets: max over actions, as head(phi).amax(2).
    std::vector<float> m_ref(population * 64), m_fast(population * 64);
    ref->max_q(phi, m_ref.data());
    fast->max_q(phi, m_fast.data());
    CHECK(m_ref == m_fast);
    torch::InferenceMode guard;
    CHECK(same(torch::tensor(m_fast).reshape({population, 64}), ref->head(phi).amax(2)));
  }
}

TEST_CASE("fast implementation: clone() and load() keep the fast path on the right weights",
          "[nets][fast]") {
  // Cloneable::clone replaces the layers' parameter tensors after reset(): the fast path must
  // read the clone's, not the tensors reset() made (the target network is a clone).
  QNetwork fast = make_network(kVariants[2], 2, NetworkImplementation::kFast);
  auto target = std::dynamic_pointer_cast<QNetworkImpl>(fast->clone());
  FlatParameters flat(*target, 2, false);
  const auto phi = fast->features(cartpole_states(2, 8)).detach();
  torch::InferenceMode guard;
  CHECK(same(target->head(phi), fast->head(phi)));
  flat.data().mul_(0.5);
  CHECK_FALSE(same(target->head(phi), fast->head(phi)));
  std::vector<float> q(4);
  std::vector<int64_t> a(2);
  const auto one = phi.slice(1, 0, 1).contiguous();
  target->greedy_actions(one.data_ptr<float>(), a.data(), q.data());
  CHECK(same(torch::tensor(q).reshape({2, 1, 2}), target->head(one)));
}

TEST_CASE("fast implementation: gradients reach a differentiable input", "[nets][fast]") {
  QNetwork ref = make_network(kVariants[0], 2, NetworkImplementation::kReference);
  QNetwork fast = make_network(kVariants[0], 2, NetworkImplementation::kFast);
  const auto x0 = cartpole_states(2, 16);
  auto xr = x0.clone().requires_grad_(true);
  auto xf = x0.clone().requires_grad_(true);
  ref->head(xr).square().sum().backward();
  fast->head(xf).square().sum().backward();
  CHECK(same(xr.grad(), xf.grad()));
  // Through the feature map too: the fast path hands differentiable input to the modules.
  QNetwork cheb = make_network(kVariants[2], 1, NetworkImplementation::kFast);
  auto s = x0.slice(0, 0, 1).clone().requires_grad_(true);
  cheb->forward(s).sum().backward();
  CHECK(s.grad().defined());
}

TEST_CASE("fast implementation: a training run gives the reference's curves, byte for byte",
          "[nets][fast][train]") {
  // The same config trained with network.implementation reference and fast: Dqn<CartPole>'s
  // acting, features, targets, loss, backward and Adam, greedy evaluations, target syncs
  // (every 200 steps from step 300 on), either loss.
  const std::string model = GENERATE("mlp", "cheb4", "fourier");
  const int population = GENERATE(1, 3);
  const LossKind loss = GENERATE(LossKind::kMse, LossKind::kHuber);
  CAPTURE(model, population, loss == LossKind::kHuber);
  const auto run = [&](const std::filesystem::path& out, NetworkImplementation impl) {
    RunConfig c = default_run_config("CartPole-v1");
    c.out_dir = out.string();
    c.run_name = "seed{seed}";
    apply_model_label(c.network, model == "fourier" ? "fourier4" : model);
    c.network.implementation = impl;
    c.dqn.loss = loss;
    c.dqn.huber_delta = 0.5;  // TD errors on both sides of it
    c.budget = {.episodes = 0, .steps = 1500};
    c.dqn.learning_starts = 300;
    c.dqn.target_update_every = 200;
    c.evaluation = {.every_episodes = 15, .episodes = 2};
    c.checkpoint.every_episodes = 0;
    std::vector<MemberSpec> members;
    for (int k = 0; k < population; ++k) {
      RunConfig m = c;
      m.seed = static_cast<uint64_t>(k);
      members.push_back(MemberSpec{.config = m, .resolved_yaml = "", .fingerprint = "x"});
    }
    REQUIRE(train(members, TrainOptions{.quiet = true}).all_completed());
  };
  test::TempDir ref, fast;
  run(ref.path(), NetworkImplementation::kReference);
  run(fast.path(), NetworkImplementation::kFast);
  for (int k = 0; k < population; ++k) {
    for (const char* file : {"curve.csv", "eval.csv"}) {
      CAPTURE(k, file);
      const auto dir = fmt::format("seed{}", k);
      const auto a = test::without_last_column(test::slurp(ref.path() / dir / file));
      const auto b = test::without_last_column(test::slurp(fast.path() / dir / file));
      CHECK(a.size() > 40);
      CHECK(a == b);
    }
  }
}

namespace {

// One DQN learner: policy, target (a clone), flat buffers, Adam and a replay memory of made-up
// transitions - Dqn's pieces, so that its train_step can be run two ways.
struct Learner {
  QNetwork policy{nullptr};
  QNetwork target{nullptr};
  std::optional<FlatParameters> policy_flat, target_flat;
  std::optional<FlatAdam> adam;
  std::optional<ReplayMemory> replay;
  std::vector<Rng> rngs;

  Learner(const std::string& model, int64_t population, NetworkImplementation impl) {
    policy = make_network(model == "mlp" ? kVariants[0] : kVariants[2], population, impl);
    target = std::dynamic_pointer_cast<QNetworkImpl>(policy->clone());
    policy_flat.emplace(*policy, population, true);
    target_flat.emplace(*target, population, false);
    adam.emplace(*policy_flat, FlatAdamOptions{.lr = 1e-3});
    replay.emplace(population, 512, policy->feature_dim(), 64);
    torch::manual_seed(5);  // the same transitions for every learner
    const int64_t f = policy->feature_dim();
    for (int i = 0; i < 300; ++i) {
      const auto s = policy->features(cartpole_states(population, 2)).contiguous();
      for (int64_t k = 0; k < population; ++k) {
        const float* p = s.data_ptr<float>() + k * 2 * f;
        replay->store(k, p, i % 2, i % 7 == 0 ? 0.0F : 1.0F, p + f, i % 11 == 0);
      }
      replay->advance();
    }
    for (int64_t k = 0; k < population; ++k) rngs.emplace_back(k, Stream::kReplay);
  }
};

constexpr double kGamma = 0.99;

// Dqn::train_step as it stood before the pointer-level calls (tensor targets, autograd loss).
void trainer_update(Learner& l, std::vector<float>& loss, std::vector<float>& q) {
  const ReplayBatch& batch = l.replay->sample(l.rngs);
  torch::Tensor y;
  {
    torch::InferenceMode guard;
    const torch::Tensor next_max = l.target->head(batch.next_phi).amax(2);
    y = torch::where(batch.terminated, batch.reward, batch.reward + kGamma * next_max);
  }
  const auto q_sa = l.policy->head(batch.phi).gather(2, batch.action.unsqueeze(2)).squeeze(2);
  const auto per_member = (q_sa - y).square().mean(1);
  l.policy_flat->zero_grad();
  per_member.sum().backward();
  l.adam->step();
  const auto mean_q = q_sa.detach().mean(1);
  std::copy_n(per_member.detach().data_ptr<float>(), loss.size(), loss.begin());
  std::copy_n(mean_q.data_ptr<float>(), q.size(), q.begin());
}

// The same update with the pointer-level calls: max_q for the targets (y in a loop, in the
// float arithmetic of `reward + gamma * next_max`), regress for loss and backward; by_member:
// each member's gradient zeroed and its Adam update taken through regress's hooks
// (Dqn::train_step), the hook calls appended to `reported` (k + 1 before, -(k + 1) after).
void regress_update(Learner& l, std::vector<float>& loss, std::vector<float>& q,
                    bool by_member = false, std::vector<int64_t>* reported = nullptr) {
  const ReplayBatch& batch = l.replay->sample(l.rngs);
  const int64_t n = batch.reward.numel();
  std::vector<float> next_max(n), y(n);
  l.target->max_q(batch.next_phi, next_max.data());
  const float* r = batch.reward.data_ptr<float>();
  const bool* term = batch.terminated.data_ptr<bool>();
  const auto gamma = static_cast<float>(kGamma);
  for (int64_t i = 0; i < n; ++i) y[i] = term[i] ? r[i] : r[i] + next_max[i] * gamma;
  l.adam->begin_step();
  MemberHooks hooks;
  if (by_member) {
    {  // garbage in the gradients: only the hooks' zeroing may make the result right
      torch::NoGradGuard no_grad;
      l.policy_flat->grad().fill_(7.0F);
    }
    hooks.before = [&](int64_t k) {
      if (reported != nullptr) reported->push_back(k + 1);
      l.policy_flat->zero_grad(k);
    };
    hooks.after = [&](int64_t k) {
      if (reported != nullptr) reported->push_back(-(k + 1));
      l.adam->update_member(k);
    };
  } else {
    l.policy_flat->zero_grad();
  }
  l.policy->regress(batch.phi, batch.action, torch::from_blob(y.data(), batch.reward.sizes()), {},
                    loss.data(), q.data(), hooks);
  l.adam->end_step();
}

}  // namespace

TEST_CASE("fast implementation: DQN updates through regress / max_q leave the same weights",
          "[nets][fast]") {
  const std::string model = GENERATE("mlp", "cheb4");
  const int64_t population = GENERATE(1, 3);
  CAPTURE(model, population);
  Learner ref(model, population, NetworkImplementation::kReference);
  Learner head(model, population, NetworkImplementation::kFast);
  Learner pointer(model, population, NetworkImplementation::kFast);
  Learner member(model, population, NetworkImplementation::kFast);
  std::vector<float> loss[4], q[4];
  for (int i = 0; i < 4; ++i) {
    loss[i].resize(population);
    q[i].resize(population);
  }
  std::vector<int64_t> reported, expected;
  for (int step = 1; step <= 40; ++step) {
    CAPTURE(step);
    trainer_update(ref, loss[0], q[0]);
    trainer_update(head, loss[1], q[1]);
    regress_update(pointer, loss[2], q[2]);
    regress_update(member, loss[3], q[3], /*by_member=*/true, &reported);
    for (int64_t k = 0; k < population; ++k) {  // member by member: before(k), after(k)
      expected.push_back(k + 1);
      expected.push_back(-(k + 1));
    }
    CHECK(loss[0] == loss[1]);
    CHECK(loss[0] == loss[2]);
    CHECK(loss[0] == loss[3]);
    CHECK(q[0] == q[2]);
    CHECK(q[0] == q[3]);
    if (step % 15 == 0) {
      for (Learner* l : {&ref, &head, &pointer, &member}) {
        torch::NoGradGuard no_grad;
        l->target_flat->data().copy_(l->policy_flat->data());
      }
    }
  }
  CHECK(reported == expected);  // every member once per step, in order, around its backward
  CHECK(same(ref.policy_flat->data(), head.policy_flat->data()));
  CHECK(same(ref.policy_flat->data(), pointer.policy_flat->data()));
  CHECK(same(ref.policy_flat->data(), member.policy_flat->data()));
  CHECK(same(ref.adam->exp_avg_sq(), pointer.adam->exp_avg_sq()));
  CHECK(same(ref.adam->exp_avg(), member.adam->exp_avg()));
  CHECK(same(ref.adam->exp_avg_sq(), member.adam->exp_avg_sq()));
}

TEST_CASE(
    "fast implementation: the layer-major fallback calls every before(k), then every after(k)",
    "[nets][fast]") {
  // Two LibTorch threads and 8 x 64 x 64 bias-gradient elements per layer: LibTorch may split
  // that sum across threads, so regress cannot take it member by member and runs layer by layer
  // for all members. The hooks must then zero every member's gradient before any is added and
  // update every member after all are complete - and give the same weights as autograd.
  struct Threads {  // LibTorch's intra-op threads only (BLAS keeps one), restored on any exit
    int before = at::get_num_threads();
    Threads() { at::set_num_threads(2); }
    ~Threads() { at::set_num_threads(before); }
  } two_threads;
  const int64_t population = 8;
  Learner ref("cheb4", population, NetworkImplementation::kReference);
  Learner member("cheb4", population, NetworkImplementation::kFast);
  std::vector<float> loss[2], q[2];
  for (auto* v : {&loss[0], &loss[1], &q[0], &q[1]}) v->resize(population);
  std::vector<int64_t> reported, expected;
  for (int step = 1; step <= 10; ++step) {
    CAPTURE(step);
    trainer_update(ref, loss[0], q[0]);
    regress_update(member, loss[1], q[1], /*by_member=*/true, &reported);
    for (int64_t k = 0; k < population; ++k) expected.push_back(k + 1);
    for (int64_t k = 0; k < population; ++k) expected.push_back(-(k + 1));
    CHECK(loss[0] == loss[1]);
    CHECK(q[0] == q[1]);
  }
  CHECK(reported == expected);
  CHECK(same(ref.policy_flat->data(), member.policy_flat->data()));
  CHECK(same(ref.adam->exp_avg(), member.adam->exp_avg()));
  CHECK(same(ref.adam->exp_avg_sq(), member.adam->exp_avg_sq()));
}
