// none: no basis - the state itself (the standard DQN baseline), or with
// network.normalize_input the normalised state (the mlp_norm control). D features.
#include "nets/basis.h"

namespace chdqn {

const BasisSpec& none_basis() {
  static const BasisSpec kSpec{
      .name = "none",
      .label = "mlp",
      .doc = "the standard DQN: the raw state (or, with `normalize_input`, the normalised one)",
      .uses_degree = false,
      .normalizes = false,
      .feature_count = [](const BasisArgs& a) { return a.obs_dim; },
  };
  return kSpec;
}

}  // namespace chdqn
