#include "envs/registry.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace chdqn {

void throw_unknown_env(std::string_view id) {
  throw std::invalid_argument(
      fmt::format("unknown environment '{}' (known: {})", id, fmt::join(kEnvIds, ", ")));
}

const EnvSpec& env_spec(std::string_view id) {
  return visit_env(id, []<Environment E>() -> const EnvSpec& {
    static constexpr EnvSpec kSpec = E::kSpec;
    return kSpec;
  });
}

}  // namespace chdqn
