#include "dqn/checkpoint.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <torch/torch.h>

#include "core/files.h"

namespace chdqn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kFormat = 2;
constexpr std::array<char, 8> kMagic = {'c', 'h', 'd', 'q', 'n', 'c', 'k', '2'};
constexpr std::size_t kTrailer = 8 + 4 + kMagic.size();

uint32_t crc32_of(const std::string& bytes) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  std::size_t done = 0;
  while (done < bytes.size()) {  // zlib takes uInt lengths
    const auto n = static_cast<uInt>(std::min<std::size_t>(bytes.size() - done, 1U << 30));
    crc = ::crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), n);
    done += n;
  }
  return static_cast<uint32_t>(crc);
}

template <class T>
void put_le(std::string& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

template <class T>
T get_le(const char* p) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<unsigned char>(p[i])) << (8 * i);
  }
  return v;
}

[[noreturn]] void corrupt(const fs::path& file, const std::string& why) {
  throw std::runtime_error(fmt::format("{}: corrupt checkpoint: {}", file.string(), why));
}

}  // namespace

std::vector<std::string> StateRecord::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_.items()) out.push_back(k);
  for (const auto& [k, v] : tensors_) out.push_back(k);
  std::sort(out.begin(), out.end());
  return out;
}

void StateIO::field(std::string_view name, Rng& rng) {
  if (out_ != nullptr) {
    const Rng::State& s = rng.state();
    out_->values()[std::string(name)] = std::vector<uint64_t>(s.begin(), s.end());
    return;
  }
  const json& j = value(name);
  std::vector<uint64_t> words;
  try {
    words = j.get<std::vector<uint64_t>>();
  } catch (const json::exception&) {
  }
  if (words.size() != 4)
    throw CheckpointMismatch("field '" + std::string(name) + "' is not an RNG state");
  rng.set_state({words[0], words[1], words[2], words[3]});
}

void StateIO::tensor(std::string_view name, const torch::Tensor& live_view) {
  const std::string key(name);
  if (out_ != nullptr) {
    out_->tensors()[key] = live_view.clone();
    return;
  }
  const auto it = in_->tensors().find(key);
  if (it == in_->tensors().end()) throw CheckpointMismatch("field '" + key + "' is missing");
  const torch::Tensor& saved = it->second;
  if (saved.sizes() != live_view.sizes() || saved.scalar_type() != live_view.scalar_type()) {
    throw CheckpointMismatch(fmt::format("field '{}' has shape {} {}, this run needs {} {}", key,
                                         saved.sizes(), c10::toString(saved.scalar_type()),
                                         live_view.sizes(),
                                         c10::toString(live_view.scalar_type())));
  }
  torch::NoGradGuard no_grad;
  live_view.copy_(saved);
  used_.push_back(key);
}

const json& StateIO::value(std::string_view name) {
  const std::string key(name);
  const auto it = in_->values().find(key);
  if (it == in_->values().end()) throw CheckpointMismatch("field '" + key + "' is missing");
  used_.push_back(key);
  return *it;
}

void StateIO::finish_apply() const {
  std::vector<std::string> extra;
  for (const auto& name : in_->names()) {
    if (std::find(used_.begin(), used_.end(), name) == used_.end()) extra.push_back(name);
  }
  if (!extra.empty()) {
    throw CheckpointMismatch(
        fmt::format("fields this run does not have: {}", fmt::join(extra, ", ")));
  }
}

void save_checkpoint(const fs::path& run_dir, const StateRecord& record) {
  torch::serialize::OutputArchive archive;
  json meta = {{"format", kFormat}, {"values", record.values()}};
  std::vector<std::string> tensor_names;
  for (const auto& [name, t] : record.tensors()) tensor_names.push_back(name);
  meta["tensors"] = tensor_names;
  archive.write("meta", c10::IValue(meta.dump()));
  for (const auto& [name, t] : record.tensors()) archive.write(name, t.contiguous());
  std::ostringstream buffer;
  archive.save_to(buffer);
  std::string bytes = std::move(buffer).str();
  const uint32_t crc = crc32_of(bytes);
  const auto length = static_cast<uint64_t>(bytes.size());
  put_le(bytes, length);
  put_le(bytes, crc);
  bytes.append(kMagic.data(), kMagic.size());

  const fs::path cur = run_dir / kCheckpointFile;
  const fs::path prev = run_dir / kPreviousCheckpointFile;
  const fs::path tmp = run_dir / (std::string(kCheckpointFile) + ".tmp");
  const fs::path prev_tmp = run_dir / (std::string(kPreviousCheckpointFile) + ".tmp");
  write_file_synced(tmp, bytes);  // removes tmp itself on failure
  try {
    if (fs::exists(cur)) {
      // The latest checkpoint becomes the previous one through a second name (a hard link,
      // renamed over checkpoint.prev.pt), so checkpoint.pt exists at every moment: a reader, a
      // crash or a signal between the two steps never finds the run without it. Where the
      // filesystem has no hard links, it is moved (a moment with checkpoint.prev.pt only).
      std::error_code ec;
      fs::remove(prev_tmp, ec);
      fs::create_hard_link(cur, prev_tmp, ec);
      if (!ec) {
        atomic_rename(prev_tmp, prev);
        fs::remove(prev_tmp, ec);  // left if both names already were one file (rename: no-op)
      } else {
        atomic_rename(cur, prev);
      }
    }
    atomic_rename(tmp, cur);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    fs::remove(prev_tmp, ec);
    throw;
  }
}

StateRecord load_checkpoint(const fs::path& file) {
  std::string bytes;
  try {
    bytes = read_file(file);
  } catch (const std::exception& e) {
    corrupt(file, e.what());
  }
  if (bytes.size() < kTrailer ||
      std::memcmp(bytes.data() + bytes.size() - kMagic.size(), kMagic.data(), kMagic.size()) != 0) {
    corrupt(file, fmt::format("not a chdqn format-{} checkpoint, or cut short ({} bytes)", kFormat,
                              bytes.size()));
  }
  const char* trailer = bytes.data() + bytes.size() - kTrailer;
  const auto length = get_le<uint64_t>(trailer);
  const auto crc = get_le<uint32_t>(trailer + 8);
  if (length != bytes.size() - kTrailer) {
    corrupt(file,
            fmt::format("length {} does not match the file ({} bytes)", length, bytes.size()));
  }
  bytes.resize(length);
  if (crc32_of(bytes) != crc) corrupt(file, "checksum mismatch (the file was damaged)");

  StateRecord record;
  try {
    std::istringstream in(bytes);
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    c10::IValue meta_value;
    if (!archive.try_read("meta", meta_value) || !meta_value.isString())
      corrupt(file, "no meta record");
    const json meta = json::parse(meta_value.toStringRef());
    if (meta.at("format").get<int>() != kFormat) {
      corrupt(file, fmt::format("format {} is not supported", meta.at("format").get<int>()));
    }
    record.values() = meta.at("values");
    for (const auto& name : meta.at("tensors").get<std::vector<std::string>>()) {
      torch::Tensor t;
      archive.read(name, t);
      record.tensors()[name] = t;
    }
  } catch (const c10::Error& e) {
    corrupt(file, std::string(e.what_without_backtrace()).substr(0, 300));
  } catch (const json::exception& e) {
    corrupt(file, e.what());
  }
  return record;
}

std::vector<fs::path> checkpoint_files(const fs::path& run_dir) {
  std::vector<fs::path> out;
  for (const char* name : {kCheckpointFile, kPreviousCheckpointFile}) {
    if (fs::exists(run_dir / name)) out.push_back(run_dir / name);
  }
  return out;
}

}  // namespace chdqn
