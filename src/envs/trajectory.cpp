#include "envs/trajectory.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "envs/registry.h"

namespace chdqn {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw TrajectoryError(fmt::format("{}: {}", path, what));
}

const json& member(const std::string& path, const json& obj, const char* key,
                   const std::string& where) {
  if (!obj.is_object()) fail(path, fmt::format("{} is not an object", where));
  const auto it = obj.find(key);
  if (it == obj.end()) fail(path, fmt::format("{}: missing key '{}'", where, key));
  return *it;
}

template <class T>
T get(const std::string& path, const json& obj, const char* key, const std::string& where) {
  const json& v = member(path, obj, key, where);
  try {
    return v.get<T>();
  } catch (const json::exception& e) {
    fail(path, fmt::format("{}.{}: {}", where, key, e.what()));
  }
}

double number(const std::string& path, const json& v, const std::string& where) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {  // the schema writes infinities as strings
    const auto s = v.get<std::string>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  fail(path, fmt::format("{}: expected a number, got {}", where, v.dump()));
}

std::vector<double> numbers(const std::string& path, const json& obj, const char* key,
                            const std::string& where) {
  const json& v = member(path, obj, key, where);
  if (!v.is_array()) fail(path, fmt::format("{}.{}: expected an array", where, key));
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    out.push_back(number(path, v[i], fmt::format("{}.{}[{}]", where, key, i)));
  }
  return out;
}

// Environments whose recorded action is a continuous torque (Pendulum), replayed with
// step_torque(a); the others take an action index.
template <class E>
concept TorqueActions = requires(E& env, double u) {
  { env.step_torque(u) } -> std::same_as<StepOf<E>>;
};

// What a recorded action must be for an env.
struct ActionSpace {
  std::string_view env_id;
  bool torque = false;  // a finite torque (clipped by the env); else an index
  int num_actions = 0;  // an index in [0, num_actions)
};

ActionSpace action_space(std::string_view env_id) {
  return visit_env(env_id, []<Environment E>() {
    return ActionSpace{
        .env_id = E::kSpec.id, .torque = TorqueActions<E>, .num_actions = E::kSpec.num_actions};
  });
}

// A step's `a`, checked against the env's action space (never truncated, wrapped or clamped).
double action(const std::string& path, const json& v, const ActionSpace& space,
              const std::string& where) {
  if (space.torque) {
    const bool non_finite_string =  // how the schema writes infinities (and NaN would be)
        v.is_string() && (v == "inf" || v == "-inf" || v == "nan");
    if (!v.is_number() && !non_finite_string) {
      fail(path,
           fmt::format("{}: the action must be a torque (a number), got {}", where, v.dump()));
    }
    const double u = non_finite_string ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
    if (!std::isfinite(u)) {
      fail(path, fmt::format("{}: the torque must be finite, got {}", where, v.dump()));
    }
    return u;
  }
  const auto range = fmt::format("[0, {}) for {}", space.num_actions, space.env_id);
  if (!v.is_number()) {
    fail(path,
         fmt::format("{}: the action must be an integer in {}, got {}", where, range, v.dump()));
  }
  const double a = v.get<double>();  // exact for every integer up to 2^53
  if (v.is_number_float() && !(std::isfinite(a) && a == std::floor(a))) {
    fail(path,
         fmt::format("{}: the action must be an integer in {}, got {}", where, range, v.dump()));
  }
  if (!(a >= 0 && a < space.num_actions)) {
    fail(path, fmt::format("{}: action {} is outside {}", where, v.dump(), range));
  }
  return a;
}

std::string show(double v) { return fmt::format("{:.17g}", v); }
std::string show(bool v) { return v ? "true" : "false"; }
std::string show(const std::string& v) { return v; }

// Collects mismatches of one (mode, episode, step) and folds them into the report.
class StepChecker {
 public:
  StepChecker(ReplayReport& report, ReplayMode mode, int episode, int step)
      : report_(report), mode_(mode), episode_(episode), step_(step) {}
  ~StepChecker() {
    if (bad_) ++report_.mismatches;
  }
  StepChecker(const StepChecker&) = delete;
  StepChecker& operator=(const StepChecker&) = delete;

  template <class T>
  void eq(const std::string& field, T expected, T got) {
    // Exact comparison, by design: the recorded floats are exact doubles.
    if (expected == got) return;  // NOLINT(clang-diagnostic-float-equal)
    bad_ = true;
    if (!report_.first) {
      report_.first = Mismatch{mode_, episode_, step_, field, show(expected), show(got)};
    }
  }
  template <class A, class B>
  void vec(const std::string& name, const A& expected, const B& got) {
    if (expected.size() != got.size()) {
      eq(name + ".size", static_cast<double>(expected.size()), static_cast<double>(got.size()));
      return;
    }
    for (std::size_t i = 0; i < expected.size(); ++i) {
      eq(fmt::format("{}[{}]", name, i), static_cast<double>(expected[i]),
         static_cast<double>(got[i]));
    }
  }

 private:
  ReplayReport& report_;
  ReplayMode mode_;
  int episode_;
  int step_;
  bool bad_ = false;
};

template <Environment E>
typename E::State to_state(const TrajectoryFile& file, const std::vector<double>& v,
                           const std::string& where) {
  typename E::State s{};
  if (v.size() != s.size()) {
    fail(file.path, fmt::format("{}: state has {} values, {} expects {}", where, v.size(),
                                E::kSpec.id, s.size()));
  }
  std::copy(v.begin(), v.end(), s.begin());
  return s;
}

template <Environment E>
void check_step(StepChecker& c, const RecordedStep& rec, const StepOf<E>& got,
                const typename E::State& expected_next, const E& env) {
  c.vec("obs", rec.obs, got.obs);
  c.eq("reward", rec.r, got.reward);
  c.eq("terminated", rec.term, got.terminated);
  c.eq("truncated", rec.trunc, got.truncated);
  c.vec("state", expected_next, env.state());
}

template <Environment E>
ReplayReport replay(const TrajectoryFile& file) {
  ReplayReport report{.env_id = file.env_id};
  report.episodes = static_cast<int>(file.episodes.size());
  for (const RecordedEpisode& ep : file.episodes) {
    const std::string where = fmt::format("episode {}", ep.id);
    report.steps += static_cast<int>(ep.steps.size());
    const auto next_state = [&](std::size_t i) {
      return to_state<E>(file, i + 1 < ep.steps.size() ? ep.steps[i + 1].s : ep.final_state, where);
    };
    const auto step_env = [&](E& env, double action, StepChecker& c) {
      try {
        if constexpr (TorqueActions<E>) {
          return env.step_torque(action);
        } else {
          return env.step(static_cast<int>(action));  // an integer in range (checked on load)
        }
      } catch (const std::exception& e) {
        c.eq<std::string>("exception", "none", e.what());
        return StepOf<E>{};
      }
    };

    // One step from every recorded state.
    for (std::size_t i = 0; i < ep.steps.size(); ++i) {
      const RecordedStep& rec = ep.steps[i];
      StepChecker c(report, ReplayMode::kOneStep, ep.id, rec.t);
      E env;
      env.set_state(to_state<E>(file, rec.s, where), rec.t - 1);
      const auto got = step_env(env, rec.a, c);
      check_step<E>(c, rec, got, next_state(i), env);
    }

    // The whole episode open-loop from its start state.
    E env;
    env.set_state(to_state<E>(file, ep.start_state, where), 0);
    {
      StepChecker c(report, ReplayMode::kOpenLoop, ep.id, 0);
      c.vec("start_obs", ep.start_obs, env.observation());
    }
    for (std::size_t i = 0; i < ep.steps.size(); ++i) {
      const RecordedStep& rec = ep.steps[i];
      StepChecker c(report, ReplayMode::kOpenLoop, ep.id, rec.t);
      const auto got = step_env(env, rec.a, c);
      check_step<E>(c, rec, got, next_state(i), env);
      if (env.episode_over() && i + 1 < ep.steps.size()) {
        c.eq<std::string>("episode_over", "false", "true");
        break;
      }
    }
  }
  return report;
}

}  // namespace

TrajectoryFile load_trajectory_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    fail(path, "is a directory, not a trajectory file (give the .json files, e.g. DIR/*.json)");
  }
  std::ifstream in(path);
  if (!in) fail(path, "cannot open file");
  json root;
  try {
    root = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e400
    fail(path, fmt::format("not valid JSON: {}", e.what()));
  }
  TrajectoryFile file{.path = path};
  const int schema = get<int>(path, root, "schema_version", "top level");
  if (schema != 1)
    fail(path, fmt::format("schema_version {} is not supported (expected 1)", schema));
  file.env_id = get<std::string>(path, root, "env_id", "top level");
  ActionSpace space;
  try {
    space = action_space(file.env_id);
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
  file.max_episode_steps = get<int>(path, root, "max_episode_steps", "top level");
  const json& episodes = member(path, root, "episodes", "top level");
  if (!episodes.is_array()) fail(path, "episodes: expected an array");
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const json& je = episodes[e];
    const std::string where = fmt::format("episodes[{}]", e);
    RecordedEpisode ep;
    ep.id = get<int>(path, je, "id", where);
    ep.kind = get<std::string>(path, je, "kind", where);
    ep.tags = get<std::vector<std::string>>(path, je, "tags", where);
    ep.start_state = numbers(path, je, "start_state", where);
    ep.start_obs = numbers(path, je, "start_obs", where);
    ep.final_state = numbers(path, je, "final_state", where);
    const json& steps = member(path, je, "steps", where);
    if (!steps.is_array()) fail(path, where + ".steps: expected an array");
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const json& js = steps[i];
      const std::string sw = fmt::format("{}.steps[{}]", where, i);
      ep.steps.push_back(
          RecordedStep{.t = get<int>(path, js, "t", sw),
                       .s = numbers(path, js, "s", sw),
                       .a = action(path, member(path, js, "a", sw), space, sw + ".a"),
                       .obs = numbers(path, js, "obs", sw),
                       .r = get<double>(path, js, "r", sw),
                       .term = get<bool>(path, js, "term", sw),
                       .trunc = get<bool>(path, js, "trunc", sw)});
    }
    const int length = get<int>(path, je, "length", where);
    if (length != static_cast<int>(ep.steps.size())) {
      fail(path, fmt::format("{}: length {} but {} steps", where, length, ep.steps.size()));
    }
    file.episodes.push_back(std::move(ep));
  }
  return file;
}

ReplayReport replay_trajectories(const TrajectoryFile& file) {
  if (std::find(kEnvIds.begin(), kEnvIds.end(), file.env_id) == kEnvIds.end()) {
    try {
      throw_unknown_env(file.env_id);
    } catch (const std::invalid_argument& e) {
      fail(file.path, e.what());
    }
  }
  if (file.episodes.empty()) fail(file.path, "no episodes: nothing was compared");
  return visit_env(file.env_id, [&]<Environment E>() { return replay<E>(file); });
}

std::string to_string(ReplayMode mode) {
  return mode == ReplayMode::kOneStep ? "one-step" : "open-loop";
}

}  // namespace chdqn
