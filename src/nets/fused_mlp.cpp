#include "nets/fused_mlp.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/torch.h>

#include "nets/kernels/mlp_kernels.h"

namespace chdqn {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// One layer's parameters as pointers: member k's weight matrix [in, out] starts at
// weight + k * weight_stride, its bias [out] at bias + k * bias_stride.
struct LayerRef {
  int64_t in = 0, out = 0;
  const float* weight = nullptr;
  int64_t weight_stride = 0;
  const float* bias = nullptr;
  int64_t bias_stride = 0;
};

std::vector<LayerRef> layer_refs(int64_t population, const std::vector<torch::Tensor>& weights,
                                 const std::vector<torch::Tensor>& biases) {
  if (weights.empty() || weights.size() != biases.size()) {
    throw std::invalid_argument("fused_mlp: one bias per weight, at least one layer");
  }
  std::vector<LayerRef> refs;
  refs.reserve(weights.size());
  int64_t prev_out = -1;
  for (std::size_t l = 0; l < weights.size(); ++l) {
    const auto& w = weights[l];
    const auto& b = biases[l];
    const bool ok = w.dim() == 3 && b.dim() == 3 && w.scalar_type() == torch::kFloat &&
                    b.scalar_type() == torch::kFloat && w.device().is_cpu() &&
                    w.size(0) == population && b.size(0) == population && b.size(1) == 1 &&
                    b.size(2) == w.size(2) && w.stride(2) == 1 && w.stride(1) == w.size(2) &&
                    b.stride(2) == 1 && (prev_out < 0 || w.size(1) == prev_out);
    if (!ok) {
      throw std::invalid_argument(fmt::format(
          "fused_mlp: layer {} needs float CPU weight [K={}, in, out] and bias [K, 1, out] with "
          "row-major member matrices",
          l, population));
    }
    refs.push_back(
        {w.size(1), w.size(2), w.data_ptr<float>(), w.stride(0), b.data_ptr<float>(), b.stride(0)});
    prev_out = w.size(2);
  }
  return refs;
}

void check_input(const torch::Tensor& x, int64_t in) {
  if (x.dim() != 3 || x.scalar_type() != torch::kFloat || !x.device().is_cpu() || x.size(2) != in) {
    throw std::invalid_argument(
        fmt::format("fused_mlp: input must be a float CPU tensor [K, B, {}]", in));
  }
}

int64_t hidden_total(const std::vector<LayerRef>& layers) {
  int64_t h = 0;
  for (std::size_t l = 0; l + 1 < layers.size(); ++l) h += layers[l].out;
  return h;
}

// Forward of every layer for member k: x [B, in_0] -> outputs[l] [B, out_l] (layer l's ReLU
// output; the last one is Q).
void forward_member(const float* x, int64_t k, int64_t batch, const std::vector<LayerRef>& layers,
                    float* const* outputs) {
  const std::size_t last = layers.size() - 1;
  const float* in = x;
  for (std::size_t l = 0; l <= last; ++l) {
    const LayerRef& L = layers[l];
    kernels::linear_forward(batch, L.in, L.out, in, L.weight + k * L.weight_stride,
                            L.bias + k * L.bias_stride, outputs[l], /*relu=*/l != last);
    in = outputs[l];
  }
}

// Forward of every layer for every member. acts (nullable) receives layer l's ReLU output as a
// [K, B, out_l] block at offset K * B * (out_0 + .. + out_{l-1}); with acts == nullptr the hidden
// activations go to two ping-pong halves of `pingpong`.
void forward_all(const float* x, int64_t k_pop, int64_t batch, const std::vector<LayerRef>& layers,
                 float* q, float* acts, std::vector<float>& pingpong) {
  const std::size_t last = layers.size() - 1;
  int64_t widest = 0;
  for (std::size_t l = 0; l < last; ++l) widest = std::max(widest, layers[l].out);
  if (acts == nullptr) pingpong.resize(static_cast<std::size_t>(2 * batch * widest));
  std::vector<float*> outputs(layers.size());
  for (int64_t k = 0; k < k_pop; ++k) {
    int64_t acts_offset = 0;
    for (std::size_t l = 0; l <= last; ++l) {
      const LayerRef& L = layers[l];
      if (l == last) {
        outputs[l] = q + k * batch * L.out;
      } else if (acts != nullptr) {
        outputs[l] = acts + acts_offset + k * batch * L.out;
        acts_offset += k_pop * batch * L.out;
      } else {
        outputs[l] = pingpong.data() + (l % 2) * batch * widest;
      }
    }
    forward_member(x + k * batch * layers[0].in, k, batch, layers, outputs.data());
  }
}

// The vector width (8 or 16 floats) for which kernels::sum_rows reproduces LibTorch's sum over
// the batch dimension of [K, B, N] blocks, found once by comparing them on shapes that tell the
// summation orders apart; 0 if neither matches (then at::sum is used).
int64_t libtorch_sum_vec_size() {
  static const int64_t vec = [] {
    torch::InferenceMode guard;
    auto gen = at::detail::createCPUGenerator(20261215);
    const std::vector<std::array<int64_t, 3>> shapes = {
        {2, 64, 64},  {1, 64, 2}, {1, 37, 3},   {1, 64, 71},  {1, 20, 48},
        {1, 100, 40}, {3, 5, 7},  {1, 64, 128}, {1, 33, 100}, {1, 512, 24}};
    for (const int64_t v : {8, 16}) {
      bool all = true;
      for (const auto& s : shapes) {
        const auto t = torch::randn({s[0], s[1], s[2]}, gen) *
                       torch::exp(torch::randn({s[0], s[1], s[2]}, gen) * 3);
        const auto expected = t.sum(1, /*keepdim=*/true);
        auto mine = torch::empty_like(expected);
        for (int64_t k = 0; k < s[0]; ++k) {
          kernels::sum_rows(t.data_ptr<float>() + k * s[1] * s[2], s[1], s[2], v,
                            mine.data_ptr<float>() + k * s[2]);
        }
        all = all && torch::equal(mine, expected);
      }
      if (all) return v;
    }
    return int64_t{0};
  }();
  return vec;
}

// Whether kernels::sum_rows gives LibTorch's sum of [K, B, N] over B member by member: its
// order was found here, N >= 2, and the reduction is serial (a multi-threaded one may split the
// columns differently).
bool member_sums(int64_t k_pop, int64_t batch, int64_t n) {
  const bool serial = at::get_num_threads() == 1 || k_pop * batch * n < at::internal::GRAIN_SIZE;
  return libtorch_sum_vec_size() > 0 && serial && n >= 2;
}

// The bias gradient of a layer: g [K, B, N] summed over B into gb [K, N], as autograd's sum_to
// does (no reduction at all when B = 1).
void bias_gradient(const float* g, int64_t k_pop, int64_t batch, int64_t n, float* gb) {
  if (batch == 1) {
    std::copy_n(g, k_pop * n, gb);
    return;
  }
  const int64_t vec = libtorch_sum_vec_size();
  if (member_sums(k_pop, batch, n)) {
    for (int64_t k = 0; k < k_pop; ++k)
      kernels::sum_rows(g + k * batch * n, batch, n, vec, gb + k * n);
    return;
  }
  const auto sums =
      torch::from_blob(const_cast<float*>(g), {k_pop, batch, n}).sum(1, /*keepdim=*/true);
  std::copy_n(sums.data_ptr<float>(), k_pop * n, gb);
}

// Layer l's gradients, row-major scratch valid during the call: weight [K, in, out], bias [K, out].
using GradSink = std::function<void(std::size_t layer, const float* weight, const float* bias)>;

// Backward of every layer from dq = dL/dQ [K, B, A]; dx (nullable) receives dL/dx [K, B, in_0].
void backward_all(const float* x, const float* acts, int64_t k_pop, int64_t batch,
                  const std::vector<LayerRef>& layers, const float* dq, float* dx,
                  FusedMlpScratch& s, const GradSink& sink) {
  const std::size_t n = layers.size();
  std::vector<int64_t> act_offset(n, 0);
  int64_t widest = 0, weights = 0, outs = 0;
  for (std::size_t l = 0; l < n; ++l) {
    if (l > 0) act_offset[l] = act_offset[l - 1] + k_pop * batch * layers[l - 1].out;
    widest = std::max({widest, layers[l].in, layers[l].out});
    weights = std::max(weights, layers[l].in * layers[l].out);
    outs = std::max(outs, layers[l].out);
  }
  s.grad_a.resize(static_cast<std::size_t>(k_pop * batch * widest));
  s.grad_b.resize(s.grad_a.size());
  s.weight_grad.resize(static_cast<std::size_t>(k_pop * weights));
  s.bias_grad.resize(static_cast<std::size_t>(k_pop * outs));
  float* buffers[2] = {s.grad_a.data(), s.grad_b.data()};
  const float* g = dq;  // dL/d(layer output) [K, B, out]
  for (std::size_t li = n; li-- > 0;) {
    const LayerRef& L = layers[li];
    const float* input = li == 0 ? x : acts + act_offset[li - 1];
    bias_gradient(g, k_pop, batch, L.out, s.bias_grad.data());
    for (int64_t k = 0; k < k_pop; ++k) {
      kernels::matmul_at_b(batch, L.in, L.out, input + k * batch * L.in, g + k * batch * L.out,
                           s.weight_grad.data() + k * L.in * L.out);
    }
    sink(li, s.weight_grad.data(), s.bias_grad.data());
    if (li == 0 && dx == nullptr) break;
    float* g_in = li == 0 ? dx : buffers[li % 2];
    for (int64_t k = 0; k < k_pop; ++k) {  // through layer li - 1's ReLU unless li = 0
      kernels::matmul_a_bt(batch, L.out, L.in, g + k * batch * L.out,
                           L.weight + k * L.weight_stride, g_in + k * batch * L.in,
                           li > 0 ? input + k * batch * L.in : nullptr);
    }
    g = g_in;
  }
}

// Backward of every layer for member k from dq = dL/dQ [B, A]: x [B, in_0] its input, outputs[l]
// its layer outputs (forward_member's), `sink` gets each layer's weight [in, out] and bias [out]
// gradients (valid during the call). The same products as backward_all's for that member; the
// bias gradients by kernels::sum_rows (the caller has checked member_sums).
void backward_member(const float* x, int64_t k, int64_t batch, const std::vector<LayerRef>& layers,
                     const float* const* outputs, const float* dq, FusedMlpScratch& s,
                     const GradSink& sink) {
  const std::size_t n = layers.size();
  int64_t widest = 0, weights = 0, outs = 0;
  for (const LayerRef& L : layers) {
    widest = std::max({widest, L.in, L.out});
    weights = std::max(weights, L.in * L.out);
    outs = std::max(outs, L.out);
  }
  s.grad_a.resize(static_cast<std::size_t>(batch * widest));
  s.grad_b.resize(s.grad_a.size());
  s.weight_grad.resize(static_cast<std::size_t>(weights));
  s.bias_grad.resize(static_cast<std::size_t>(outs));
  float* buffers[2] = {s.grad_a.data(), s.grad_b.data()};
  const int64_t vec = libtorch_sum_vec_size();
  const float* g = dq;  // dL/d(layer output) [B, out]
  for (std::size_t li = n; li-- > 0;) {
    const LayerRef& L = layers[li];
    const float* input = li == 0 ? x : outputs[li - 1];
    if (batch == 1) {
      std::copy_n(g, L.out, s.bias_grad.data());
    } else {
      kernels::sum_rows(g, batch, L.out, vec, s.bias_grad.data());
    }
    kernels::matmul_at_b(batch, L.in, L.out, input, g, s.weight_grad.data());
    sink(li, s.weight_grad.data(), s.bias_grad.data());
    if (li == 0) break;
    float* g_in = buffers[li % 2];  // through layer li - 1's ReLU
    kernels::matmul_a_bt(batch, L.out, L.in, g, L.weight + k * L.weight_stride, g_in, input);
    g = g_in;
  }
}

// Whether `grad` can take a member-major add: [K, ...] with every member's block row-major.
bool addable(const torch::Tensor& grad, const torch::Tensor& param) {
  if (!grad.defined() || grad.sizes() != param.sizes() || grad.scalar_type() != torch::kFloat) {
    return false;
  }
  return grad.stride(2) == 1 && (grad.size(1) == 1 || grad.stride(1) == grad.size(2));
}

// grad[k] += src[k] for every member, src [K, per_member] row-major.
void add_members(torch::Tensor& grad, const float* src) {
  const int64_t members = grad.size(0);
  const int64_t per_member = grad.numel() / members;
  float* dst = grad.data_ptr<float>();
  for (int64_t k = 0; k < members; ++k) {
    kernels::add_inplace(dst + k * grad.stride(0), src + k * per_member, per_member);
  }
}

// grad[k] += src (member k's block, row-major) for an addable grad.
void add_member(torch::Tensor& grad, int64_t k, const float* src) {
  const int64_t per_member = grad.numel() / grad.size(0);
  kernels::add_inplace(grad.data_ptr<float>() + k * grad.stride(0), src, per_member);
}

// AccumulateGrad's effect for a parameter: grad += g, or grad = g when there is none yet.
void accumulate(torch::Tensor& param, const float* g) {
  torch::Tensor& grad = param.mutable_grad();
  if (!grad.defined()) grad = torch::zeros_like(param);
  if (addable(grad, param)) {
    add_members(grad, g);
  } else {
    torch::NoGradGuard no_grad;
    grad.add_(torch::from_blob(const_cast<float*>(g), param.sizes()));
  }
}

class FusedMlpFunction : public torch::autograd::Function<FusedMlpFunction> {
 public:
  // params: w0, b0, w1, b1, ...
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in,
                               at::TensorList params) {
    const torch::Tensor x = x_in.contiguous();
    std::vector<torch::Tensor> weights, biases;
    for (std::size_t i = 0; i < params.size(); i += 2) {
      weights.push_back(params[i]);
      biases.push_back(params[i + 1]);
    }
    const int64_t k_pop = x.size(0);
    const int64_t batch = x.size(1);
    const auto layers = layer_refs(k_pop, weights, biases);
    torch::Tensor acts = torch::empty({k_pop * batch * hidden_total(layers)}, x.options());
    torch::Tensor q = torch::empty({k_pop, batch, layers.back().out}, x.options());
    std::vector<float> unused;
    forward_all(x.data_ptr<float>(), k_pop, batch, layers, q.data_ptr<float>(),
                acts.data_ptr<float>(), unused);
    variable_list saved = {x, acts};
    saved.insert(saved.end(), params.begin(), params.end());
    ctx->save_for_backward(saved);
    // The parameters themselves (not their saved copies), to reach their .grad() tensors.
    ctx->saved_data["params"] = c10::List<torch::Tensor>(params.vec());
    return q;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    if (torch::GradMode::is_enabled()) {
      throw std::runtime_error("fused_mlp: no double backward (create_graph) on the fast path");
    }
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& acts = saved[1];
    auto originals = ctx->saved_data["params"].toTensorList();
    const std::size_t n_layers = (saved.size() - 2) / 2;
    std::vector<torch::Tensor> weights, biases;
    for (std::size_t l = 0; l < n_layers; ++l) {
      weights.push_back(saved[2 + 2 * l]);
      biases.push_back(saved[3 + 2 * l]);
    }
    const int64_t k_pop = x.size(0);
    const int64_t batch = x.size(1);
    const auto layers = layer_refs(k_pop, weights, biases);
    const torch::Tensor dq = grad_outputs[0].contiguous();
    variable_list grads(1 + 2 * n_layers);
    torch::Tensor dx;
    if (ctx->needs_input_grad(0)) dx = torch::empty({k_pop, batch, layers[0].in}, x.options());
    // Into each parameter's existing .grad() directly, or back to autograd as a tensor.
    const auto deliver = [&](std::size_t index, const float* g) {
      torch::Tensor param = originals.get(index);
      if (!param.requires_grad()) return;
      torch::Tensor& existing = param.mutable_grad();
      if (addable(existing, param)) {
        add_members(existing, g);
      } else {
        grads[1 + index] =
            torch::from_blob(const_cast<float*>(g), param.sizes(), x.options()).clone();
      }
    };
    FusedMlpScratch scratch;
    backward_all(x.data_ptr<float>(), acts.data_ptr<float>(), k_pop, batch, layers,
                 dq.data_ptr<float>(), dx.defined() ? dx.data_ptr<float>() : nullptr, scratch,
                 [&](std::size_t l, const float* w, const float* b) {
                   deliver(2 * l, w);
                   deliver(2 * l + 1, b);
                 });
    if (dx.defined()) grads[0] = dx;
    return grads;
  }
};

}  // namespace

torch::Tensor fused_mlp(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases) {
  if (weights.empty()) throw std::invalid_argument("fused_mlp: no layers");
  check_input(x, weights[0].size(1));
  bool record = torch::GradMode::is_enabled() && x.requires_grad();
  for (std::size_t l = 0; l < weights.size() && !record; ++l) {
    record =
        torch::GradMode::is_enabled() && (weights[l].requires_grad() || biases[l].requires_grad());
  }
  if (record) {
    std::vector<torch::Tensor> params;
    params.reserve(2 * weights.size());
    for (std::size_t l = 0; l < weights.size(); ++l) {
      params.push_back(weights[l]);
      params.push_back(biases[l]);
    }
    return FusedMlpFunction::apply(x, at::TensorList(params));
  }
  const torch::Tensor xc = x.contiguous();
  const auto layers = layer_refs(x.size(0), weights, biases);
  torch::Tensor q = torch::empty({x.size(0), x.size(1), layers.back().out}, x.options());
  std::vector<float> pingpong;
  forward_all(xc.data_ptr<float>(), x.size(0), x.size(1), layers, q.data_ptr<float>(), nullptr,
              pingpong);
  return q;
}

void fused_mlp_inference(const float* x, int64_t population, int64_t batch,
                         const std::vector<torch::Tensor>& weights,
                         const std::vector<torch::Tensor>& biases, float* q,
                         FusedMlpScratch& scratch) {
  const auto layers = layer_refs(population, weights, biases);
  forward_all(x, population, batch, layers, q, nullptr, scratch.acts);
}

void fused_mlp_max_q(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                     const std::vector<torch::Tensor>& biases, float* out,
                     FusedMlpScratch& scratch) {
  if (weights.empty()) throw std::invalid_argument("fused_mlp: no layers");
  check_input(x, weights[0].size(1));
  const torch::Tensor xc = x.contiguous();
  const int64_t k_pop = x.size(0), batch = x.size(1);
  const auto layers = layer_refs(k_pop, weights, biases);
  const int64_t a = layers.back().out;
  scratch.q.resize(static_cast<std::size_t>(k_pop * batch * a));
  forward_all(xc.data_ptr<float>(), k_pop, batch, layers, scratch.q.data(), nullptr, scratch.acts);
  for (int64_t r = 0; r < k_pop * batch; ++r) {
    // amax's reduction: from -inf, acc = (isnan(acc) || acc > v) ? acc : v, in order.
    float acc = -std::numeric_limits<float>::infinity();
    for (int64_t j = 0; j < a; ++j) {
      const float v = scratch.q[r * a + j];
      acc = (std::isnan(acc) || acc > v) ? acc : v;
    }
    out[r] = acc;
  }
}

int64_t fused_mlp_sum_vec_size() { return libtorch_sum_vec_size(); }

void fused_mlp_regress(const torch::Tensor& x_in, const torch::Tensor& action_in,
                       const torch::Tensor& target_in, const std::vector<torch::Tensor>& weights,
                       const std::vector<torch::Tensor>& biases, double huber_delta, float* loss,
                       float* mean_q, FusedMlpScratch& s, const MemberHooks& hooks) {
  if (weights.empty()) throw std::invalid_argument("fused_mlp: no layers");
  check_input(x_in, weights[0].size(1));
  const int64_t k_pop = x_in.size(0), batch = x_in.size(1);
  if (action_in.sizes() != torch::IntArrayRef({k_pop, batch}) ||
      target_in.sizes() != torch::IntArrayRef({k_pop, batch}) ||
      action_in.scalar_type() != torch::kInt64 || target_in.scalar_type() != torch::kFloat) {
    throw std::invalid_argument("fused_mlp_regress: action [K, B] int64 and target [K, B] float");
  }
  const torch::Tensor x = x_in.contiguous();
  const torch::Tensor action = action_in.contiguous();
  const torch::Tensor target = target_in.contiguous();
  const auto layers = layer_refs(k_pop, weights, biases);
  const int64_t a_count = layers.back().out;
  const int64_t rows = k_pop * batch;
  const int64_t* act = action.data_ptr<int64_t>();
  for (int64_t r = 0; r < rows; ++r) {  // before any member's gradient is touched
    if (act[r] < 0 || act[r] >= a_count) {
      throw std::out_of_range(
          fmt::format("fused_mlp_regress: action {} out of range [0, {})", act[r], a_count));
    }
  }
  s.q.resize(static_cast<std::size_t>(rows * a_count));
  s.dq.assign(static_cast<std::size_t>(rows * a_count), 0.0F);
  s.rows.resize(static_cast<std::size_t>(2 * rows));

  // Q(s, a), the per-sample loss and dL/dQ(s, a) of rows [from, to), as autograd differentiates
  //   (q_sa - y).square().mean(1).sum()   or   huber_loss(q_sa, y, None, delta).mean(1).sum():
  // mean's backward gives 1 / B (a float division), square's 2 d times that, Huber's the
  // clipped d times it (norm 1), and gather's backward adds it into zeros.
  const float* y = target.data_ptr<float>();
  float* per_sample = s.rows.data();
  float* q_sa = s.rows.data() + rows;
  const float go = 1.0F / static_cast<float>(batch);
  const auto delta = static_cast<float>(huber_delta);
  const auto loss_rows = [&](int64_t from, int64_t to) {
    for (int64_t r = from; r < to; ++r) {
      const int64_t a = act[r];
      const float q = s.q[r * a_count + a];
      const float d = q - y[r];
      float l = 0.0F, g = 0.0F;
      if (huber_delta <= 0) {
        l = d * d;
        g = go * (2.0F * d);
      } else {
        const float z = std::abs(d);
        l = z < delta ? 0.5F * z * z : delta * (z - 0.5F * delta);
        g = d <= -delta ? -1.0F * go * delta : d >= delta ? 1.0F * go * delta : 1.0F * d * go;
      }
      per_sample[r] = l;
      q_sa[r] = q;
      s.dq[r * a_count + a] = 0.0F + g;
    }
  };

  // Member by member (before(k), forward, loss, backward, gradient, after(k)) while its
  // activations, weights and gradients are in cache, when every gradient can be added member by
  // member and the bias sums taken per member; otherwise layer by layer for all members, as
  // autograd's backward of fused_mlp. The same products and sums either way, so the same bits.
  bool by_member = true;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    by_member = by_member && (batch == 1 || member_sums(k_pop, batch, layers[l].out));
    for (const torch::Tensor* p : {&weights[l], &biases[l]}) {
      by_member = by_member && (!p->requires_grad() || addable(p->grad(), *p));
    }
  }
  const float* xp = x.data_ptr<float>();
  if (by_member) {
    // One member's hidden activations at a time, reused member after member; its Q into s.q.
    s.acts.resize(static_cast<std::size_t>(batch * hidden_total(layers)));
    std::vector<float*> outputs(layers.size());
    int64_t offset = 0;
    for (std::size_t l = 0; l + 1 < layers.size(); ++l) {
      outputs[l] = s.acts.data() + offset;
      offset += batch * layers[l].out;
    }
    for (int64_t k = 0; k < k_pop; ++k) {
      outputs.back() = s.q.data() + k * batch * a_count;
      const float* xk = xp + k * batch * layers[0].in;
      if (hooks.before) hooks.before(k);
      forward_member(xk, k, batch, layers, outputs.data());
      loss_rows(k * batch, (k + 1) * batch);
      backward_member(xk, k, batch, layers, outputs.data(), s.dq.data() + k * batch * a_count, s,
                      [&](std::size_t l, const float* w, const float* b) {
                        torch::Tensor weight = weights[l];
                        torch::Tensor bias = biases[l];
                        if (weight.requires_grad()) add_member(weight.mutable_grad(), k, w);
                        if (bias.requires_grad()) add_member(bias.mutable_grad(), k, b);
                      });
      if (hooks.after) hooks.after(k);
    }
  } else {
    if (hooks.before) {
      for (int64_t k = 0; k < k_pop; ++k) hooks.before(k);
    }
    s.acts.resize(static_cast<std::size_t>(rows * hidden_total(layers)));
    std::vector<float> unused;
    forward_all(xp, k_pop, batch, layers, s.q.data(), s.acts.data(), unused);
    loss_rows(0, rows);
    backward_all(xp, s.acts.data(), k_pop, batch, layers, s.dq.data(), nullptr, s,
                 [&](std::size_t l, const float* w, const float* b) {
                   torch::Tensor weight = weights[l];
                   torch::Tensor bias = biases[l];
                   if (weight.requires_grad()) accumulate(weight, w);
                   if (bias.requires_grad()) accumulate(bias, b);
                 });
    if (hooks.after) {
      for (int64_t k = 0; k < k_pop; ++k) hooks.after(k);
    }
  }
  // The means by LibTorch itself, on tensors of the reference's shapes ([K, B] -> [K]).
  const auto options = torch::TensorOptions().dtype(torch::kFloat);
  const auto loss_k = torch::from_blob(per_sample, {k_pop, batch}, options).mean(1);
  const auto q_k = torch::from_blob(q_sa, {k_pop, batch}, options).mean(1);
  std::copy_n(loss_k.data_ptr<float>(), k_pop, loss);
  std::copy_n(q_k.data_ptr<float>(), k_pop, mean_q);
}

}  // namespace chdqn
