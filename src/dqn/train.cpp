// train(): phase 1 (checks, locks, checkpoints, memory) and phase 2 (the populations), and the
// dispatch from an env id to Dqn<Env>.
#include "dqn/train.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "core/dir_lock.h"
#include "core/errors.h"
#include "core/signals.h"
#include "dqn/dqn_state.h"
#include "dqn/resources.h"
#include "dqn/run.h"
#include "envs/registry.h"

namespace chdqn {
namespace fs = std::filesystem;

// The algorithm for the registered environments is compiled here, once.
template class Dqn<CartPole>;
template class Dqn<MountainCar>;
template class Dqn<Acrobot>;
template class Dqn<Pendulum>;

bool TrainResult::interrupted() const {
  return std::any_of(members.begin(), members.end(),
                     [](const MemberResult& m) { return m.status == RunStatus::kInterrupted; });
}

bool TrainResult::failed() const {
  return std::any_of(members.begin(), members.end(),
                     [](const MemberResult& m) { return m.status == RunStatus::kFailed; });
}

bool TrainResult::all_completed() const {
  return std::all_of(members.begin(), members.end(),
                     [](const MemberResult& m) { return m.status == RunStatus::kCompleted; });
}

namespace {

fs::path run_dir(const MemberSpec& m) {
  return fs::path(m.config.out_dir) / resolved_run_name(m.config);
}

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
    if (!dirs.insert(run_dir(m)).second) {
      throw ConfigError("run_name", fmt::format("two members write to {}", run_dir(m).string()));
    }
    RunConfig same_seed = m.config;
    same_seed.seed = members.front().config.seed;
    if (!(same_seed == members.front().config)) {
      throw ConfigError("",
                        "population members must share their config (only the seed may differ)");
    }
  }
}

void check_memory(const std::vector<MemberSpec>& members, bool resume) {
  const RunConfig& c = members.front().config;
  const MemoryEstimate e = estimate_memory(c);
  const auto k = static_cast<int64_t>(members.size());
  // Resuming holds every member's checkpoint (a copy of its replay rows) while restoring.
  const int64_t need = e.total(k) + (resume ? k * e.replay_per_member : 0);
  std::string source;
  const auto available = available_memory(&source);
  if (available && need > *available) {
    throw BadInput(fmt::format(
        "{} run{} of this config need about {} ({} per run: replay memory {}, networks {}; plus "
        "{} for LibTorch and checkpoints) but only {} is available ({}); train fewer seeds at "
        "once, or lower dqn.replay_capacity or network.hidden",
        k, k == 1 ? "" : "s", format_bytes(need), format_bytes(e.per_member()),
        format_bytes(e.replay_per_member), format_bytes(e.networks_per_member),
        format_bytes(e.process + e.checkpoint_transient), format_bytes(*available), source));
  }
}

bool has_run_files(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename() != DirLock::kFileName) return true;
  }
  return false;
}

int64_t record_step(const StateRecord& r) { return r.values().value("global_step", int64_t{-1}); }

// The intact checkpoints of a run folder that fit the member, newest first; an unusable one
// is reported if another can be used. Throws BadInput if there are checkpoints but none can
// be used, if one was made with another config, or if the budget is already spent.
std::vector<StateRecord> usable_checkpoints(const MemberSpec& m, const fs::path& dir) {
  std::vector<StateRecord> out;
  std::vector<std::string> problems;
  for (const auto& file : checkpoint_files(dir)) {
    StateRecord record;
    try {
      record = load_checkpoint(file);
    } catch (const std::runtime_error& e) {
      problems.emplace_back(e.what());
      continue;
    }
    const auto& v = record.values();
    if (!v.contains("fingerprint") || v.at("fingerprint") != m.fingerprint) {
      throw BadInput(
          fmt::format("{}: the checkpoint was made with a different config; resume with the run's "
                      "config.yaml, or start over with --overwrite",
                      file.string()));
    }
    const int64_t step = record_step(record);
    const auto episodes =
        static_cast<int64_t>(v.value("history.returns", nlohmann::json::array()).size());
    const auto& budget = m.config.budget;
    const bool steps_spent = budget.steps > 0 && budget.steps <= step;
    if (steps_spent || (budget.episodes > 0 && budget.episodes <= episodes)) {
      throw BadInput(fmt::format(
          "{}: the checkpoint is at env step {} (episode {}), beyond the budget {}; resume with a "
          "larger budget",
          file.string(), step, episodes,
          steps_spent ? fmt::format("budget.steps={}", budget.steps)
                      : fmt::format("budget.episodes={}", budget.episodes)));
    }
    out.push_back(std::move(record));
  }
  if (out.empty() && !problems.empty()) {
    throw BadInput(fmt::format("{}{}; no usable checkpoint: start over with --overwrite",
                               problems.front(),
                               problems.size() > 1 ? "; and " + problems.back() : ""));
  }
  for (const auto& p : problems) {
    spdlog::warn("{}; resuming from {} (env step {})", p, (dir / kPreviousCheckpointFile).string(),
                 record_step(out.front()));
  }
  return out;
}

std::unique_ptr<Population> make_population(const RunConfig& config,
                                            const std::vector<uint64_t>& seeds) {
  return visit_env(config.env, [&]<Environment E>() -> std::unique_ptr<Population> {
    return std::make_unique<Dqn<E>>(config, seeds);
  });
}

struct Pending {
  const MemberSpec* spec;
  fs::path dir;
  DirLock* lock;
  std::vector<StateRecord> checkpoints;  // usable ones, newest first (none: a fresh start)
  std::optional<StateRecord> chosen;
  int64_t step() const { return chosen ? record_step(*chosen) : -1; }
};

// Groups members into populations that can step in lockstep. The members of a population
// killed halfway through saving its checkpoints hold the new checkpoint or only the previous
// one: the env step most members can resume from is chosen (the later one on ties), so they
// resume together; the others resume from their newest checkpoint, grouped by step, and
// members without a checkpoint start fresh together.
std::vector<std::vector<Pending>> choose_groups(std::vector<Pending> pending) {
  std::map<int64_t, int> count;
  for (const auto& p : pending) {
    for (const auto& r : p.checkpoints) ++count[record_step(r)];
  }
  int64_t shared = -1;
  int best = 0;
  for (const auto& [step, n] : count) {
    if (n >= best) {
      best = n;
      shared = step;
    }
  }
  std::map<int64_t, std::vector<Pending>> by_step;
  for (auto& p : pending) {
    auto it = std::find_if(p.checkpoints.begin(), p.checkpoints.end(),
                           [&](const StateRecord& r) { return record_step(r) == shared; });
    if (it == p.checkpoints.end()) it = p.checkpoints.begin();
    if (it != p.checkpoints.end()) p.chosen = std::move(*it);
    p.checkpoints.clear();
    const int64_t step = p.step();
    by_step[step].push_back(std::move(p));
  }
  std::vector<std::vector<Pending>> groups;
  for (auto& [step, group] : by_step) groups.push_back(std::move(group));
  std::stable_sort(groups.begin(), groups.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return groups;
}

}  // namespace

TrainResult train(const std::vector<MemberSpec>& members, const TrainOptions& options) {
  // ---- phase 1: check everything; nothing is written but the lock files.
  check_population(members);
  check_memory(members, options.resume);

  std::vector<std::unique_ptr<DirLock>> locks;
  std::vector<fs::path> created;  // folders this call made; removed again if phase 1 fails
  struct CleanUp {
    std::vector<std::unique_ptr<DirLock>>* locks;
    std::vector<fs::path>* created;
    bool armed = true;
    ~CleanUp() {
      if (!armed) return;
      std::vector<fs::path> dirs;
      for (const auto& l : *locks) dirs.push_back(l->dir());
      locks->clear();
      std::error_code ec;
      for (const auto& d : dirs) {
        if (std::find(created->begin(), created->end(), d) != created->end()) {
          fs::remove(d / DirLock::kFileName, ec);
        }
      }
      // Folders this call created, innermost first, if they are empty now.
      std::vector<fs::path> made = *created;
      std::sort(made.begin(), made.end(), [](const fs::path& a, const fs::path& b) {
        return a.string().size() > b.string().size();
      });
      for (const auto& d : made) {
        if (fs::is_directory(d, ec) && fs::is_empty(d, ec)) fs::remove(d, ec);
      }
    }
  } cleanup{&locks, &created};

  TrainResult total;
  std::vector<Pending> pending;
  for (const MemberSpec& m : members) {
    const fs::path dir = run_dir(m);
    for (fs::path d = dir; !d.empty() && !fs::exists(d); d = d.parent_path()) {
      created.push_back(d);  // the folders this call creates
    }
    std::string holder;
    auto lock = DirLock::try_acquire(dir, &holder);
    if (!lock) {
      throw BadInput(fmt::format(
          "{} is being written by another chdqn process ({}); wait for it to finish, or stop it",
          dir.string(), holder));
    }
    locks.push_back(std::make_unique<DirLock>(std::move(*lock)));
    const RunStatus status = read_run_status(dir);
    if (has_run_files(dir) && !options.resume && !options.overwrite) {
      throw BadInput(fmt::format(
          "{} already holds a run ({}); pass --resume to continue it or --overwrite to start over",
          dir.string(), to_string(status)));
    }
    if (options.resume && is_done(status)) {
      total.members.push_back(MemberResult{.run_dir = dir.string(),
                                           .status = status,
                                           .skipped = true,
                                           .message = "already " + to_string(status)});
      continue;
    }
    Pending p{.spec = &m, .dir = dir, .lock = locks.back().get()};
    if (options.resume) p.checkpoints = usable_checkpoints(m, dir);
    pending.push_back(std::move(p));
  }

  std::vector<std::unique_ptr<PopulationRun>> runs;
  for (auto& group : choose_groups(std::move(pending))) {
    std::vector<PreparedMember> prepared;
    std::vector<uint64_t> seeds;
    for (auto& p : group) {
      seeds.push_back(p.spec->config.seed);
      prepared.push_back(PreparedMember{
          .spec = *p.spec, .dir = p.dir, .lock = p.lock, .resume = std::move(p.chosen)});
    }
    try {
      runs.push_back(std::make_unique<PopulationRun>(
          std::move(prepared), make_population(group.front().spec->config, seeds), options));
    } catch (const CheckpointMismatch& e) {
      throw BadInput(e.what());
    } catch (const c10::Error& e) {
      throw BadInput(e.what_without_backtrace());
    }
  }
  cleanup.armed = false;

  // ---- phase 2: write and train (unless a signal came first: then nothing is written).
  if (StopRequest::requested()) {
    for (const MemberSpec& m : members) {
      if (std::any_of(total.members.begin(), total.members.end(),
                      [&](const MemberResult& r) { return r.run_dir == run_dir(m).string(); })) {
        continue;
      }
      total.members.push_back(MemberResult{
          .run_dir = run_dir(m).string(),
          .status = RunStatus::kInterrupted,
          .message = fmt::format("signal {} before the run started; nothing was written",
                                 StopRequest::signal_number())});
    }
    cleanup.armed = true;  // remove the folders and lock files this call created
    return total;
  }
  if (options.overwrite) {
    for (const auto& lock : locks) {
      for (const auto& entry : fs::directory_iterator(lock->dir())) {
        if (entry.path().filename() != DirLock::kFileName) fs::remove_all(entry.path());
      }
    }
  }
  for (auto& run : runs) {
    const TrainResult r = run->run();
    run.reset();  // free its memory before the next population
    total.members.insert(total.members.end(), r.members.begin(), r.members.end());
    total.wall_s += r.wall_s;
    if (r.interrupted()) break;
  }
  return total;
}

}  // namespace chdqn
