// The status of a run folder, decided in one place. Every reader of run folders - `chdqn
// train --resume`, `chdqn sweep plan` (which writes it into plan.tsv), the sweep runners and
// the report - takes it from here (through summary.json and plan.tsv), never re-derives it.
//
//   pending      nothing written yet
//   partial      started, no summary.json yet (running, or killed before it could write one)
//   interrupted  stopped by SIGINT/SIGTERM after checkpointing: --resume continues it
//   failed       stopped by an error after it started (e.g. a full disk): --resume continues
//                it from its last good checkpoint
//   completed    reached its budget
//   diverged     stopped on a non-finite loss or Q-value: a result, not retried
//
// A run is *done* (nothing left to run) when completed or diverged.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace chdqn {

enum class RunStatus { kPending, kPartial, kInterrupted, kFailed, kCompleted, kDiverged };

// Every status, in the order above (`chdqn formats` lists their words for the scripts).
inline constexpr std::array kRunStatuses = {RunStatus::kPending,     RunStatus::kPartial,
                                            RunStatus::kInterrupted, RunStatus::kFailed,
                                            RunStatus::kCompleted,   RunStatus::kDiverged};

std::string to_string(RunStatus status);
std::optional<RunStatus> parse_run_status(std::string_view text);
bool is_done(RunStatus status);

// The status of the run in `dir`, from its summary.json and the files it holds.
RunStatus read_run_status(const std::filesystem::path& dir);

// The files of a run folder (docs/architecture.md describes each).
namespace run_file {
inline constexpr const char* kConfig = "config.yaml";
inline constexpr const char* kCurve = "curve.csv";
inline constexpr const char* kEval = "eval.csv";
inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kModel = "model.pt";
}  // namespace run_file

}  // namespace chdqn
