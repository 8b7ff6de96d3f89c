#include "nets/fused_mlp.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/torch.h>

#include "nets/mlp_kernels.h"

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

// Forward of every layer for every member. acts (nullable) receives layer l's ReLU output as a
// [K, B, out_l] block at offset K * B * (out_0 + .. + out_{l-1}); with acts == nullptr the hidden
// activations go to two ping-pong halves of `scratch`.
void forward_all(const float* x, int64_t k_pop, int64_t batch, const std::vector<LayerRef>& layers,
                 float* q, float* acts, std::vector<float>& scratch) {
  const std::size_t last = layers.size() - 1;
  int64_t widest = 0;
  for (std::size_t l = 0; l < last; ++l) widest = std::max(widest, layers[l].out);
  if (acts == nullptr) scratch.resize(static_cast<std::size_t>(2 * batch * widest));
  for (int64_t k = 0; k < k_pop; ++k) {
    const float* in = x + k * batch * layers[0].in;
    int64_t acts_offset = 0;
    for (std::size_t l = 0; l <= last; ++l) {
      const LayerRef& L = layers[l];
      float* out = nullptr;
      if (l == last) {
        out = q + k * batch * L.out;
      } else if (acts != nullptr) {
        out = acts + acts_offset + k * batch * L.out;
        acts_offset += k_pop * batch * L.out;
      } else {
        out = scratch.data() + (l % 2) * batch * widest;
      }
      kernels::linear_forward(batch, L.in, L.out, in, L.weight + k * L.weight_stride,
                              L.bias + k * L.bias_stride, out);
      if (l != last) kernels::relu_inplace(out, batch * L.out);
      in = out;
    }
  }
}

class FusedMlpFunction : public torch::autograd::Function<FusedMlpFunction> {
 public:
  // params: w0, b0, w1, b1, ...
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in,
                               at::TensorList params) {
    const torch::Tensor x = x_in.contiguous();
    const int64_t k_pop = x.size(0);
    const int64_t batch = x.size(1);
    std::vector<torch::Tensor> weights, biases;
    for (std::size_t i = 0; i < params.size(); i += 2) {
      weights.push_back(params[i]);
      biases.push_back(params[i + 1]);
    }
    const auto layers = layer_refs(k_pop, weights, biases);
    int64_t hidden = 0;
    for (std::size_t l = 0; l + 1 < layers.size(); ++l) hidden += layers[l].out;
    torch::Tensor acts = torch::empty({k_pop * batch * hidden}, x.options());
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
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& acts = saved[1];
    const auto originals = ctx->saved_data["params"].toTensorList();
    const std::size_t n_layers = (saved.size() - 2) / 2;
    std::vector<torch::Tensor> weights, biases;
    for (std::size_t l = 0; l < n_layers; ++l) {
      weights.push_back(saved[2 + 2 * l]);
      biases.push_back(saved[3 + 2 * l]);
    }
    const int64_t k_pop = x.size(0);
    const int64_t batch = x.size(1);
    const auto layers = layer_refs(k_pop, weights, biases);
    const bool need_x = ctx->needs_input_grad(0);

    // Offsets of each hidden layer's activations in `acts` (see forward_all).
    std::vector<int64_t> act_offset(n_layers, 0);
    for (std::size_t l = 1; l < n_layers; ++l)
      act_offset[l] = act_offset[l - 1] + k_pop * batch * layers[l - 1].out;
    const float* a = acts.data_ptr<float>();

    variable_list grads(1 + 2 * n_layers);
    torch::Tensor g = grad_outputs[0].contiguous();  // dL/d(layer output) [K, B, out]
    for (std::size_t li = n_layers; li-- > 0;) {
      const LayerRef& L = layers[li];
      const float* input = li == 0 ? x.data_ptr<float>() : a + act_offset[li - 1];
      const float* gp = g.data_ptr<float>();
      // Bias: the gradient summed over the batch, by LibTorch's own reduction (autograd's
      // sum_to for the broadcast bias), so the summation order is the reference's.
      const torch::Tensor gb = g.sum(1, /*keepdim=*/true);
      // Weight: input^T @ g per member.
      torch::Tensor gw = torch::empty({k_pop, L.in, L.out}, g.options());
      float* gwp = gw.data_ptr<float>();
      for (int64_t k = 0; k < k_pop; ++k) {
        kernels::matmul_at_b(batch, L.in, L.out, input + k * batch * L.in, gp + k * batch * L.out,
                             gwp + k * L.in * L.out);
      }
      // The layer's input gradient: g @ W^T, through the previous ReLU.
      torch::Tensor g_in;
      if (li > 0 || need_x) {
        g_in = torch::empty({k_pop, batch, L.in}, g.options());
        float* gip = g_in.data_ptr<float>();
        for (int64_t k = 0; k < k_pop; ++k) {
          kernels::matmul_a_bt(batch, L.out, L.in, gp + k * batch * L.out,
                               L.weight + k * L.weight_stride, gip + k * batch * L.in);
        }
        if (li > 0) kernels::relu_backward_inplace(gip, input, k_pop * batch * L.in);
      }
      deliver(originals.get(2 * li), gw, grads[1 + 2 * li]);
      deliver(originals.get(2 * li + 1), gb, grads[2 + 2 * li]);
      if (li == 0) {
        if (need_x) grads[0] = g_in;
      } else {
        g = g_in;
      }
    }
    return grads;
  }

 private:
  // Adds `grad` into param.grad() in place if it exists (AccumulateGrad's arithmetic), else
  // hands it to autograd through `out`.
  static void deliver(const torch::Tensor& param, const torch::Tensor& grad, torch::Tensor& out) {
    if (!param.requires_grad()) return;
    torch::Tensor& existing = const_cast<torch::Tensor&>(param).mutable_grad();
    if (!existing.defined() || existing.sizes() != grad.sizes() ||
        existing.stride(existing.dim() - 1) != 1 ||
        (existing.dim() == 3 && existing.size(1) > 1 && existing.stride(1) != existing.size(2))) {
      out = grad;
      return;
    }
    const int64_t members = grad.size(0);
    const int64_t per_member = grad.numel() / members;
    float* dst = existing.data_ptr<float>();
    const float* src = grad.data_ptr<float>();
    for (int64_t k = 0; k < members; ++k) {
      kernels::add_inplace(dst + k * existing.stride(0), src + k * per_member, per_member);
    }
  }
};

}  // namespace

torch::Tensor fused_mlp(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases) {
  if (x.dim() != 3 || x.scalar_type() != torch::kFloat || !x.device().is_cpu()) {
    throw std::invalid_argument("fused_mlp: x must be a float CPU tensor [K, B, F]");
  }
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
  std::vector<float> scratch;
  forward_all(xc.data_ptr<float>(), x.size(0), x.size(1), layers, q.data_ptr<float>(), nullptr,
              scratch);
  return q;
}

void fused_mlp_inference(const float* x, int64_t population, int64_t batch,
                         const std::vector<torch::Tensor>& weights,
                         const std::vector<torch::Tensor>& biases, float* q,
                         std::vector<float>& scratch) {
  const auto layers = layer_refs(population, weights, biases);
  forward_all(x, population, batch, layers, q, nullptr, scratch);
}

}  // namespace chdqn
