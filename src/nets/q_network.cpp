#include "nets/q_network.h"

#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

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

torch::Tensor QNetworkImpl::features(const torch::Tensor& obs) {
  return basis(normalizer_.is_empty() ? obs : normalizer_->forward(obs));
}

FeatureBatch QNetworkImpl::features_with_stats(const torch::Tensor& obs) {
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
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size()) h = torch::relu(h);
  }
  return unbatched ? h.squeeze(0) : h;
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& obs) { return head(features(obs)); }

int64_t QNetworkImpl::parameters_per_member() const {
  return count_parameters(*this) / options.population();
}

int64_t count_parameters(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace chdqn
