#include "envs/registry.h"

#include <algorithm>
#include <vector>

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

std::string_view short_env_name(std::string_view id) {
  const auto it = std::find_if(kEnvNames.begin(), kEnvNames.end(),
                               [&](const EnvName& n) { return n.id == id; });
  if (it == kEnvNames.end()) throw_unknown_env(id);
  return it->short_name;
}

std::string_view env_id_from_short(std::string_view short_name) {
  const auto it = std::find_if(kEnvNames.begin(), kEnvNames.end(),
                               [&](const EnvName& n) { return n.short_name == short_name; });
  if (it == kEnvNames.end()) {
    std::vector<std::string_view> known;
    for (const EnvName& n : kEnvNames) known.push_back(n.short_name);
    throw std::invalid_argument(fmt::format("unknown environment short name '{}' (known: {})",
                                            short_name, fmt::join(known, ", ")));
  }
  return it->id;
}

NormalizerBounds default_normalizer_bounds(std::string_view id) {
  return visit_env(id, []<Environment E>() {
    return NormalizerBounds{.low = E::kNormalizerLow, .high = E::kNormalizerHigh};
  });
}

}  // namespace chdqn
