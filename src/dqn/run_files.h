// The formats of the files in a run folder (their names: dqn/run_status.h; docs/architecture.md
// lists them): curve.csv and eval.csv rows, and summary.json.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace chdqn {

inline constexpr const char* kCurveHeader =
    "episode,env_steps,return,shaped_return,length,epsilon,mean_loss,mean_q,clamp_fraction,"
    "wall_s";
inline constexpr const char* kEvalHeader =
    "episode,env_steps,eval_mean,eval_std,eval_min,eval_max,eval_episodes,wall_s";

// One curve.csv row. Floats are written in their shortest exact form, so two identical runs
// give byte-identical files (wall_s, the last column, excepted).
struct CurveRow {
  int64_t episode;
  int64_t env_steps;
  double ret;
  double shaped_ret;
  int64_t length;
  double epsilon;
  std::optional<double> mean_loss;  // empty before learning starts
  std::optional<double> mean_q;
  double clamp_fraction;
  double wall_s;
};
std::string format_row(const CurveRow& r);

struct EvalRow {
  int64_t episode;
  int64_t env_steps;
  double mean, std, min, max;
  int episodes;
  double wall_s;
};
std::string format_row(const EvalRow& r);

// The contents of summary.json.
struct RunSummary {
  std::string status;  // dqn/run_status.h: completed | diverged | failed | interrupted
  std::string message;
  std::string env;
  std::string model;
  uint64_t seed = 0;
  int64_t episodes = 0;
  int64_t env_steps = 0;
  int64_t gradient_updates = 0;
  double wall_s = 0;
  double steps_per_s = 0;
  int64_t parameters = 0;
  int64_t feature_dim = 0;
  int64_t replay_bytes = 0;
  int64_t population = 1;
  // The process's peak resident memory so far (getrusage ru_maxrss) and its share per member
  // (peak / population): the whole process is measured, not a member alone.
  int64_t peak_rss_bytes = 0;
  int64_t peak_rss_bytes_per_member = 0;
  int score_window = 100;
  double final_score = 0;  // mean return of the last score_window episodes
  std::optional<double> final_eval;
  std::optional<double> best_avg;
  double solve_threshold = 0;
  int solve_window = 100;
  std::optional<int64_t> solved_at_episode;
  std::optional<int64_t> diverged_at_step;
};
std::string summary_json(const RunSummary& s);

// The mean of the last n values (all if fewer).
double tail_mean(const std::vector<double>& v, std::size_t n);

}  // namespace chdqn
