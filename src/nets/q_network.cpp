#include "nets/q_network.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/fused_mlp.h"
#include "nets/kernels/mlp_kernels.h"

namespace chdqn {

BasisArgs basis_args(const QNetworkOptions& o) {
  const BasisSpec& spec = chdqn::basis_spec(o.basis());
  return make_basis_args(spec, o.obs_dim(), o.degree(), o.hidden().empty() ? 0 : o.hidden()[0],
                         o.basis_values());
}

QNetworkImpl::QNetworkImpl(QNetworkOptions options_) : options(std::move(options_)) { reset(); }

void QNetworkImpl::reset() {
  const auto& o = options;
  if (o.obs_dim() <= 0 || o.num_actions() <= 0 || o.population() <= 0) {
    throw std::invalid_argument(
        fmt::format("QNetwork: obs_dim, num_actions and population must be > 0 (got {}, {}, {})",
                    o.obs_dim(), o.num_actions(), o.population()));
  }
  spec_ = &chdqn::basis_spec(o.basis());  // throws for an unknown basis
  const BasisArgs args = basis_args(o);
  if (spec_->problem != nullptr) {
    if (const std::string p = spec_->problem(args); !p.empty()) {
      throw std::invalid_argument("QNetwork: " + p);
    }
  }
  if (spec_->first_hidden_layer && o.hidden().empty()) {
    throw std::invalid_argument(
        fmt::format("QNetwork: basis {} is the first hidden layer: it needs one", spec_->name));
  }
  basis_dim_ = spec_->feature_count(args);
  if (basis_dim_ < 1 || basis_dim_ > spec_->max_features) {
    throw std::invalid_argument(
        fmt::format("QNetwork: basis {} with these values has {} "
                    "features; it may have 1 to {}",
                    spec_->name, basis_dim_, spec_->max_features));
  }
  const bool normalize = spec_->normalizes || o.normalize_input();
  normalizer_ = nullptr;
  if (normalize) {
    if (static_cast<int64_t>(o.low().size()) != o.obs_dim() ||
        static_cast<int64_t>(o.high().size()) != o.obs_dim()) {
      throw std::invalid_argument(
          fmt::format("QNetwork: normaliser bounds need {} values each (got low {}, high {})",
                      o.obs_dim(), o.low().size(), o.high().size()));
    }
    normalizer_ =
        register_module("normalizer", InputNormalizer(InputNormalizerOptions(o.low(), o.high())));
    affine_ = normalizer_affine(o.low(), o.high());
  }
  basis_ = make_basis_module(*spec_, FeatureLayerArgs{.basis = args, .population = o.population()});
  if (basis_.module) {
    register_module(std::string(spec_->module_name), basis_.module);
    // A usable network as built: the basis' draws from default streams (member k: seed k);
    // training re-draws them from each member's seed (initialize_basis).
    std::vector<Rng> rngs;
    for (int64_t k = 0; k < o.population(); ++k) rngs.emplace_back(k, Stream::kBasis);
    basis_.layer->initialize(rngs);
  }
  stored_dim_ = spec_->learned ? o.obs_dim() : basis_dim_;

  layers_.clear();
  norms_.clear();
  basis_norm_ = nullptr;
  if (spec_->first_hidden_layer && o.layer_norm()) {  // the basis is a hidden layer: LN after it
    basis_norm_ = register_module(
        "ln_basis",
        BatchedLayerNorm(BatchedLayerNormOptions(basis_dim_).population(o.population())));
  }
  std::vector<int64_t> sizes = o.hidden();
  if (spec_->first_hidden_layer) sizes.erase(sizes.begin());  // the basis is that layer
  sizes.push_back(o.num_actions());
  int64_t in = basis_dim_;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i] <= 0)
      throw std::invalid_argument(fmt::format("QNetwork: layer size {} <= 0", sizes[i]));
    layers_.push_back(register_module(
        fmt::format("fc{}", i),
        BatchedLinear(BatchedLinearOptions(in, sizes[i]).population(o.population()))));
    if (o.layer_norm() && i + 1 < sizes.size()) {
      norms_.push_back(register_module(
          fmt::format("ln{}", i),
          BatchedLayerNorm(BatchedLayerNormOptions(sizes[i]).population(o.population()))));
    }
    in = sizes[i];
  }
  const bool fast = o.implementation() == NetworkImplementation::kFast;
  fused_head_ = fast && !o.layer_norm();
  direct_ = fused_head_ && !spec_->learned;
  if (fast && !kernels::blas_available()) {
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

void QNetworkImpl::initialize_basis(std::span<Rng> rngs) {
  if (static_cast<int64_t>(rngs.size()) != options.population()) {
    throw std::invalid_argument(fmt::format("QNetwork::initialize_basis: {} streams for {} members",
                                            rngs.size(), options.population()));
  }
  if (basis_.layer != nullptr) basis_.layer->initialize(rngs);
}

torch::Tensor QNetworkImpl::apply_basis(const torch::Tensor& z) {
  if (z.dim() == 3 && z.size(0) == options.population()) return basis_.layer->forward(z);
  // Any [..., D] for one member; [K, ..., D] (the members first) for K: as [K, rows, D].
  const int64_t k = options.population();
  if (k == 1 || (z.dim() >= 2 && z.size(0) == k)) {
    std::vector<int64_t> out(z.sizes().begin(), z.sizes().end() - 1);
    const torch::Tensor y = basis_.layer->forward(z.reshape({k, -1, z.size(-1)}));
    out.push_back(y.size(-1));
    return y.reshape(out);
  }
  throw std::invalid_argument(fmt::format(
      "QNetwork: a population of {} needs states as [K, ..., D] (got {} dimensions, first {})", k,
      z.dim(), z.dim() > 0 ? z.size(0) : 0));
}

namespace {

// Whether the plain loops can compute the stored features of `obs`: float CPU values that
// autograd does not need to see (the normaliser and a fixed basis have no parameters; only a
// test would differentiate through them).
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
  const torch::Tensor z = normalizer_.is_empty() ? obs : normalizer_->forward(obs);
  return fixed_basis() ? apply_basis(z) : z;
}

FeatureBatch QNetworkImpl::features_with_stats(const torch::Tensor& obs) {
  const int64_t d = options.obs_dim();
  const auto batch_sizes = obs.sizes().slice(0, obs.dim() - 1);
  if (options.implementation() == NetworkImplementation::kFast && loops_can_take(obs, d)) {
    const torch::Tensor x = obs.contiguous();
    const int64_t rows = x.numel() / d;
    torch::Tensor clamped = torch::zeros(batch_sizes, obs.options().dtype(torch::kInt64));
    int64_t* c = clamped.data_ptr<int64_t>();
    const float* in = x.data_ptr<float>();
    torch::Tensor z = normalizer_.is_empty() ? x.clone() : x;
    if (!normalizer_.is_empty()) {
      z = torch::empty_like(x);
      float* zp = z.data_ptr<float>();
      for (int64_t r = 0; r < rows; ++r) c[r] = affine_.apply(in + r * d, zp + r * d);
    }
    if (!fixed_basis()) return {z, clamped};
    if (!basis_.layer->has_fast_features()) return {apply_basis(z), clamped};
    std::vector<int64_t> out_sizes(batch_sizes.begin(), batch_sizes.end());
    out_sizes.push_back(basis_dim_);
    torch::Tensor phi = torch::empty(out_sizes, obs.options());
    float* out = phi.data_ptr<float>();
    const float* zp = z.data_ptr<float>();
    // Row r's member: obs is [K, ..., D] for K > 1 (the members first), any shape for K = 1.
    const int64_t per_member = std::max<int64_t>(1, rows / options.population());
    for (int64_t r = 0; r < rows; ++r) {
      basis_.layer->fast_features(r / per_member, zp + r * d, out + r * basis_dim_);
    }
    return {phi, clamped};
  }
  if (normalizer_.is_empty()) {
    return {fixed_basis() ? apply_basis(obs) : obs, torch::zeros(batch_sizes, torch::kInt64)};
  }
  auto n = normalizer_->forward_with_count(obs);
  return {fixed_basis() ? apply_basis(n.z) : n.z, n.clamped};
}

torch::Tensor QNetworkImpl::head(const torch::Tensor& features) {
  const bool unbatched = features.dim() == 2;
  if (unbatched && options.population() != 1) {
    throw std::invalid_argument("QNetwork: [B, F] input needs population 1; use [K, B, F]");
  }
  torch::Tensor h = unbatched ? features.unsqueeze(0) : features;
  if (basis_.layer != nullptr && spec_->learned) {
    h = basis_.layer->forward(h);
    if (spec_->first_hidden_layer) {
      if (!basis_norm_.is_empty()) h = basis_norm_->forward(h);
      h = torch::relu(h);
    }
  }
  if (fused_head_) {
    std::vector<torch::Tensor> weights, biases;
    layer_parameters(weights, biases);
    const torch::Tensor q = fused_mlp(h, weights, biases);
    return unbatched ? q.squeeze(0) : q;
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size()) {
      if (!norms_.empty()) h = norms_[i]->forward(h);
      h = torch::relu(h);
    }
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
  const bool loops = options.implementation() == NetworkImplementation::kFast &&
                     (!fixed_basis() || basis_.layer->has_fast_features());
  if (!loops) {  // the reference, or a fixed basis without a kernel: its module
    torch::InferenceMode guard;
    const FeatureBatch fb =
        features_with_stats(torch::from_blob(const_cast<float*>(obs), {k_pop, 1, d}));
    std::copy_n(fb.features.contiguous().data_ptr<float>(), k_pop * stored_dim_, phi);
    if (clamped != nullptr) std::copy_n(fb.clamped.data_ptr<int64_t>(), k_pop, clamped);
    return;
  }
  z_scratch_.resize(static_cast<std::size_t>(d));
  for (int64_t k = 0; k < k_pop; ++k) {
    const float* s = obs + k * d;
    float* out = phi + k * stored_dim_;
    float* z = fixed_basis() ? z_scratch_.data() : out;  // no basis here: z is what is stored
    int64_t c = 0;
    if (normalizer_.is_empty()) {
      std::copy_n(s, d, z);
    } else {
      c = affine_.apply(s, z);
    }
    if (fixed_basis()) basis_.layer->fast_features(k, z, out);
    if (clamped != nullptr) clamped[k] = c;
  }
}

void QNetworkImpl::greedy_actions(const float* phi, int64_t* actions, float* q) {
  const int64_t k_pop = options.population();
  const int64_t a = options.num_actions();
  q_scratch_.resize(static_cast<std::size_t>(k_pop * a));
  float* qv = q != nullptr ? q : q_scratch_.data();
  if (!direct_) {
    torch::InferenceMode guard;
    const torch::Tensor values =
        head(torch::from_blob(const_cast<float*>(phi), {k_pop, 1, stored_dim_}));
    std::copy_n(values.contiguous().data_ptr<float>(), k_pop * a, qv);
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
  if (direct_) {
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
  if (direct_) {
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
