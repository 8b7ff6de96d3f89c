#include "nets/param_table.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "envs/registry.h"
#include "nets/q_network.h"

namespace chdqn {

std::vector<int64_t> paper_hidden_sizes(const std::string& env_id) {
  if (env_id == "Acrobot-v1") return {128, 128};
  return {64, 64};
}

std::vector<ParamRow> paper_parameter_table() {
  struct Paper {
    const char* env;
    const char* model;
    int degree;  // -1: MLP
    int64_t params;
  };
  static constexpr Paper kPaper[] = {
      {"CartPole-v1", "mlp", -1, 4610},     {"CartPole-v1", "cheb4", 4, 5634},
      {"CartPole-v1", "cheb6", 6, 6146},    {"CartPole-v1", "cheb8", 8, 6658},
      {"MountainCar-v0", "mlp", -1, 4483},  {"MountainCar-v0", "cheb4", 4, 5027},
      {"MountainCar-v0", "cheb6", 6, 5355}, {"MountainCar-v0", "cheb8", 8, 5683},
      {"Acrobot-v1", "mlp", -1, 17411},     {"Acrobot-v1", "cheb4", 4, 19715},
      {"Acrobot-v1", "cheb6", 6, 21251},    {"Acrobot-v1", "cheb8", 8, 22787},
  };
  std::vector<ParamRow> rows;
  for (const Paper& p : kPaper) {
    const EnvSpec& spec = env_spec(p.env);
    const auto hidden = paper_hidden_sizes(p.env);
    QNetworkOptions opt(spec.obs_dim, spec.num_actions);
    opt.hidden(hidden);
    if (p.degree >= 0) {
      // The bounds do not change the count; the real ones come from the run config.
      opt.basis(std::string(kChebyshev))
          .degree(p.degree)
          .low(std::vector<double>(spec.obs_dim, -1.0))
          .high(std::vector<double>(spec.obs_dim, 1.0));
    }
    QNetwork net(opt);
    rows.push_back(ParamRow{.env_id = p.env,
                            .model = p.model,
                            .architecture = fmt::format("{}-{}-{}", net->feature_dim(),
                                                        fmt::join(hidden, "-"), spec.num_actions),
                            .ours = count_parameters(*net),
                            .paper = p.params});
  }
  return rows;
}

}  // namespace chdqn
