// Checkpoints: everything a population member needs to continue its run exactly where it
// stopped, as one record of named fields, written to <run>/checkpoint.pt with a checksum.
//
// The fields are listed once, in the code that owns them: the algorithm lists its state
// (weights, Adam moments, replay memory, RNG streams, environment, current episode) in
// Dqn<Env>::visit_state, the run-management room lists its own (episode history, evaluation
// stream, CSV byte counts) in PopulationRun. Both list them through a `StateIO`, which either
// captures the live values into a record or applies a record to the live values - so capture,
// apply and serialisation all come from that one list, and a record with a field missing,
// extra, of the wrong type or of the wrong shape is refused by name.
//
// File format (version 2): a LibTorch archive (the record's tensors, plus its other fields as
// JSON) followed by a 20-byte trailer: the archive's length (8 bytes, little endian), its
// CRC-32 (4 bytes) and the magic "chdqnck2". The checksum is verified before anything is
// parsed, so a torn write or flipped bytes are caught by name. The previous checkpoint is kept
// as checkpoint.prev.pt until the next one is complete; a bad latest checkpoint falls back to it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <torch/types.h>
#include <nlohmann/json.hpp>

#include "core/rng.h"

namespace chdqn {

// A checkpoint's content: named scalars, lists and strings (JSON) and named tensors.
class StateRecord {
 public:
  nlohmann::json& values() { return values_; }
  const nlohmann::json& values() const { return values_; }
  std::map<std::string, torch::Tensor>& tensors() { return tensors_; }
  const std::map<std::string, torch::Tensor>& tensors() const { return tensors_; }
  // Every field name in the record (values and tensors), sorted.
  std::vector<std::string> names() const;

 private:
  nlohmann::json values_ = nlohmann::json::object();
  std::map<std::string, torch::Tensor> tensors_;
};

// Raised for a record that does not fit the state it is applied to.
class CheckpointMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One list of fields, two directions: capture (live -> record) or apply (record -> live).
class StateIO {
 public:
  static StateIO capture(StateRecord& out) { return StateIO(&out, nullptr); }
  static StateIO apply(const StateRecord& in) { return StateIO(nullptr, &in); }
  bool applying() const { return in_ != nullptr; }

  // A plain value: int64_t, double, bool, std::string, std::vector<double|float|int64_t>, or
  // std::optional of a scalar.
  template <class T>
  void field(std::string_view name, T& live) {
    if (out_ != nullptr) {
      put(name, live);
    } else {
      live = get<T>(name);
    }
  }
  void field(std::string_view name, Rng& rng);
  // A live tensor view: captured as a copy, applied by copying into the view (same shape).
  void tensor(std::string_view name, const torch::Tensor& live_view);

  // After apply: throws CheckpointMismatch naming the record's fields nobody asked for.
  void finish_apply() const;

 private:
  StateIO(StateRecord* out, const StateRecord* in) : out_(out), in_(in) {}
  template <class T>
  void put(std::string_view name, const T& v) {
    out_->values()[std::string(name)] = optional_json(v);
  }
  template <class T>
  T get(std::string_view name) {
    const nlohmann::json& j = value(name);
    try {
      if constexpr (is_optional<T>::value) {
        return j.is_null() ? T{} : T(j.get<typename T::value_type>());
      } else {
        return j.get<T>();
      }
    } catch (const nlohmann::json::exception&) {
      throw CheckpointMismatch("field '" + std::string(name) + "' has the wrong type");
    }
  }
  const nlohmann::json& value(std::string_view name);
  template <class T>
  struct is_optional : std::false_type {};
  template <class T>
  struct is_optional<std::optional<T>> : std::true_type {};
  template <class T>
  static nlohmann::json optional_json(const T& v) {
    if constexpr (is_optional<T>::value) {
      return v ? nlohmann::json(*v) : nlohmann::json();
    } else {
      return nlohmann::json(v);
    }
  }

  StateRecord* out_;
  const StateRecord* in_;
  std::vector<std::string> used_;
};

inline constexpr const char* kCheckpointFile = "checkpoint.pt";
inline constexpr const char* kPreviousCheckpointFile = "checkpoint.prev.pt";

// Writes <run_dir>/checkpoint.pt atomically (a temporary, fsync, then the old checkpoint.pt
// linked as checkpoint.prev.pt and the temporary renamed over checkpoint.pt), so once a run has
// a checkpoint.pt it always has one. On failure the temporaries are removed, the previous
// checkpoints are untouched, and std::runtime_error names the file.
void save_checkpoint(const std::filesystem::path& run_dir, const StateRecord& record);

// Reads and verifies a checkpoint; throws std::runtime_error "<file>: corrupt checkpoint: ..."
// (torn, bad checksum, not a chdqn checkpoint, unsupported format).
StateRecord load_checkpoint(const std::filesystem::path& file);

// The checkpoint files of a run folder, newest first (checkpoint.pt, checkpoint.prev.pt).
std::vector<std::filesystem::path> checkpoint_files(const std::filesystem::path& run_dir);

}  // namespace chdqn
