#include "nets/q_network.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/fused_mlp.h"
#include "nets/mlp_kernels.h"

namespace chdqn {

QNetworkImpl::QNetworkImpl(QNetworkOptions options_) : options(std::move(options_)) { reset(); }

void QNetworkImpl::reset() {
  const auto& o = options;
  if (o.obs_dim() <= 0 || o.num_actions() <= 0 || o.population() <= 0) {
    throw std::invalid_argument(
        fmt::format("QNetwork: obs_dim, num_actions and population must be > 0 (got {}, {}, {})",
                    o.obs_dim(), o.num_actions(), o.population()));
  }
  const bool normalize = o.basis() != Basis::kNone || o.normalize_input();
  if (normalize) {
    if (static_cast<int64_t>(o.low().size()) != o.obs_dim() ||
        static_cast<int64_t>(o.high().size()) != o.obs_dim()) {
      throw std::invalid_argument(
          fmt::format("QNetwork: normaliser bounds need {} values each (got low {}, high {})",
                      o.obs_dim(), o.low().size(), o.high().size()));
    }
    normalizer_ =
        register_module("normalizer", InputNormalizer(InputNormalizerOptions(o.low(), o.high())));
  }
  if (o.basis() == Basis::kChebyshev) {
    chebyshev_ = register_module("chebyshev", ChebyshevLayer(o.degree()));
  } else if (o.basis() == Basis::kFourier) {
    fourier_ = register_module("fourier", FourierLayer(o.degree()));
  } else if (o.basis() == Basis::kFourierCoupled) {
    coupled_fourier_ =
        register_module("coupled_fourier", CoupledFourierLayer(o.obs_dim(), o.degree()));
  }
  feature_dim_ = basis_feature_count(o.basis(), o.obs_dim(), o.degree());
  feature_map_ = FeatureMap(FeatureMapOptions{.basis = o.basis(),
                                              .obs_dim = o.obs_dim(),
                                              .degree = o.degree(),
                                              .normalize = normalize,
                                              .low = o.low(),
                                              .high = o.high()});
  layers_.clear();
  int64_t in = feature_dim_;
  std::vector<int64_t> sizes = o.hidden();
  sizes.push_back(o.num_actions());
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i] <= 0)
      throw std::invalid_argument(fmt::format("QNetwork: layer size {} <= 0", sizes[i]));
    layers_.push_back(register_module(
        fmt::format("fc{}", i),
        BatchedLinear(BatchedLinearOptions(in, sizes[i]).population(o.population()))));
    in = sizes[i];
  }
  if (o.implementation() == NetworkImplementation::kFast && !kernels::blas_available()) {
    throw std::invalid_argument(
        "QNetwork: the fast implementation needs the BLAS library LibTorch calls (sgemm_), "
        "which is not loaded");
  }
}

void QNetworkImpl::initialize(std::span<const uint64_t> member_seeds) {
  if (static_cast<int64_t>(member_seeds.size()) != options.population()) {
    throw std::invalid_argument(fmt::format("QNetwork::initialize: {} seeds for a population of {}",
                                            member_seeds.size(), options.population()));
  }
  std::vector<torch::Generator> gens;
  gens.reserve(member_seeds.size());
  for (const uint64_t s : member_seeds) gens.push_back(at::detail::createCPUGenerator(s));
  for (auto& layer : layers_) layer->initialize(gens);
}

torch::Tensor QNetworkImpl::basis(const torch::Tensor& z) {
  if (!chebyshev_.is_empty()) return chebyshev_->forward(z);
  if (!fourier_.is_empty()) return fourier_->forward(z);
  if (!coupled_fourier_.is_empty()) return coupled_fourier_->forward(z);
  return z;
}

namespace {

// Whether the fast path's plain loops can compute the feature map of `obs`: float CPU values
// that autograd does not need to see (the feature map has no parameters; only a test would
// differentiate through it).
bool loops_can_take(const torch::Tensor& obs, int64_t obs_dim) {
  return obs.dim() >= 1 && obs.size(-1) == obs_dim && obs.scalar_type() == torch::kFloat &&
         obs.device().is_cpu() && !(torch::GradMode::is_enabled() && obs.requires_grad());
}

}  // namespace

torch::Tensor QNetworkImpl::features(const torch::Tensor& obs) {
  if (options.implementation() == NetworkImplementation::kFast &&
      loops_can_take(obs, options.obs_dim())) {
    return features_with_stats(obs).features;
  }
  return basis(normalizer_.is_empty() ? obs : normalizer_->forward(obs));
}

FeatureBatch QNetworkImpl::features_with_stats(const torch::Tensor& obs) {
  if (options.implementation() == NetworkImplementation::kFast &&
      loops_can_take(obs, options.obs_dim())) {
    const torch::Tensor x = obs.contiguous();
    const auto batch_sizes = obs.sizes().slice(0, obs.dim() - 1);
    std::vector<int64_t> out_sizes(batch_sizes.begin(), batch_sizes.end());
    out_sizes.push_back(feature_dim_);
    torch::Tensor phi = torch::empty(out_sizes, obs.options());
    torch::Tensor clamped = torch::empty(batch_sizes, obs.options().dtype(torch::kInt64));
    const int64_t rows = x.numel() / options.obs_dim();
    const float* in = x.data_ptr<float>();
    float* out = phi.data_ptr<float>();
    int64_t* c = clamped.data_ptr<int64_t>();
    for (int64_t r = 0; r < rows; ++r) {
      c[r] = feature_map_.compute(in + r * options.obs_dim(), out + r * feature_dim_);
    }
    return {phi, clamped};
  }
  if (normalizer_.is_empty()) {
    return {basis(obs), torch::zeros(obs.sizes().slice(0, obs.dim() - 1), torch::kInt64)};
  }
  auto n = normalizer_->forward_with_count(obs);
  return {basis(n.z), n.clamped};
}

torch::Tensor QNetworkImpl::head(const torch::Tensor& features) {
  const bool unbatched = features.dim() == 2;
  if (unbatched && options.population() != 1) {
    throw std::invalid_argument("QNetwork: [B, F] input needs population 1; use [K, B, F]");
  }
  torch::Tensor h = unbatched ? features.unsqueeze(0) : features;
  if (options.implementation() == NetworkImplementation::kFast) {
    std::vector<torch::Tensor> weights, biases;
    layer_parameters(weights, biases);
    const torch::Tensor q = fused_mlp(h, weights, biases);
    return unbatched ? q.squeeze(0) : q;
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size()) h = torch::relu(h);
  }
  return unbatched ? h.squeeze(0) : h;
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& obs) { return head(features(obs)); }

void QNetworkImpl::layer_parameters(std::vector<torch::Tensor>& weights,
                                    std::vector<torch::Tensor>& biases) const {
  weights.reserve(layers_.size());
  biases.reserve(layers_.size());
  for (const auto& layer : layers_) {
    weights.push_back(layer->weight);
    biases.push_back(layer->bias);
  }
}

void QNetworkImpl::features_into(const float* obs, float* phi, int64_t* clamped) {
  const int64_t d = options.obs_dim();
  const int64_t k_pop = options.population();
  if (options.implementation() == NetworkImplementation::kReference) {
    torch::InferenceMode guard;
    const FeatureBatch fb =
        features_with_stats(torch::from_blob(const_cast<float*>(obs), {k_pop, 1, d}));
    std::copy_n(fb.features.data_ptr<float>(), k_pop * feature_dim_, phi);
    if (clamped != nullptr) std::copy_n(fb.clamped.data_ptr<int64_t>(), k_pop, clamped);
    return;
  }
  for (int64_t k = 0; k < k_pop; ++k) {
    const int64_t c = feature_map_.compute(obs + k * d, phi + k * feature_dim_);
    if (clamped != nullptr) clamped[k] = c;
  }
}

void QNetworkImpl::greedy_actions(const float* phi, int64_t* actions, float* q) {
  const int64_t k_pop = options.population();
  const int64_t a = options.num_actions();
  q_scratch_.resize(static_cast<std::size_t>(k_pop * a));
  float* qv = q != nullptr ? q : q_scratch_.data();
  if (options.implementation() == NetworkImplementation::kReference) {
    torch::InferenceMode guard;
    const torch::Tensor values =
        head(torch::from_blob(const_cast<float*>(phi), {k_pop, 1, feature_dim_}));
    std::copy_n(values.data_ptr<float>(), k_pop * a, qv);
  } else {
    std::vector<torch::Tensor> weights, biases;
    layer_parameters(weights, biases);
    fused_mlp_inference(phi, k_pop, 1, weights, biases, qv, mlp_scratch_);
  }
  for (int64_t k = 0; k < k_pop; ++k) {
    const float* row = qv + k * a;
    actions[k] = std::max_element(row, row + a) - row;
  }
}

int64_t QNetworkImpl::parameters_per_member() const {
  return count_parameters(*this) / options.population();
}

int64_t count_parameters(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

void QNetworkImpl::regress(const torch::Tensor& phi, const torch::Tensor& action,
                           const torch::Tensor& target, const RegressionLoss& loss_kind,
                           float* loss, float* mean_q, const MemberHooks& hooks) {
  const int64_t k_pop = options.population();
  if (options.implementation() == NetworkImplementation::kFast) {
    std::vector<torch::Tensor> weights, biases;
    layer_parameters(weights, biases);
    fused_mlp_regress(phi, action, target, weights, biases,
                      loss_kind.huber ? loss_kind.huber_delta : 0.0, loss, mean_q, mlp_scratch_,
                      hooks);
    return;
  }
  if (hooks.before) {
    for (int64_t k = 0; k < k_pop; ++k) hooks.before(k);
  }
  const torch::Tensor q_sa = head(phi).gather(2, action.unsqueeze(2)).squeeze(2);  // [K, B]
  const torch::Tensor per_member = regression_loss(q_sa - target, loss_kind);      // [K]
  per_member.sum().backward();
  if (hooks.after) {
    for (int64_t k = 0; k < k_pop; ++k) hooks.after(k);
  }
  const torch::Tensor q_mean = q_sa.detach().mean(1);
  std::copy_n(per_member.detach().data_ptr<float>(), k_pop, loss);
  std::copy_n(q_mean.data_ptr<float>(), k_pop, mean_q);
}

torch::Tensor regression_loss(const torch::Tensor& td, const RegressionLoss& loss) {
  if (!loss.huber) return td.square().mean(1);
  const double delta = loss.huber_delta;
  const torch::Tensor a = td.abs();
  return torch::where(a <= delta, 0.5 * td.square(), delta * (a - 0.5 * delta)).mean(1);
}

void QNetworkImpl::max_q(const torch::Tensor& phi, float* out) {
  if (options.implementation() == NetworkImplementation::kFast) {
    std::vector<torch::Tensor> weights, biases;
    layer_parameters(weights, biases);
    fused_mlp_max_q(phi, weights, biases, out, mlp_scratch_);
    return;
  }
  torch::InferenceMode guard;
  const torch::Tensor m = head(phi).amax(2).contiguous();
  std::copy_n(m.data_ptr<float>(), m.numel(), out);
}

}  // namespace chdqn
