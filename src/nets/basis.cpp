#include "nets/basis.h"

#include <stdexcept>

#include <fmt/format.h>

namespace chdqn {

double BasisArgs::value(std::string_view key) const {
  const auto it = values.find(key);
  if (it == values.end()) {
    throw std::logic_error(fmt::format("BasisArgs: no value for the basis key '{}'", key));
  }
  return it->second;
}

double key_default(const BasisKey& key, int64_t obs_dim) {
  return key.default_for != nullptr ? key.default_for(obs_dim) : key.default_value;
}

BasisArgs make_basis_args(const BasisSpec& spec, int64_t obs_dim, int64_t degree,
                          int64_t first_hidden, const BasisValues& given) {
  BasisArgs a{.obs_dim = obs_dim, .degree = degree, .first_hidden = first_hidden};
  for (const BasisKey& k : spec.keys) {
    const auto it = given.find(k.name);
    a.values[std::string(k.name)] = it != given.end() ? it->second : key_default(k, obs_dim);
  }
  for (const auto& [name, v] : given) {
    if (!a.values.contains(name)) {
      throw std::invalid_argument(fmt::format("basis {} has no key '{}'", spec.name, name));
    }
  }
  return a;
}

const BasisSpec* find_basis(std::string_view name) {
  for (const BasisSpec* b : bases()) {
    if (b->name == name) return b;
  }
  return nullptr;
}

std::string basis_names() {
  std::string out;
  for (const BasisSpec* b : bases()) {
    if (!out.empty()) out += ", ";
    out += b->name;
  }
  return out;
}

const BasisSpec& basis_spec(std::string_view name) {
  if (const BasisSpec* b = find_basis(name)) return *b;
  throw std::invalid_argument(
      fmt::format("unknown basis '{}' (registered: {})", name, basis_names()));
}

}  // namespace chdqn
