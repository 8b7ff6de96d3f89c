#include "dqn/resources.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "dqn/train.h"
#include "envs/registry.h"
#include "nets/basis.h"

namespace chdqn {

BasisArgs network_basis_args(const RunConfig& c, int64_t obs_dim) {
  const int64_t first_hidden = c.network.hidden.empty() ? 0 : hidden_sizes(c).front();
  return make_basis_args(basis_spec(c.network.basis), obs_dim, c.network.degree, first_hidden,
                         selected_basis_values(c.network));
}

BasisArgs network_basis_args(const RunConfig& c) {
  return network_basis_args(c, env_spec(c.env).obs_dim);
}

int64_t feature_dim(const RunConfig& config, int64_t obs_dim) {
  return basis_spec(config.network.basis).feature_count(network_basis_args(config, obs_dim));
}

int64_t stored_feature_dim(const RunConfig& config, int64_t obs_dim) {
  return basis_spec(config.network.basis).learned ? obs_dim : feature_dim(config, obs_dim);
}

int64_t num_actions(const RunConfig& config) {
  // Environments whose actions are chosen at construction (Pendulum's torque levels) are built
  // once to ask them; the others have their spec's count.
  return visit_env(config.env, [&]<Environment E>() -> int64_t {
    if constexpr (std::is_constructible_v<E, std::vector<double>>) {
      return E(config.pendulum.torque_levels).num_actions();
    } else {
      return E::kSpec.num_actions;
    }
  });
}

namespace {

// Saturating arithmetic: absurd sizes must give absurd estimates, not overflow.
int64_t sat_mul(int64_t a, int64_t b) {
  if (a == 0 || b == 0) return 0;
  if (a > std::numeric_limits<int64_t>::max() / b) return std::numeric_limits<int64_t>::max();
  return a * b;
}
int64_t sat_add(int64_t a, int64_t b) {
  return a > std::numeric_limits<int64_t>::max() - b ? std::numeric_limits<int64_t>::max() : a + b;
}

int64_t mlp_parameters(int64_t in, const std::vector<int64_t>& hidden, int64_t actions,
                       bool layer_norm = false) {
  int64_t n = 0;
  for (const int64_t h : hidden) {
    n = sat_add(n, sat_add(sat_mul(in, h), h));
    if (layer_norm) n = sat_add(n, sat_mul(2, h));  // its gain and bias
    in = h;
  }
  return sat_add(n, sat_add(sat_mul(in, actions), actions));
}

}  // namespace

int matched_mlp_width(const RunConfig& config, int degree) {
  const int64_t obs_dim = env_spec(config.env).obs_dim;
  const int64_t actions = num_actions(config);
  const std::vector<int64_t> hidden(config.network.hidden.begin(), config.network.hidden.end());
  const int64_t target = mlp_parameters(obs_dim * (degree + 1), hidden, actions);  // cheb<degree>
  int best = 1;
  int64_t best_gap = std::numeric_limits<int64_t>::max();
  for (int w = 1; w <= 8192; ++w) {
    const std::vector<int64_t> wide(hidden.size(), w);
    const int64_t gap = std::abs(mlp_parameters(obs_dim, wide, actions) - target);
    if (gap < best_gap) {
      best_gap = gap;
      best = w;
    }
  }
  return best;
}

std::vector<int64_t> hidden_sizes(const RunConfig& c) {
  std::vector<int64_t> hidden(c.network.hidden.begin(), c.network.hidden.end());
  if (c.network.match_chebyshev_parameters) {
    std::fill(hidden.begin(), hidden.end(), matched_mlp_width(c, c.network.degree));
  }
  return hidden;
}

int64_t network_parameters(const RunConfig& c) {
  const BasisSpec& basis = basis_spec(c.network.basis);
  std::vector<int64_t> hidden = hidden_sizes(c);
  // A first-hidden-layer basis is that layer: the MLP starts at its output (and has its
  // LayerNorm, if any, after it).
  int64_t ln_first = 0;
  if (basis.first_hidden_layer && !hidden.empty()) {
    if (c.network.layer_norm) ln_first = 2 * hidden.front();
    hidden.erase(hidden.begin());
  }
  return sat_add(sat_add(mlp_parameters(feature_dim(c, env_spec(c.env).obs_dim), hidden,
                                        num_actions(c), c.network.layer_norm),
                         basis.parameter_count(network_basis_args(c))),
                 ln_first);
}

int64_t MemoryEstimate::per_member() const {
  return sat_add(replay_per_member, networks_per_member);
}

int64_t MemoryEstimate::total(int64_t population) const {
  return sat_add(sat_add(process, sat_mul(population, per_member())), checkpoint_transient);
}

MemoryEstimate estimate_memory(const RunConfig& c) {
  constexpr int64_t kFloat = 4;
  const int64_t obs_dim = env_spec(c.env).obs_dim;
  const int64_t f = feature_dim(c, obs_dim);
  // phi (or z), its next, a, r, done
  const int64_t row = sat_add(sat_mul(2 * kFloat, stored_feature_dim(c, obs_dim)), 8 + 4 + 1);
  MemoryEstimate e;
  e.replay_per_member = sat_mul(c.dqn.replay_capacity, row);
  // Weights, target weights, gradients and two Adam moments (5 P floats), and the activations
  // of a gradient step: the batch through every layer, forward and backward, policy and target
  // (generously 8 copies of the widest layer sizes).
  int64_t widths = f + num_actions(c);
  for (const int64_t h : hidden_sizes(c)) widths = sat_add(widths, h);
  e.networks_per_member = sat_add(sat_mul(5 * kFloat, network_parameters(c)),
                                  sat_mul(sat_mul(8 * kFloat, c.dqn.batch_size), widths));
  // Saving a checkpoint copies one member's replay rows, then serialises them (twice more).
  e.checkpoint_transient = sat_mul(3, e.replay_per_member);
  e.process = 256LL << 20;  // LibTorch's own ~170-200 MB resident set, and some slack
  return e;
}

namespace {

std::optional<int64_t> read_int(const std::string& file) {
  std::ifstream in(file);
  std::string text;
  if (!(in >> text) || text == "max") return std::nullopt;
  try {
    return std::stoll(text);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::optional<int64_t> available_memory(std::string* source) {
  std::optional<int64_t> best;
  std::string from;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  int64_t kb = 0;
  std::string unit;
  while (meminfo >> key >> kb >> unit) {
    if (key == "MemAvailable:") {
      best = kb * 1024;
      from = "MemAvailable in /proc/meminfo";
      break;
    }
  }
  // cgroup v2: this process's group limit (e.g. a Slurm job's --mem) minus what it uses.
  std::ifstream cg("/proc/self/cgroup");
  std::string line;
  while (std::getline(cg, line)) {
    if (line.rfind("0::", 0) != 0) continue;
    const std::string dir = "/sys/fs/cgroup" + line.substr(3);
    const auto max = read_int(dir + "/memory.max");
    const auto cur = read_int(dir + "/memory.current");
    if (max && cur && (!best || *max - *cur < *best)) {
      best = *max - *cur;
      from = fmt::format("the cgroup limit {}/memory.max", dir);
    }
  }
  if (source != nullptr) *source = from;
  return best;
}

void check_memory(const RunConfig& config, int64_t population, bool resume) {
  const MemoryEstimate e = estimate_memory(config);
  // Resuming holds every member's checkpoints (checkpoint.pt and checkpoint.prev.pt: two copies
  // of its replay rows) while choosing and restoring.
  const int64_t reading = resume ? sat_mul(2 * population, e.replay_per_member) : 0;
  const int64_t need = sat_add(e.total(population), reading);
  std::string source;
  const auto available = available_memory(&source);
  if (!available || need <= *available) return;
  throw BadInput(fmt::format(
      "{} run{} of this config need{} about {}: {} per run (replay memory {}, networks {}), {} "
      "while saving a checkpoint{}, {} for LibTorch; only {} is available ({}); train fewer "
      "seeds at once, or lower dqn.replay_capacity or network.hidden",
      population, population == 1 ? "" : "s", population == 1 ? "s" : "", format_bytes(need),
      format_bytes(e.per_member()), format_bytes(e.replay_per_member),
      format_bytes(e.networks_per_member), format_bytes(e.checkpoint_transient),
      resume ? fmt::format(", {} while reading the checkpoints", format_bytes(reading)) : "",
      format_bytes(e.process), format_bytes(*available), source));
}

std::string format_bytes(int64_t bytes) {
  if (bytes == std::numeric_limits<int64_t>::max()) return "9.2+ EB";  // saturated
  const double b = static_cast<double>(bytes);
  if (b >= 1e18) return fmt::format("{:.3g} EB", b / 1e18);
  if (b >= 1e15) return fmt::format("{:.3g} PB", b / 1e15);
  if (b >= 1e12) return fmt::format("{:.3g} TB", b / 1e12);
  if (b >= 1e9) return fmt::format("{:.3g} GB", b / 1e9);
  if (b >= 1e6) return fmt::format("{:.3g} MB", b / 1e6);
  return fmt::format("{:.3g} KB", b / 1e3);
}

}  // namespace chdqn
