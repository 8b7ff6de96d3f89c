#include "dqn/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace chdqn {

std::string format_duration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  const auto t = static_cast<int64_t>(std::llround(s));
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

Progress::Progress(std::string label, bool quiet, double log_every_s)
    : label_(std::move(label)),
      quiet_(quiet),
      tty_(::isatty(::fileno(stderr)) != 0),
      log_every_s_(log_every_s) {}

std::string Progress::format(const ProgressSnapshot& s) const {
  return fmt::format(
      "[{}] ep {} | steps {} | avg{} {:.1f} | eps {:.3f} | {:.0f} steps/s{} | ETA {}", label_,
      s.episodes, s.env_steps, s.score_window, s.avg_return, s.epsilon, s.steps_per_s,
      s.members > 1 ? fmt::format(" x{}", s.members) : "", format_duration(s.eta_s));
}

void Progress::update(const ProgressSnapshot& s) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (tty_) {
    if (since < 0.2) return;
    std::fprintf(stderr, "\r\033[K%s", format(s).c_str());
    std::fflush(stderr);
    printed_live_ = true;
  } else {
    if (since < log_every_s_) return;
    spdlog::info("{}", format(s));
  }
  last_ = now;
}

void Progress::finish(const std::string& message) {
  if (quiet_) return;
  if (tty_ && printed_live_) std::fprintf(stderr, "\r\033[K");
  spdlog::info("[{}] {}", label_, message);
}

}  // namespace chdqn
