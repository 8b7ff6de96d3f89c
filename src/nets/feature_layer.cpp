#include "nets/feature_layer.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/nn/module.h>

namespace chdqn {

BasisModule make_basis_module(const BasisSpec& spec, const FeatureLayerArgs& args) {
  if (spec.make_module == nullptr) return {};
  BasisModule m{.module = spec.make_module(args)};
  m.layer = dynamic_cast<FeatureLayer*>(m.module.get());
  if (m.layer == nullptr) {
    throw std::logic_error(fmt::format(
        "basis {}: its module is not a FeatureLayer (nets/feature_layer.h)", spec.name));
  }
  return m;
}

double standard_normal(Rng& rng) {
  // 1 - U in (0, 1]: log never sees 0.
  const double u1 = 1.0 - rng.uniform01();
  const double u2 = rng.uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace chdqn
