#include "dqn/run_files.h"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/runtime.h"
#include "core/version.h"

namespace chdqn {
namespace {

std::string num(double v) { return fmt::format("{}", v); }  // shortest round-trip form
std::string opt(const std::optional<double>& v) { return v ? num(*v) : ""; }

}  // namespace

std::string format_row(const CurveRow& r) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{:.3f}", r.episode, r.env_steps, num(r.ret),
                     num(r.shaped_ret), r.length, num(r.epsilon), opt(r.mean_loss), opt(r.mean_q),
                     num(r.clamp_fraction), r.wall_s);
}

std::string format_row(const EvalRow& r) {
  return fmt::format("{},{},{},{},{},{},{},{:.3f}", r.episode, r.env_steps, num(r.mean), num(r.std),
                     num(r.min), num(r.max), r.episodes, r.wall_s);
}

double tail_mean(const std::vector<double>& v, std::size_t n) {
  if (v.empty()) return std::nan("");
  const std::size_t k = std::min(n, v.size());
  double s = 0;
  for (std::size_t i = v.size() - k; i < v.size(); ++i) s += v[i];
  return s / static_cast<double>(k);
}

std::string summary_json(const RunSummary& s) {
  using nlohmann::json;
  const auto opt_json = [](const auto& v) { return v ? json(*v) : json(); };
  const RuntimeInfo rt = runtime_info();
  json j = {
      {"status", s.status},
      {"message", s.message},
      {"env", s.env},
      {"model", s.model},
      {"seed", s.seed},
      {"episodes", s.episodes},
      {"env_steps", s.env_steps},
      {"gradient_updates", s.gradient_updates},
      {"wall_s", s.wall_s},
      {"steps_per_s", s.steps_per_s},
      {"parameters", s.parameters},
      {"feature_dim", s.feature_dim},
      {"replay_bytes", s.replay_bytes},
      {"population", s.population},
      {"peak_rss_bytes", s.peak_rss_bytes},
      {"peak_rss_bytes_per_member", s.peak_rss_bytes_per_member},
      {"score_window", s.score_window},
      {"final_score", std::isfinite(s.final_score) ? json(s.final_score) : json()},
      {"final_eval", opt_json(s.final_eval)},
      {"best_avg", opt_json(s.best_avg)},
      {"solve_threshold", s.solve_threshold},
      {"solve_window", s.solve_window},
      {"solved_at_episode", opt_json(s.solved_at_episode)},
      {"diverged_at_step", opt_json(s.diverged_at_step)},
      {"versions",
       {{"chdqn", build_info().version},
        {"git_commit", build_info().git_commit},
        {"libtorch", rt.torch_version},
        {"blas", rt.blas_library},
        {"blas_core", rt.blas_core}}},
  };
  return j.dump(2) + "\n";
}

}  // namespace chdqn
