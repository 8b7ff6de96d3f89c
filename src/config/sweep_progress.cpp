#include "config/sweep_progress.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/errors.h"
#include "core/files.h"
#include "dqn/run_status.h"

namespace chdqn {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::stringstream ss(s);
  while (std::getline(ss, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

// The last `n` data rows of a curve.csv (rows starting with a digit; a torn last line that
// does not parse is ignored).
std::vector<std::vector<double>> last_rows(const fs::path& curve, std::size_t n) {
  std::ifstream in(curve);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) != 0) {
      lines.push_back(line);
      if (lines.size() > n) lines.erase(lines.begin());
    }
  }
  std::vector<std::vector<double>> rows;
  for (const auto& l : lines) {
    std::vector<double> r;
    for (const auto& cell : split(l, ',')) {
      r.push_back(cell.empty() ? 0.0 : std::strtod(cell.c_str(), nullptr));
    }
    if (r.size() >= 5) rows.push_back(r);
  }
  return rows;
}

}  // namespace

const std::vector<std::string>& plan_columns() {
  static const std::vector<std::string> kColumns = {
      "job",    "status",   "env",          "model",           "seeds",      "est_steps",
      "config", "run_dirs", "run_statuses", "budget_episodes", "est_memory", "est_seconds"};
  return kColumns;
}

std::size_t PlanTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) {
    throw ConfigError(name,
                      fmt::format("plan has no column '{}' (it has: {}); replan with this "
                                  "chdqn",
                                  name, fmt::join(header, ", ")),
                      source);
  }
  return static_cast<std::size_t>(it - header.begin());
}

const std::string& PlanTable::at(std::size_t row, const std::string& column_name) const {
  return rows.at(row).at(column(column_name));
}

PlanTable read_plan(const std::string& path) {
  if (!fs::is_regular_file(path)) throw ConfigError("", "no such plan file", path);
  PlanTable plan;
  plan.source = path;
  std::stringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line.rfind("# sweep ", 0) == 0) {
      const auto parts = split(line, ' ');
      if (parts.size() >= 4) {
        plan.name = parts[2];
        plan.root = line.substr(8 + plan.name.size() + 1);  // may contain spaces
      }
      continue;
    }
    if (line[0] == '#') continue;
    if (plan.header.empty()) {
      plan.header = split(line, '\t');
      if (std::find(plan.header.begin(), plan.header.end(), "job") == plan.header.end()) {
        throw ConfigError("",
                          "not a plan.tsv (no header line with a 'job' column); give the "
                          "plan.tsv that `chdqn sweep plan` wrote into the sweep folder",
                          path);
      }
    } else {
      auto row = split(line, '\t');
      if (row.size() != plan.header.size()) {
        throw ConfigError(
            "",
            fmt::format("a job line has {} columns, the header {}", row.size(), plan.header.size()),
            path);
      }
      plan.rows.push_back(std::move(row));
    }
  }
  if (plan.header.empty()) throw ConfigError("", "not a plan (no header line)", path);
  return plan;
}

std::string format_plan(const PlanTable& plan) {
  std::string out =
      fmt::format("# sweep {} {}\n{}\n", plan.name, plan.root, fmt::join(plan.header, "\t"));
  for (const auto& r : plan.rows) out += fmt::format("{}\n", fmt::join(r, "\t"));
  return out;
}

void refresh_statuses(PlanTable& plan) {
  const std::size_t dirs_col = plan.column("run_dirs");
  const std::size_t runs_col = plan.column("run_statuses");
  const std::size_t job_col = plan.column("status");
  for (auto& row : plan.rows) {
    bool all_done = true;
    bool any_progress = false;
    std::vector<std::string> statuses;
    for (const auto& dir : split(row[dirs_col], ',')) {
      const RunStatus s = read_run_status(dir);
      statuses.push_back(to_string(s));
      all_done = all_done && is_done(s);
      any_progress = any_progress || s != RunStatus::kPending;
    }
    row[runs_col] = fmt::format("{}", fmt::join(statuses, ","));
    row[job_col] = all_done ? "done" : any_progress ? "partial" : "pending";
  }
}

double remaining_seconds(const PlanTable& plan, int slots) {
  struct Job {
    std::string env;
    double est = 0, left = 0, model_seconds = 0;
    bool unstarted = false;
  };
  std::vector<Job> jobs;
  std::map<std::string, std::pair<double, double>> env_sum;  // pace, projected/est
  std::map<std::string, int> env_n;
  double pace_all = 0, ratio_all = 0;
  int n_all = 0, unfinished = 0;
  for (std::size_t i = 0; i < plan.rows.size(); ++i) {
    Job job{.env = plan.at(i, "env"),
            .est = std::strtod(plan.at(i, "est_steps").c_str(), nullptr),
            .model_seconds = std::strtod(plan.at(i, "est_seconds").c_str(), nullptr)};
    const double budget_episodes = std::strtod(plan.at(i, "budget_episodes").c_str(), nullptr);
    for (const auto& dir : split(plan.at(i, "run_dirs"), ',')) {
      if (is_done(read_run_status(dir))) continue;
      ++unfinished;
      const auto rows = last_rows(fs::path(dir) / run_file::kCurve, 20);
      if (rows.empty() || rows.back()[1] <= 0 || rows.back().back() <= 0) {
        job.unstarted = true;
        continue;
      }
      const double episode = rows.back()[0], steps = rows.back()[1], wall = rows.back().back();
      double length = 0;
      for (const auto& r : rows) length += r[4];
      length /= static_cast<double>(rows.size());
      double projected = job.est;
      if (budget_episodes > 0)
        projected = std::min(job.est, steps + (budget_episodes - episode) * length);
      projected = std::max(projected, steps);
      const double pace = wall / steps;
      job.left = std::max(job.left, (projected - steps) * pace);
      const double ratio = job.est > 0 ? projected / job.est : 1.0;
      env_sum[job.env].first += pace;
      env_sum[job.env].second += ratio;
      ++env_n[job.env];
      pace_all += pace;
      ratio_all += ratio;
      ++n_all;
    }
    jobs.push_back(job);
  }
  if (unfinished == 0) return 0;
  double total = 0, longest = 0;
  for (auto& job : jobs) {
    if (job.unstarted) {
      double l = job.model_seconds;  // nothing measured yet: the plan's cost model
      if (n_all > 0) {
        const bool known = env_n.count(job.env) > 0;
        const double pace = known ? env_sum[job.env].first / env_n[job.env] : pace_all / n_all;
        const double ratio = known ? env_sum[job.env].second / env_n[job.env] : ratio_all / n_all;
        l = job.est * ratio * pace;
      }
      job.left = std::max(job.left, l);
    }
    total += job.left;
    longest = std::max(longest, job.left);
  }
  return std::max(longest, total / std::max(1, slots));
}

std::string format_eta(double seconds) {
  const auto s = static_cast<int64_t>(std::llround(std::max(0.0, seconds)));
  if (s >= 3600) return fmt::format("~{}h{:02}m", s / 3600, (s % 3600) / 60);
  return fmt::format("~{}m{:02}s", s / 60, s % 60);
}

}  // namespace chdqn
