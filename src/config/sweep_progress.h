// A sweep in progress, from its plan.tsv and the run folders it names: the status of every job
// and run now (dqn/run_status.h, the one definition), and the remaining wall time. Used by the
// sweep runners' progress lines and end-of-sweep reports (`chdqn sweep status`, `chdqn sweep
// eta`), so no shell or awk code decides whether a run is done.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace chdqn {

// plan.tsv's run_dirs (comma separated, in seed order) -> the run folders. A grid point of two
// keys has a comma in its folder name (<env>/<model>/key=a,key=b/seed<k>): a piece that starts
// with "key.path=" continues the folder before it (scripts/chdqn_results.py split_run_dirs
// likewise).
std::vector<std::string> split_run_dirs(const std::string& text);

// plan.tsv as `chdqn sweep plan` writes it: a line "# sweep NAME ROOT", a header of named
// columns, one line per job. Columns are looked up by name.
struct PlanTable {
  std::string name, root;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // Column index by name; throws ConfigError naming the file if it is missing.
  std::size_t column(const std::string& name) const;
  const std::string& at(std::size_t row, const std::string& column_name) const;
  std::string source;  // file name, for errors
};

// The column names of plan.tsv, in order (`chdqn sweep plan` documents each).
const std::vector<std::string>& plan_columns();

PlanTable read_plan(const std::string& path);    // throws ConfigError
std::string format_plan(const PlanTable& plan);  // the TSV text (header line included)

// Recomputes every job's `status` and `run_statuses` from its run folders.
void refresh_statuses(PlanTable& plan);

// Remaining wall time of the jobs not done, with `slots` jobs in parallel: each started run's
// measured pace (wall_s / env_steps of its curve.csv) over its projected remaining steps (its
// step budget, or for an episode budget the remaining episodes at its recent episode length,
// capped at est_steps); a job not started yet takes the plan's est_seconds (the cost model,
// which knows each env's and model's cost) times the calibration measured so far: the summed
// measured (or projected) seconds of the jobs with a pace over their est_seconds; 1 while no
// job has one. The sweep then needs max(longest job, total / slots). 0 when everything is done.
double remaining_seconds(const PlanTable& plan, int slots);

// "~1h05m", "~7m03s".
std::string format_eta(double seconds);

}  // namespace chdqn
