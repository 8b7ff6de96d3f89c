// The feature bases a QNetwork can put between its input normaliser and its MLP, as a
// registry (no LibTorch here: the config layer, the memory estimate and the docs read it).
//
//   obs s ──► z = clamp(2 (s - low) / (high - low) - 1, -1, 1) ──► basis ──► phi ──► MLP
//
// A basis is one file pair under nets/bases/ (its torch::nn module - the reference, whose
// gradients come from autograd - its optional plain-loop kernel and its BasisSpec) plus one
// line in nets/bases/registry.cpp. Everything else is derived from the spec: the allowed
// values of network.basis, the model label, the feature and parameter counts, the keys of the
// basis' own (network.<basis>.<key>, written only when the basis is selected), the docs table,
// `chdqn params` and the tests every registered basis gets (docs/extending.md).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace torch::nn {
class Module;
}

namespace chdqn {

// A key of a basis' own: network.<basis>.<name> in a run config.
struct BasisKey {
  std::string_view name;  // "sigma"
  bool integer = false;   // an integer key (held as a double, exactly)
  double lo = 0;          // the allowed values: [lo, hi], or (lo, hi] with lo_open
  double hi = 0;
  bool lo_open = false;
  double default_value = 0;
  double (*default_for)(int64_t obs_dim) = nullptr;  // a default that depends on the env
  std::string_view default_doc;  // the docs' default column when default_for is set
  std::string_view doc;
};

// A basis' own keys' values by name ("sigma" -> 3.14).
using BasisValues = std::map<std::string, double, std::less<>>;

// The values a basis is built with: the state's dimensions, the degree N and its own keys'
// values by name (every key present: the defaults filled in).
struct BasisArgs {
  int64_t obs_dim = 0;
  int64_t degree = 0;
  int64_t first_hidden = 0;  // the width of the MLP's first hidden layer
  BasisValues values;
  double value(std::string_view key) const;  // throws std::logic_error for a key not given
};

// What a basis' torch module is built from (the torch side: nets/feature_layer.h).
struct FeatureLayerArgs {
  BasisArgs basis;
  int64_t population = 1;  // K: per-member parameters and buffers have a leading K dimension
};

struct BasisSpec {
  std::string_view name;         // the value of network.basis: "chebyshev"
  std::string_view module_name;  // its submodule's name in a QNetwork (model.pt): "chebyshev"
  std::string_view label;        // the label family: "cheb" (cheb4 with uses_degree), "rff"
  std::string_view doc;          // one line (Markdown) for the docs' basis table
  bool uses_degree = true;       // network.degree N is part of the basis and of its label
  bool normalizes = true;        // the normaliser comes first (every basis but none)
  // Learned: the basis has trainable parameters, so phi depends on them; the replay memory
  // stores z (the normalised state) and the basis runs in every forward pass. Fixed bases
  // are computed once per environment step and their phi stored (Algorithm 1's "use
  // preprocessed features").
  bool learned = false;
  // The basis is the network's first hidden layer (chebyshev_kan: it replaces the first
  // Linear): its output has the first hidden width and is followed by the activation.
  bool first_hidden_layer = false;
  std::vector<BasisKey> keys;
  // phi's length per state; a value above `max_features` is refused by validate().
  int64_t (*feature_count)(const BasisArgs&) = nullptr;
  // Trainable parameters of the basis itself, per member (0 for a fixed basis).
  int64_t (*parameter_count)(const BasisArgs&) = [](const BasisArgs&) -> int64_t { return 0; };
  int64_t max_features = 1 << 16;
  // The problem with these values beyond each key's range ("" if none): rbf needs N >= 1.
  std::string (*problem)(const BasisArgs&) = nullptr;
  // The module (the reference implementation); defined in the basis' .cpp with LibTorch.
  std::shared_ptr<torch::nn::Module> (*make_module)(const FeatureLayerArgs&) = nullptr;
};

// A key's default for a state of obs_dim dimensions.
double key_default(const BasisKey& key, int64_t obs_dim);

// The arguments of `spec` for these sizes: `given` values (keys of the spec only), every other
// key at its default.
BasisArgs make_basis_args(const BasisSpec& spec, int64_t obs_dim, int64_t degree,
                          int64_t first_hidden, const BasisValues& given = {});

// Every registered basis, in the registry's order (nets/bases/registry.cpp).
std::span<const BasisSpec* const> bases();

// Adds a basis that is not in the built-in list (nets/bases/registry.cpp) - a test's, a
// plugin's - once, at a program's start, before any config is read (the config schema, the
// labels and the docs tables are made from the registry the first time they are used). Returns
// false, registering nothing, if a basis of that name exists. `spec` must outlive the program.
bool register_basis(const BasisSpec& spec);

// The basis named `name`, or nullptr.
const BasisSpec* find_basis(std::string_view name);

// The basis named `name`; std::invalid_argument naming the registered ones if there is none.
const BasisSpec& basis_spec(std::string_view name);

// The names of the registered bases, comma separated ("none, chebyshev, ...").
std::string basis_names();

// The registered names of the bases the paper and its v2 controls use.
inline constexpr std::string_view kNoBasis = "none";
inline constexpr std::string_view kChebyshev = "chebyshev";

}  // namespace chdqn
