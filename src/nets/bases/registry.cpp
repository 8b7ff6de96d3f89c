// The registered feature bases (nets/basis.h), in the order the docs and `chdqn params` list
// them. Adding a basis is its file pair under nets/bases/ and one line here,
// X(<name>) for the function <name>_basis() its .cpp defines (docs/extending.md).
#include <vector>

#include "nets/basis.h"

// clang-format off
#define CHDQN_BASES(X) \
  X(none)              \
  X(chebyshev)         \
  X(fourier)           \
  X(fourier_coupled)   \
  X(legendre)          \
  X(rbf)               \
  X(random_fourier)    \
  X(learned_fourier)   \
  X(chebyshev_kan)     \
  /* a new basis: one line above this one */
// clang-format on

namespace chdqn {

#define CHDQN_DECLARE_BASIS(name) const BasisSpec& name##_basis();
CHDQN_BASES(CHDQN_DECLARE_BASIS)
#undef CHDQN_DECLARE_BASIS

namespace {

std::vector<const BasisSpec*>& registry() {
#define CHDQN_BASIS_ENTRY(name) &name##_basis(),
  static std::vector<const BasisSpec*> kBases = {CHDQN_BASES(CHDQN_BASIS_ENTRY)};
#undef CHDQN_BASIS_ENTRY
  return kBases;
}

}  // namespace

std::span<const BasisSpec* const> bases() { return registry(); }

bool register_basis(const BasisSpec& spec) {
  if (find_basis(spec.name) != nullptr) return false;
  registry().push_back(&spec);
  return true;
}

}  // namespace chdqn
