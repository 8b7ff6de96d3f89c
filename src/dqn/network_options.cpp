#include "dqn/network_options.h"

#include <algorithm>

#include <torch/torch.h>

#include "dqn/resources.h"
#include "envs/registry.h"

namespace chdqn {

QNetworkOptions network_options(const RunConfig& c, const EnvSpec& spec, int64_t population) {
  // Registered environments may choose their actions in the config (Pendulum's torque levels);
  // tests' hand-made environments have their spec's count.
  const bool registered = std::find(kEnvIds.begin(), kEnvIds.end(), spec.id) != kEnvIds.end();
  QNetworkOptions o(spec.obs_dim, registered ? num_actions(c) : spec.num_actions);
  o.hidden(hidden_sizes(c))
      .basis(c.network.basis)
      .degree(c.network.degree)
      .basis_values(network_basis_args(c, spec.obs_dim).values)
      .normalize_input(c.network.normalize_input)
      .layer_norm(c.network.layer_norm)
      .population(population)
      .implementation(c.network.implementation);
  if (basis_spec(c.network.basis).normalizes || c.network.normalize_input) {
    o.low(c.normalizer.low).high(c.normalizer.high);
  }
  return o;
}

int64_t count_network_parameters(const RunConfig& config) {
  QNetwork q(network_options(config, env_spec(config.env), 1));
  return count_parameters(*q);
}

}  // namespace chdqn
