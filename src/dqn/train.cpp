// train(): checks, grouping into populations, and dispatch to Trainer<Env> by env id.
#include "dqn/train.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "dqn/trainer_impl.h"
#include "envs/registry.h"

namespace chdqn {
namespace fs = std::filesystem;

// The trainers of the registered environments are compiled here, once (bench.cpp uses them).
template class Trainer<CartPole>;
template class Trainer<MountainCar>;
template class Trainer<Acrobot>;

std::string to_string(RunStatus status) {
  switch (status) {
    case RunStatus::kCompleted:
      return "completed";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kFailed:
      return "failed";
    case RunStatus::kInterrupted:
      return "interrupted";
    case RunStatus::kSkipped:
      return "skipped";
  }
  return "?";
}

bool TrainResult::interrupted() const {
  return std::any_of(members.begin(), members.end(),
                     [](const MemberResult& m) { return m.status == RunStatus::kInterrupted; });
}

bool TrainResult::all_completed() const {
  return std::all_of(members.begin(), members.end(), [](const MemberResult& m) {
    return m.status == RunStatus::kCompleted || m.status == RunStatus::kSkipped;
  });
}

int64_t feature_dim(const RunConfig& config, int64_t obs_dim) {
  return basis_feature_count(config.network.basis, obs_dim, config.network.degree);
}

namespace {

int64_t mlp_parameters(int64_t in, const std::vector<int64_t>& hidden, int64_t actions) {
  int64_t n = 0;
  for (const int64_t h : hidden) {
    n += in * h + h;
    in = h;
  }
  return n + in * actions + actions;
}

}  // namespace

int matched_mlp_width(const RunConfig& config, int degree) {
  const EnvSpec& spec = env_spec(config.env);
  const std::vector<int64_t> hidden(config.network.hidden.begin(), config.network.hidden.end());
  const int64_t target = mlp_parameters(
      basis_feature_count(Basis::kChebyshev, spec.obs_dim, degree), hidden, spec.num_actions);
  int best = 1;
  int64_t best_gap = std::numeric_limits<int64_t>::max();
  for (int w = 1; w <= 8192; ++w) {
    const std::vector<int64_t> wide(hidden.size(), w);
    const int64_t gap = std::abs(mlp_parameters(spec.obs_dim, wide, spec.num_actions) - target);
    if (gap < best_gap) {
      best_gap = gap;
      best = w;
    }
  }
  return best;
}

QNetworkOptions network_options(const RunConfig& c, const EnvSpec& spec, int64_t population) {
  QNetworkOptions o(spec.obs_dim, spec.num_actions);
  std::vector<int64_t> hidden(c.network.hidden.begin(), c.network.hidden.end());
  if (c.network.match_chebyshev_parameters) {
    std::fill(hidden.begin(), hidden.end(), matched_mlp_width(c, c.network.degree));
  }
  o.hidden(hidden)
      .basis(c.network.basis)
      .degree(c.network.degree)
      .normalize_input(c.network.normalize_input)
      .population(population);
  if (c.network.basis != Basis::kNone || c.network.normalize_input) {
    o.low(c.normalizer.low).high(c.normalizer.high);
  }
  return o;
}

int64_t count_network_parameters(const RunConfig& config) {
  QNetwork q(network_options(config, env_spec(config.env), 1));
  return count_parameters(*q);
}

namespace {

// Members of one population may differ only in their seed (which also names their folder).
void check_population(const std::vector<MemberSpec>& members) {
  if (members.empty()) throw ConfigError("", "no runs to train");
  std::set<uint64_t> seeds;
  std::set<fs::path> dirs;
  for (const MemberSpec& m : members) {
    validate(m.config);
    if (!seeds.insert(m.config.seed).second) {
      throw ConfigError("seed",
                        fmt::format("seed {} appears twice in one population", m.config.seed));
    }
    const fs::path dir = fs::path(m.config.out_dir) / resolved_run_name(m.config);
    if (!dirs.insert(dir).second) {
      throw ConfigError("run_name", fmt::format("two members write to {}", dir.string()));
    }
    RunConfig same_seed = m.config;
    same_seed.seed = members.front().config.seed;
    if (!(same_seed == members.front().config)) {
      throw ConfigError("",
                        "population members must share their config (only the seed may differ)");
    }
  }
}

bool has_files(const fs::path& dir) {
  return fs::exists(dir) && fs::is_directory(dir) && !fs::is_empty(dir);
}

std::string summary_status(const fs::path& dir) {
  const fs::path file = dir / "summary.json";
  if (!fs::exists(file)) return "";
  try {
    return nlohmann::json::parse(read_file(file)).value("status", "");
  } catch (const std::exception&) {
    return "";
  }
}

TrainResult run_population(const std::vector<MemberSpec>& members, const TrainOptions& options,
                           int64_t resume_step) {
  return visit_env(members.front().config.env, [&]<Environment E>() {
    Trainer<E> trainer(members, options, resume_step);
    return trainer.run();
  });
}

}  // namespace

TrainResult train(const std::vector<MemberSpec>& members, const TrainOptions& options) {
  check_population(members);

  // Decide everything before writing anything.
  std::vector<MemberResult> skipped;
  std::vector<std::pair<const MemberSpec*, std::vector<int64_t>>> pending;  // member, ckpt steps
  for (const MemberSpec& m : members) {
    const fs::path dir = fs::path(m.config.out_dir) / resolved_run_name(m.config);
    if (has_files(dir) && !options.resume && !options.overwrite) {
      throw std::runtime_error(fmt::format(
          "{} already holds a run; pass --resume to continue it or --overwrite to start over",
          dir.string()));
    }
    if (options.resume && summary_status(dir) == "completed") {
      skipped.push_back(MemberResult{
          .run_dir = dir.string(), .status = RunStatus::kSkipped, .message = "already completed"});
      continue;
    }
    std::vector<int64_t> steps;
    if (options.resume) {
      for (const auto& f : checkpoint_files(dir)) {
        const CheckpointInfo info = checkpoint_info(f);
        if (info.fingerprint != m.fingerprint) {
          throw std::runtime_error(fmt::format(
              "{}: the checkpoint was made with a different config; resume with the run's "
              "config.yaml, or start over with --overwrite",
              f.string()));
        }
        steps.push_back(info.global_step);
      }
    }
    pending.emplace_back(&m, steps);
  }
  if (options.overwrite) {
    for (const auto& [m, steps] : pending) {
      const fs::path dir = fs::path(m->config.out_dir) / resolved_run_name(m->config);
      if (!fs::exists(dir)) continue;
      for (const auto& entry :
           fs::directory_iterator(dir, fs::directory_options::skip_permission_denied)) {
        fs::remove_all(entry.path());
      }
    }
  }

  // Group into populations that can step in lockstep: the members sharing a checkpoint step
  // resume together (the step most members share, the later one on ties); members without a
  // checkpoint start fresh together.
  TrainResult total;
  total.members = skipped;
  while (!pending.empty()) {
    std::map<int64_t, int> count;
    for (const auto& [m, steps] : pending) {
      for (const int64_t s : steps) ++count[s];
    }
    int64_t step = -1;
    int best = 0;
    for (const auto& [s, n] : count) {
      if (n >= best) {
        best = n;
        step = s;
      }
    }
    std::vector<MemberSpec> group;
    std::vector<std::pair<const MemberSpec*, std::vector<int64_t>>> rest;
    for (auto& entry : pending) {
      const auto& steps = entry.second;
      const bool in = step < 0 ? steps.empty() || count.empty()
                               : std::find(steps.begin(), steps.end(), step) != steps.end();
      if (in) {
        group.push_back(*entry.first);
      } else {
        rest.push_back(entry);
      }
    }
    if (group.empty()) {  // members whose checkpoints are not shared: start them fresh
      for (auto& entry : rest) group.push_back(*entry.first);
      rest.clear();
      step = -1;
    }
    pending = std::move(rest);
    const TrainResult r = run_population(group, options, step);
    total.members.insert(total.members.end(), r.members.begin(), r.members.end());
    total.wall_s += r.wall_s;
    if (r.interrupted()) break;
  }
  return total;
}

}  // namespace chdqn
