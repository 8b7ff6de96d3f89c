#include "config/sweep_progress.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <utility>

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
// does not parse is ignored), read from the file's end: a finished run's curve has thousands
// of rows, and the ETA, recomputed every few seconds over a whole sweep, needs one or twenty.
std::vector<std::vector<double>> last_rows(const fs::path& curve, std::size_t n) {
  std::ifstream in(curve, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  std::streamoff pos = in.tellg();
  constexpr std::streamoff kBlock = 8192;
  std::string tail;
  // n + 1 line breaks: n whole rows after the first, possibly cut, line of the tail.
  while (pos > 0 && std::count(tail.begin(), tail.end(), '\n') <= static_cast<std::ptrdiff_t>(n)) {
    const std::streamoff take = std::min(kBlock, pos);
    pos -= take;
    std::string block(static_cast<std::size_t>(take), '\0');
    in.seekg(pos);
    in.read(block.data(), take);
    tail.insert(0, block);
  }
  std::vector<std::string> lines;
  bool first = pos > 0;  // the tail's first line may be cut by the block boundary
  for (auto& l : split(tail, '\n')) {
    if (!std::exchange(first, false) && !l.empty() &&
        std::isdigit(static_cast<unsigned char>(l[0])) != 0)
      lines.push_back(std::move(l));
  }
  if (lines.size() > n) lines.erase(lines.begin(), lines.end() - static_cast<std::ptrdiff_t>(n));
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

std::vector<std::string> split_run_dirs(const std::string& text) {
  // A piece that starts "key.path=" continues the folder before it (a grid point's next key).
  static const std::regex kGridKey("^[A-Za-z_][A-Za-z0-9_.]*=");
  std::vector<std::string> out;
  for (const auto& piece : split(text, ',')) {
    if (!out.empty() && std::regex_search(piece, kGridKey)) {
      out.back() += "," + piece;
    } else {
      out.push_back(piece);
    }
  }
  return out;
}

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
    for (const auto& dir : split_run_dirs(row[dirs_col])) {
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
    double est_seconds = 0;  // the plan's cost model
    double left = 0;         // measured: the slowest unfinished run's remaining time
    double total = 0;        // measured: the slowest run's whole time (done or projected)
    bool measured = false, unstarted = false, finished = true;
  };
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < plan.rows.size(); ++i) {
    Job job{.est_seconds = std::strtod(plan.at(i, "est_seconds").c_str(), nullptr)};
    const double est_steps = std::strtod(plan.at(i, "est_steps").c_str(), nullptr);
    const double budget_episodes = std::strtod(plan.at(i, "budget_episodes").c_str(), nullptr);
    for (const auto& dir : split_run_dirs(plan.at(i, "run_dirs"))) {
      const bool done = is_done(read_run_status(dir));
      job.finished = job.finished && done;
      const auto rows = last_rows(fs::path(dir) / run_file::kCurve, done ? 1 : 20);
      if (rows.empty() || rows.back()[1] <= 0 || rows.back().back() <= 0) {
        if (!done) job.unstarted = true;
        continue;
      }
      const double episode = rows.back()[0], steps = rows.back()[1], wall = rows.back().back();
      job.measured = true;
      if (done) {
        job.total = std::max(job.total, wall);
        continue;
      }
      double length = 0;
      for (const auto& r : rows) length += r[4];
      length /= static_cast<double>(rows.size());
      double projected = est_steps;
      if (budget_episodes > 0)
        projected = std::min(est_steps, steps + (budget_episodes - episode) * length);
      projected = std::max(projected, steps);
      const double left = (projected - steps) * (wall / steps);
      job.left = std::max(job.left, left);
      job.total = std::max(job.total, wall + left);
    }
    jobs.push_back(job);
  }
  // The cost model, calibrated on this machine: measured over estimated seconds of every job
  // with a pace (finished, or projected from its runs' paces).
  double measured = 0, estimated = 0;
  bool unfinished = false;
  for (const auto& job : jobs) {
    unfinished = unfinished || !job.finished;
    if (job.measured && job.est_seconds > 0) {
      measured += job.total;
      estimated += job.est_seconds;
    }
  }
  if (!unfinished) return 0;
  const double calibration = estimated > 0 ? measured / estimated : 1.0;
  double total = 0, longest = 0;
  for (auto& job : jobs) {
    if (job.finished) continue;
    // A job with runs not started yet: at least its calibrated estimate (its started runs,
    // if any, run alongside them in the same population).
    if (job.unstarted) job.left = std::max(job.left, job.est_seconds * calibration);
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
