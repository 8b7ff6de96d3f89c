#include "dqn/run_status.h"

#include <array>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/dir_lock.h"
#include "core/files.h"

namespace chdqn {
namespace fs = std::filesystem;

namespace {
constexpr std::array<std::pair<RunStatus, std::string_view>, 6> kNames = {{
    {RunStatus::kPending, "pending"},
    {RunStatus::kPartial, "partial"},
    {RunStatus::kInterrupted, "interrupted"},
    {RunStatus::kFailed, "failed"},
    {RunStatus::kCompleted, "completed"},
    {RunStatus::kDiverged, "diverged"},
}};
}  // namespace

std::string to_string(RunStatus status) {
  for (const auto& [s, name] : kNames) {
    if (s == status) return std::string(name);
  }
  return "?";
}

std::optional<RunStatus> parse_run_status(std::string_view text) {
  for (const auto& [s, name] : kNames) {
    if (name == text) return s;
  }
  return std::nullopt;
}

bool is_done(RunStatus status) {
  return status == RunStatus::kCompleted || status == RunStatus::kDiverged;
}

RunStatus read_run_status(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / run_file::kSummary, ec)) {
    try {
      const auto j = nlohmann::json::parse(read_file(dir / run_file::kSummary));
      if (const auto s = parse_run_status(j.value("status", ""))) {
        if (*s != RunStatus::kPending && *s != RunStatus::kPartial) return *s;
      }
    } catch (const std::exception&) {  // unreadable: treat as started, not finished
    }
    return RunStatus::kPartial;
  }
  if (!fs::is_directory(dir, ec)) return RunStatus::kPending;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename() != DirLock::kFileName) return RunStatus::kPartial;
  }
  return RunStatus::kPending;
}

}  // namespace chdqn
