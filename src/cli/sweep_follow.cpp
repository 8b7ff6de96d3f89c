#include "cli/sweep_follow.h"

#include <algorithm>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli/commands.h"
#include "config/sweep_progress.h"
#include "core/errors.h"
#include "core/files.h"

namespace chdqn::cli {
namespace {

struct FollowArgs {
  std::string plan;
  bool update = false;
  int slots = 1;
  bool seconds = false;
};

int run_status(const FollowArgs& a) {
  try {
    PlanTable plan = read_plan(a.plan);
    refresh_statuses(plan);
    if (a.update) {
      atomic_write(a.plan, format_plan(plan));
    } else {
      fmt::print("{}", format_plan(plan));
    }
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn sweep status: {}\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}

int run_eta(const FollowArgs& a) {
  try {
    const double s = remaining_seconds(read_plan(a.plan), std::max(1, a.slots));
    fmt::print("{}\n", a.seconds ? fmt::format("{:.0f}", s) : format_eta(s));
  } catch (const ConfigError& e) {
    fmt::print(stderr, "chdqn sweep eta: {}\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

SweepFollowCommands add_sweep_follow_commands(CLI::App& sweep) {
  auto a = std::make_shared<FollowArgs>();
  auto* status = sweep.add_subcommand("status", "Recompute a plan's job and run statuses");
  status->add_option("plan", a->plan, "plan.tsv")->required();
  status->add_flag("--update", a->update, "rewrite the plan file in place");
  auto* eta = sweep.add_subcommand("eta", "Remaining wall time of a plan's unfinished jobs");
  eta->add_option("plan", a->plan, "plan.tsv")->required();
  eta->add_option("--slots", a->slots, "jobs run in parallel (default 1)")
      ->check(integer_in(1, 4096));
  eta->add_flag("--seconds", a->seconds, "print seconds instead of ~1h05m");
  return {status, eta, [a, status]() { return status->parsed() ? run_status(*a) : run_eta(*a); }};
}

}  // namespace chdqn::cli
