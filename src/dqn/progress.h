// Progress output of a training run: a live line on a terminal (rewritten in place), plain log
// lines every `log_every_s` seconds otherwise, nothing with quiet.
#pragma once

#include <chrono>
#include <string>

namespace chdqn {

struct ProgressSnapshot {
  int64_t episodes = 0;   // completed training episodes (least advanced running member)
  int64_t env_steps = 0;  // env steps per member
  double avg_return = 0;  // mean return of the last score_window episodes (over members)
  int score_window = 100;
  double epsilon = 0;
  double steps_per_s = 0;  // env steps per second per member
  double eta_s = -1;       // estimated seconds to the budget; < 0 unknown
  int members = 1;
};

class Progress {
 public:
  Progress(std::string label, bool quiet, double log_every_s = 10.0);
  // Rate-limited: prints at most every 0.2 s on a terminal, every log_every_s otherwise.
  void update(const ProgressSnapshot& s);
  void finish(const std::string& message);

 private:
  std::string format(const ProgressSnapshot& s) const;
  std::string label_;
  bool quiet_;
  bool tty_;
  double log_every_s_;
  std::chrono::steady_clock::time_point last_{};
  bool printed_live_ = false;
};

std::string format_duration(double seconds);

}  // namespace chdqn
