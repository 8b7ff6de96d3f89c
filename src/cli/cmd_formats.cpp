// chdqn formats [--json]
//   The facts other programs read from this one, each defined once in the C++ that uses it: the
//   registered environments (envs/registry.h) and feature bases (nets/basis.h), the files of a
//   run folder and their formats - curve.csv's and eval.csv's columns, summary.json's keys, the
//   run status words (dqn/run_files.h, dqn/run_status.h) - and plan.tsv's columns
//   (config/sweep_progress.h). The scripts read them from here (scripts/formats.py)
//   (scripts/formats.json is this output, committed, and tested to stay equal to it).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "config/sweep_progress.h"
#include "dqn/checkpoint.h"
#include "dqn/run_files.h"
#include "dqn/run_status.h"
#include "envs/registry.h"
#include "nets/basis.h"

namespace chdqn::cli {
namespace {

std::vector<std::string> columns(std::string_view header) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= header.size()) {
    const std::size_t end = std::min(header.find(',', start), header.size());
    out.emplace_back(header.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

nlohmann::ordered_json formats() {
  using J = nlohmann::ordered_json;
  J envs = J::array();
  for_each_env([&]<Environment E>() {
    envs.push_back({{"id", E::kSpec.id},
                    {"short_name", E::kSpec.short_name},
                    {"obs_dim", E::kSpec.obs_dim},
                    {"num_actions", E::kSpec.num_actions},
                    {"max_episode_steps", E::kSpec.max_episode_steps},
                    {"reward_threshold", E::kSpec.reward_threshold}});
  });
  J basis_list = J::array();
  for (const BasisSpec* b : bases()) {
    J keys = J::array();
    for (const BasisKey& k : b->keys) keys.push_back(std::string(k.name));
    basis_list.push_back({{"name", b->name},
                          {"label", b->label},
                          {"uses_degree", b->uses_degree},
                          {"learned", b->learned},
                          {"keys", keys}});
  }
  J statuses = J::array();
  J done = J::array();
  for (const RunStatus s : kRunStatuses) {
    statuses.push_back(to_string(s));
    if (is_done(s)) done.push_back(to_string(s));
  }
  J summary_keys = J::array();
  // Kept in a variable: a range-for over a temporary's items() would read a destroyed object.
  const J summary = J::parse(summary_json(RunSummary{}));
  for (const auto& [key, value] : summary.items()) summary_keys.push_back(key);
  return {{"format_version", 1},
          {"envs", envs},
          {"bases", basis_list},
          {"run_files",
           {{"config", run_file::kConfig},
            {"curve", run_file::kCurve},
            {"eval", run_file::kEval},
            {"summary", run_file::kSummary},
            {"model", run_file::kModel},
            {"checkpoint", kCheckpointFile},
            {"previous_checkpoint", kPreviousCheckpointFile}}},
          {"curve_columns", columns(kCurveHeader)},
          {"eval_columns", columns(kEvalHeader)},
          {"summary_keys", summary_keys},
          {"run_statuses", statuses},
          {"done_statuses", done},
          {"plan_columns", plan_columns()}};
}

}  // namespace

Command add_formats_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "formats", "Environments, bases, run-folder and plan formats, for scripts (JSON)");
  auto json = std::make_shared<bool>(true);
  cmd->add_flag("--json", *json, "JSON (the only format; the default)");
  return {cmd, []() {
            fmt::print("{}\n", formats().dump(1));
            return kExitOk;
          }};
}

}  // namespace chdqn::cli
