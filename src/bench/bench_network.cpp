// `chdqn bench --network`: the Q-network's reference and fast implementations
// (nets/implementation.h) side by side, one lever at a time, CartPole sizes (MLP 4-64-64-2,
// Ch-DQN N=4 20-64-64-2), populations K = 1 and 16.
//
//   head_fwd_bwd_us  forward + backward of the MLP head alone (batch 64): the per-layer modules,
//                    one fused autograd node made of LibTorch ops (the "one graph node" lever
//                    alone), and the fast head (one node, direct BLAS calls)
//   update_us        one DQN gradient step, Dqn::train_step's tensor-op body (sample 64, targets,
//                    forward, MSE, backward, FlatAdam): as it stands on the reference network,
//                    as it stands on the fast network, and with the fast path's max_q / regress
//   act_us           one acting step (phi of one state per member, greedy action): the tensor
//                    tensor calls on either network, and the fast path's features_into +
//                    greedy_actions
//   train_sps        train() end to end (e2e_steps, K = 1, CartPole) with network.implementation
//                    reference or fast
//   loop_sps         the training loop with every per-step call on the fast path (features_into,
//                    greedy_actions, max_q, regress), beside the same loop on the reference calls
//
// Microbenchmarks time the thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so other processes on
// the shared cores do not inflate them, in interleaved rounds (variants rotated each round),
// median over rounds; the SPS figures are wall-clock, medians of interleaved runs.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>

#include <fmt/format.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/torch.h>

#include "bench/bench.h"
#include "core/runtime.h"
#include "dqn/flat_adam.h"
#include "dqn/network_options.h"
#include "dqn/replay.h"
#include "dqn/train.h"
#include "envs/registry.h"
#include "nets/flat_parameters.h"
#include "nets/fused_mlp.h"
#include "nets/kernels/mlp_kernels.h"
#include "nets/q_network.h"

namespace chdqn {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// `rounds` rounds, each timing a block of `calls` calls of every variant (order rotated each
// round); each variant's median CPU microseconds per call.
std::vector<double> interleaved_us(const std::vector<std::function<void()>>& variants, int rounds,
                                   int calls) {
  std::vector<std::vector<double>> us(variants.size());
  for (const auto& f : variants) {
    for (int i = 0; i < std::max(1, calls / 5); ++i) f();  // warm up
  }
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t j = 0; j < variants.size(); ++j) {
      const std::size_t v = (j + static_cast<std::size_t>(r)) % variants.size();
      const double t0 = thread_cpu_s();
      for (int i = 0; i < calls; ++i) variants[v]();
      us[v].push_back((thread_cpu_s() - t0) / calls * 1e6);
    }
  }
  std::vector<double> out;
  out.reserve(us.size());
  for (auto& u : us) out.push_back(median(u));
  return out;
}

QNetworkOptions cartpole_network(const std::string& model, int64_t population,
                                 NetworkImplementation impl) {
  QNetworkOptions o =
      network_options(bench_config("CartPole-v1", model, "/tmp"), CartPole::kSpec, population);
  o.implementation(impl);
  return o;
}

// The fused MLP node with LibTorch ops inside (baddbmm, relu; bmm, sum, threshold_backward):
// the "one graph node" lever alone, without the direct BLAS calls of nets/fused_mlp.
class AtenFusedMlp : public torch::autograd::Function<AtenFusedMlp> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               at::TensorList params) {
    std::vector<torch::Tensor> saved = {x};
    torch::Tensor h = x;
    const std::size_t layers = params.size() / 2;
    for (std::size_t l = 0; l < layers; ++l) {
      h = torch::baddbmm(params[2 * l + 1], h, params[2 * l]);
      if (l + 1 < layers) h = torch::relu(h);
      saved.push_back(h);
    }
    saved.insert(saved.end(), params.begin(), params.end());
    ctx->save_for_backward(saved);
    ctx->saved_data["layers"] = static_cast<int64_t>(layers);
    return h;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const auto layers = static_cast<std::size_t>(ctx->saved_data["layers"].toInt());
    torch::autograd::variable_list grads(1 + 2 * layers);
    torch::Tensor g = grad_out[0];
    for (std::size_t l = layers; l-- > 0;) {
      const torch::Tensor& input = saved[l];  // x or the previous ReLU's output
      const torch::Tensor& w = saved[1 + layers + 2 * l];
      grads[2 + 2 * l] = g.sum(1, true);
      grads[1 + 2 * l] = input.transpose(1, 2).bmm(g);
      if (l > 0) g = torch::threshold_backward(g.bmm(w.transpose(1, 2)), input, 0);
    }
    return grads;
  }
};

void head_levers(const std::vector<std::string>& models, const BenchReport& report, int reps) {
  for (const std::string& model : models) {
    for (const int64_t k : {1, 16}) {
      QNetwork net(cartpole_network(model, k, NetworkImplementation::kReference));
      FlatParameters flat(*net, k, true);
      const auto phi = torch::randn({k, 64, net->feature_dim()});
      const auto g = torch::randn({k, 64, 2});
      std::vector<torch::Tensor> params;
      for (const auto& p : net->parameters()) params.push_back(p);
      const auto run = [&](NetworkImplementation impl) {
        net->options.implementation(impl);
        flat.zero_grad();
        net->head(phi).backward(g);
      };
      const int calls = std::max(20, reps / static_cast<int>(k));
      const auto us =
          interleaved_us({[&] { run(NetworkImplementation::kReference); },
                          [&] {
                            flat.zero_grad();
                            AtenFusedMlp::apply(phi, at::TensorList(params)).backward(g);
                          },
                          [&] { run(NetworkImplementation::kFast); }},
                         15, calls);
      const char* names[] = {"reference", "one_node_aten_ops", "fast"};
      for (int i = 0; i < 3; ++i) {
        report({"head_fwd_bwd_us", "CartPole-v1", fmt::format("{}/{}", model, names[i]), k, us[i]});
      }
    }
  }
}

constexpr double kGamma = 0.99;

// What a DQN learner holds: policy, target (a clone), flat buffers, Adam, replay memory.
struct Learner {
  QNetwork policy{nullptr};
  QNetwork target{nullptr};
  std::optional<FlatParameters> policy_flat, target_flat;
  std::optional<FlatAdam> adam;
  std::optional<ReplayMemory> replay;
  std::vector<Rng> replay_rngs;
  std::vector<float> loss, mean_q;

  Learner(const std::string& model, int64_t k, NetworkImplementation impl, int64_t capacity) {
    policy = QNetwork(cartpole_network(model, k, impl));
    std::vector<uint64_t> seeds;
    for (int64_t m = 0; m < k; ++m) seeds.push_back(Rng(m, Stream::kNetworkInit).next());
    policy->initialize(seeds);
    target = std::dynamic_pointer_cast<QNetworkImpl>(policy->clone());
    policy_flat.emplace(*policy, k, true);
    target_flat.emplace(*target, k, false);
    target_flat->data().copy_(policy_flat->data());
    adam.emplace(*policy_flat, FlatAdamOptions{.lr = 2.5e-4});
    replay.emplace(k, capacity, policy->feature_dim(), 64);
    for (int64_t m = 0; m < k; ++m) replay_rngs.emplace_back(m, Stream::kReplay);
    loss.assign(k, 0.0F);
    mean_q.assign(k, 0.0F);
  }

  // Fills the replay memory with made-up CartPole-like transitions.
  void fill(int n) {
    const int64_t k = policy->options.population();
    const int64_t f = policy->feature_dim();
    const auto scale = torch::tensor({2.4F, 3.0F, 0.21F, 3.5F});
    for (int i = 0; i < n; ++i) {
      const auto s = policy->features((torch::rand({k, 2, 4}) * 2 - 1) * scale).contiguous();
      for (int64_t m = 0; m < k; ++m) {
        const float* p = s.data_ptr<float>() + m * 2 * f;
        replay->store(m, p, i % 2, 1.0F, p + f, i % 20 == 0);
      }
      replay->advance();
    }
  }

  // Dqn::train_step's body in tensor ops (MSE, no gradient clipping), on whichever implementation
  // the networks have.
  void trainer_update() {
    const ReplayBatch& batch = replay->sample(replay_rngs);
    torch::Tensor y;
    {
      torch::InferenceMode guard;
      const torch::Tensor next_max = target->head(batch.next_phi).amax(2);
      y = torch::where(batch.terminated, batch.reward, batch.reward + kGamma * next_max);
    }
    const auto q_sa = policy->head(batch.phi).gather(2, batch.action.unsqueeze(2)).squeeze(2);
    const auto per_member = (q_sa - y).square().mean(1);
    policy_flat->zero_grad();
    per_member.sum().backward();
    adam->step();
    const auto q = q_sa.detach().mean(1);
    std::copy_n(per_member.detach().data_ptr<float>(), loss.size(), loss.begin());
    std::copy_n(q.data_ptr<float>(), mean_q.size(), mean_q.begin());
  }

  // The same update through the fast path's calls, each member's gradient zeroed right before and
  // its Adam update right after its backward as in Dqn::train_step (bit-identical;
  // tests/test_nets.cpp).
  std::vector<float> next_max, y;
  void regress_update() {
    const ReplayBatch& batch = replay->sample(replay_rngs);
    const int64_t n = batch.reward.numel();
    next_max.resize(n);
    y.resize(n);
    target->max_q(batch.next_phi, next_max.data());
    const float* r = batch.reward.data_ptr<float>();
    const bool* term = batch.terminated.data_ptr<bool>();
    const auto gamma = static_cast<float>(kGamma);
    for (int64_t i = 0; i < n; ++i) y[i] = term[i] ? r[i] : r[i] + next_max[i] * gamma;
    adam->begin_step();
    policy->regress(batch.phi, batch.action, torch::from_blob(y.data(), batch.reward.sizes()), {},
                    loss.data(), mean_q.data(),
                    {.before = [this](int64_t k) { policy_flat->zero_grad(k); },
                     .after = [this](int64_t k) { adam->update_member(k); }});
    adam->end_step();
  }

  void use(NetworkImplementation impl) {
    policy->options.implementation(impl);
    target->options.implementation(impl);
  }
};

void update_and_act_levers(const std::vector<std::string>& models, const BenchReport& report,
                           int reps) {
  for (const std::string& model : models) {
    for (const int64_t k : {1, 16}) {
      Learner l(model, k, NetworkImplementation::kReference, 4096);
      l.fill(2000);
      const int calls = std::max(20, reps / static_cast<int>(k));
      const auto update = interleaved_us({[&] {
                                            l.use(NetworkImplementation::kReference);
                                            l.trainer_update();
                                          },
                                          [&] {
                                            l.use(NetworkImplementation::kFast);
                                            l.trainer_update();
                                          },
                                          [&] {
                                            l.use(NetworkImplementation::kFast);
                                            l.regress_update();
                                          }},
                                         15, calls);
      const char* update_names[] = {"reference", "fast_head", "fast_regress"};
      for (int i = 0; i < 3; ++i) {
        report({"update_us", "CartPole-v1", fmt::format("{}/{}", model, update_names[i]), k,
                update[i]});
      }
      report({"agent_updates_per_s", "CartPole-v1", fmt::format("{}/fast_regress", model), k,
              static_cast<double>(k) / update[2] * 1e6});

      // The acting step in tensor ops (features_with_stats + head), the same calls on
      // the fast network, and the fast path's pointer calls.
      QNetwork& q = l.policy;
      const int64_t f = q->feature_dim();
      torch::Tensor obs_batch = torch::zeros({k, 1, 4});
      torch::Tensor phi_batch = torch::zeros({k, 1, f});
      std::vector<float> obs(static_cast<std::size_t>(k * 4)), phi(k * f);
      for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = 0.01F * static_cast<float>(i % 7);
      std::vector<int64_t> clamped(k), actions(k);
      int64_t sink = 0;
      const auto tensor_step = [&] {
        torch::InferenceMode guard;
        std::copy(obs.begin(), obs.end(), obs_batch.data_ptr<float>());
        const FeatureBatch fb = q->features_with_stats(obs_batch);
        std::copy_n(fb.features.data_ptr<float>(), k * f, phi.begin());
        const int64_t* c = fb.clamped.data_ptr<int64_t>();
        std::copy(phi.begin(), phi.end(), phi_batch.data_ptr<float>());
        const torch::Tensor qv = q->head(phi_batch);
        const float* v = qv.data_ptr<float>();
        for (int64_t m = 0; m < k; ++m) {
          sink += c[m] + (std::max_element(v + 2 * m, v + 2 * m + 2) - (v + 2 * m));
        }
      };
      const auto act = interleaved_us({[&] {
                                         l.use(NetworkImplementation::kReference);
                                         tensor_step();
                                       },
                                       [&] {
                                         l.use(NetworkImplementation::kFast);
                                         tensor_step();
                                       },
                                       [&] {
                                         l.use(NetworkImplementation::kFast);
                                         q->features_into(obs.data(), phi.data(), clamped.data());
                                         q->greedy_actions(phi.data(), actions.data());
                                         sink += actions[0] + clamped[0];
                                       }},
                                      15, calls * 10);
      if (sink == -1) fmt::print("");
      const char* act_names[] = {"reference", "fast_tensor_calls", "fast_pointer_calls"};
      for (int i = 0; i < 3; ++i) {
        report({"act_us", "CartPole-v1", fmt::format("{}/{}", model, act_names[i]), k, act[i]});
      }
      // Its two halves: phi of the states (features_with_stats vs features_into), and the
      // greedy action (head + argmax vs greedy_actions).
      const auto feat = interleaved_us(
          {[&] {
             l.use(NetworkImplementation::kReference);
             torch::InferenceMode guard;
             std::copy(obs.begin(), obs.end(), obs_batch.data_ptr<float>());
             const FeatureBatch fb = q->features_with_stats(obs_batch);
             sink += fb.clamped.data_ptr<int64_t>()[0] + (fb.features.data_ptr<float>()[0] > 0);
           },
           [&] {
             l.use(NetworkImplementation::kFast);
             torch::InferenceMode guard;
             std::copy(obs.begin(), obs.end(), obs_batch.data_ptr<float>());
             const FeatureBatch fb = q->features_with_stats(obs_batch);
             sink += fb.clamped.data_ptr<int64_t>()[0] + (fb.features.data_ptr<float>()[0] > 0);
           },
           [&] {
             l.use(NetworkImplementation::kFast);
             q->features_into(obs.data(), phi.data(), clamped.data());
             sink += clamped[0];
           }},
          15, calls * 10);
      for (int i = 0; i < 3; ++i) {
        report(
            {"features_us", "CartPole-v1", fmt::format("{}/{}", model, act_names[i]), k, feat[i]});
      }
    }
  }
}

// One state per member through the MLP with plain loops (out[j] += x[i] * W[i][j], i in order;
// the compiler vectorises over j): no BLAS call. Not bit-identical to the GEMM (OpenBLAS
// accumulates with FMA in its own order), hence only measured here.
void plain_loop_q(QNetwork& q, const float* phi, float* out, std::vector<float>& h) {
  const int64_t k_pop = q->options.population();
  std::vector<torch::Tensor> weights, biases;
  for (const auto& item : q->named_parameters()) {
    (item.key().find("weight") != std::string::npos ? weights : biases).push_back(item.value());
  }
  int64_t widest = 0;
  for (const auto& w : weights) widest = std::max(widest, w.size(2));
  h.resize(static_cast<std::size_t>(2 * widest));
  for (int64_t k = 0; k < k_pop; ++k) {
    const float* in = phi + k * weights[0].size(1);
    for (std::size_t l = 0; l < weights.size(); ++l) {
      const int64_t n_in = weights[l].size(1), n_out = weights[l].size(2);
      const float* w = weights[l].data_ptr<float>() + k * weights[l].stride(0);
      const float* b = biases[l].data_ptr<float>() + k * biases[l].stride(0);
      const bool last = l + 1 == weights.size();
      float* o = last ? out + k * n_out : h.data() + (l % 2) * widest;
      for (int64_t j = 0; j < n_out; ++j) o[j] = b[j];
      for (int64_t i = 0; i < n_in; ++i) {
        const float xi = in[i];
        for (int64_t j = 0; j < n_out; ++j) o[j] += xi * w[i * n_out + j];
      }
      if (!last) kernels::relu_inplace(o, n_out);
      in = o;
    }
  }
}

// Acting with plain loops instead of the GEMM: time, and how often the Q-values' bits and the
// greedy action differ from the GEMM path's on states visited by a random policy.
void plain_loop_levers(const std::vector<std::string>& models, const BenchReport& report,
                       int reps) {
  for (const std::string& model : models) {
    for (const int64_t k : {1, 16}) {
      Learner l(model, k, NetworkImplementation::kFast, 16);
      QNetwork& q = l.policy;
      const int64_t f = q->feature_dim();
      std::vector<float> phi(k * f), q_gemm(k * 2), q_loop(k * 2), h;
      std::vector<int64_t> actions(k);
      CartPole env;
      Rng rng(3, Stream::kEnvReset);
      auto obs = env.reset(rng);
      int64_t values = 0, bits_differ = 0, flips = 0;
      for (int s = 0; s < 20000 / static_cast<int>(k); ++s) {
        std::vector<float> o(k * 4);
        for (int64_t m = 0; m < k; ++m) std::copy(obs.begin(), obs.end(), o.begin() + m * 4);
        q->features_into(o.data(), phi.data());
        q->greedy_actions(phi.data(), actions.data(), q_gemm.data());
        plain_loop_q(q, phi.data(), q_loop.data(), h);
        for (int64_t m = 0; m < k; ++m) {
          bits_differ +=
              (q_gemm[2 * m] != q_loop[2 * m]) + (q_gemm[2 * m + 1] != q_loop[2 * m + 1]);
          values += 2;
          flips += (q_loop[2 * m + 1] > q_loop[2 * m] ? 1 : 0) != actions[m];
        }
        const auto r = env.step(static_cast<int>(rng.uniform_int(2)));
        obs = (r.terminated || r.truncated) ? env.reset(rng) : r.obs;
      }
      const int calls = std::max(100, reps * 10 / static_cast<int>(k));
      const auto us =
          interleaved_us({[&] { q->greedy_actions(phi.data(), actions.data(), q_gemm.data()); },
                          [&] { plain_loop_q(q, phi.data(), q_loop.data(), h); }},
                         15, calls);
      report({"greedy_us", "CartPole-v1", fmt::format("{}/gemm", model), k, us[0]});
      report({"greedy_us", "CartPole-v1", fmt::format("{}/plain_loops", model), k, us[1]});
      report({"plain_loop_q_bits_differ_fraction", "CartPole-v1", model, k,
              static_cast<double>(bits_differ) / static_cast<double>(values)});
      report({"plain_loop_action_flips", "CartPole-v1", model, k, static_cast<double>(flips)});
    }
  }
}

// The pieces of an update on their own, K = 1: targets (head + amax + where vs max_q + a loop)
// and the three bias-gradient sums of a backward (at::sum vs kernels::sum_rows).
void piece_levers(const std::vector<std::string>& models, const BenchReport& report, int reps) {
  for (const std::string& model : models) {
    Learner l(model, 1, NetworkImplementation::kFast, 4096);
    l.fill(2000);
    const ReplayBatch& batch = l.replay->sample(l.replay_rngs);
    std::vector<float> m(64), y(64);
    const auto gamma = static_cast<float>(kGamma);
    const auto targets =
        interleaved_us({[&] {
                          torch::InferenceMode guard;
                          const torch::Tensor next_max = l.target->head(batch.next_phi).amax(2);
                          const auto t = torch::where(batch.terminated, batch.reward,
                                                      batch.reward + kGamma * next_max);
                          m[0] += t.data_ptr<float>()[0];
                        },
                        [&] {
                          l.target->max_q(batch.next_phi, m.data());
                          const float* r = batch.reward.data_ptr<float>();
                          const bool* term = batch.terminated.data_ptr<bool>();
                          for (int i = 0; i < 64; ++i) y[i] = term[i] ? r[i] : r[i] + m[i] * gamma;
                        }},
                       15, reps);
    report({"targets_us", "CartPole-v1", fmt::format("{}/fast_head_amax_where", model), 1,
            targets[0]});
    report({"targets_us", "CartPole-v1", fmt::format("{}/max_q_loop", model), 1, targets[1]});
  }
  // Bias sums of one backward (64 x 64, 64 x 64, 64 x 2).
  const auto g64 = torch::randn({1, 64, 64});
  const auto g2 = torch::randn({1, 64, 2});
  std::vector<float> out(64);
  const int64_t vec = fused_mlp_sum_vec_size() > 0 ? fused_mlp_sum_vec_size() : 8;
  const auto sums = interleaved_us(
      {[&] {
         torch::InferenceMode guard;
         out[0] += g64.sum(1, true).data_ptr<float>()[0] + g64.sum(1, true).data_ptr<float>()[0] +
                   g2.sum(1, true).data_ptr<float>()[0];
       },
       [&] {
         kernels::sum_rows(g64.data_ptr<float>(), 64, 64, vec, out.data());
         kernels::sum_rows(g64.data_ptr<float>(), 64, 64, vec, out.data());
         kernels::sum_rows(g2.data_ptr<float>(), 64, 2, vec, out.data());
       }},
      15, reps * 5);
  report({"bias_sums_us", "CartPole-v1", "3_layers/at_sum", 1, sums[0]});
  report({"bias_sums_us", "CartPole-v1", "3_layers/sum_rows", 1, sums[1]});
}

// train() of one CartPole run with network.implementation = impl.
double trainer_sps(const std::filesystem::path& dir, const std::string& model, int64_t steps,
                   NetworkImplementation impl) {
  RunConfig c = bench_config("CartPole-v1", model, dir);
  c.budget.steps = steps;
  c.network.implementation = impl;
  const TrainResult r = train(members_of(c, 1), TrainOptions{.overwrite = true, .quiet = true});
  std::filesystem::remove_all(dir);
  return static_cast<double>(steps) / r.wall_s;
}

// Dqn's training loop for K = 1 (epsilon-greedy, env step, phi(s') once,
// replay, one update per step after learning_starts, target copy every C), with every
// per-step network call either the tensor calls on the reference network or the
// fast path's pointer calls. No logging, evaluation or checkpoints.
double loop_sps(const std::string& model, int64_t steps, bool fast) {
  const RunConfig c = bench_config("CartPole-v1", model, "/tmp");
  Learner l(model, 1, fast ? NetworkImplementation::kFast : NetworkImplementation::kReference,
            c.dqn.replay_capacity);
  QNetwork& q = l.policy;
  const int64_t f = q->feature_dim();
  CartPole env;
  Rng reset_rng(0, Stream::kEnvReset), explore_rng(0, Stream::kExploration);
  std::vector<float> phi(f), phi_next(f);
  int64_t clamped = 0;
  torch::Tensor obs_t = torch::zeros({1, 1, 4});
  torch::Tensor phi_t = torch::zeros({1, 1, f});
  const auto features = [&](const CartPole::Obs& o, std::vector<float>& out) {
    if (fast) {
      q->features_into(o.data(), out.data(), &clamped);
      return;
    }
    torch::InferenceMode guard;
    std::copy(o.begin(), o.end(), obs_t.data_ptr<float>());
    const FeatureBatch fb = q->features_with_stats(obs_t);
    std::copy_n(fb.features.data_ptr<float>(), f, out.begin());
    clamped += fb.clamped.data_ptr<int64_t>()[0];
  };
  features(env.reset(reset_rng), phi);
  const auto t0 = std::chrono::steady_clock::now();
  for (int64_t step = 0; step < steps;) {
    const double eps = step >= c.exploration.decay_steps
                           ? c.exploration.epsilon_end
                           : c.exploration.epsilon_start +
                                 (c.exploration.epsilon_end - c.exploration.epsilon_start) *
                                     static_cast<double>(step) / c.exploration.decay_steps;
    int64_t action = 0;
    if (explore_rng.uniform01() < eps) {
      action = static_cast<int64_t>(explore_rng.uniform_int(2));
    } else if (fast) {
      q->greedy_actions(phi.data(), &action);
    } else {
      torch::InferenceMode guard;
      std::copy(phi.begin(), phi.end(), phi_t.data_ptr<float>());
      const torch::Tensor qv = q->head(phi_t);
      const float* v = qv.data_ptr<float>();
      action = std::max_element(v, v + 2) - v;
    }
    const auto r = env.step(static_cast<int>(action));
    features(r.obs, phi_next);
    l.replay->store(0, phi.data(), action, static_cast<float>(r.reward), phi_next.data(),
                    r.terminated);
    l.replay->advance();
    phi.swap(phi_next);
    ++step;
    if (step >= c.dqn.learning_starts) fast ? l.regress_update() : l.trainer_update();
    if (step % c.dqn.target_update_every == 0) {
      torch::NoGradGuard no_grad;
      l.target_flat->data().copy_(l.policy_flat->data());
    }
    if (r.terminated || r.truncated) features(env.reset(reset_rng), phi);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (clamped == -1) fmt::print("");
  return static_cast<double>(steps) / wall;
}

void end_to_end(const BenchOptions& o, const std::filesystem::path& dir,
                const BenchReport& report) {
  for (const std::string& model : o.network_models) {
    std::vector<double> sps[4];
    for (int r = 0; r < o.network_repeats; ++r) {  // interleaved: A B C D A B C D ...
      sps[0].push_back(trainer_sps(dir, model, o.e2e_steps, NetworkImplementation::kReference));
      sps[1].push_back(trainer_sps(dir, model, o.e2e_steps, NetworkImplementation::kFast));
      sps[2].push_back(loop_sps(model, o.e2e_steps, false));
      sps[3].push_back(loop_sps(model, o.e2e_steps, true));
    }
    report({"train_sps", "CartPole-v1", fmt::format("{}/reference", model), 1, median(sps[0])});
    report({"train_sps", "CartPole-v1", fmt::format("{}/fast", model), 1, median(sps[1])});
    report(
        {"loop_sps", "CartPole-v1", fmt::format("{}/reference_calls", model), 1, median(sps[2])});
    report({"loop_sps", "CartPole-v1", fmt::format("{}/fast_pointer_calls", model), 1,
            median(sps[3])});
  }
}

}  // namespace

void network_benchmarks(const BenchOptions& o, const std::filesystem::path& dir,
                        const BenchReport& report) {
  install_torch_warning_filter();
  if (o.network) {
    report({"fused_mlp_sum_vec_size", "-", "-", 1, static_cast<double>(fused_mlp_sum_vec_size())});
    head_levers(o.network_models, report, o.update_reps);
    update_and_act_levers(o.network_models, report, o.update_reps);
    piece_levers(o.network_models, report, o.update_reps);
    plain_loop_levers(o.network_models, report, o.update_reps);
  }
  if (o.network_e2e) end_to_end(o, dir, report);
}

}  // namespace chdqn
