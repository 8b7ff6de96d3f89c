// train(): phase 1 (checks, locks, checkpoints, memory) and phase 2 (the populations), and the
// dispatch from an env id to Dqn<Env> (make_population: visit_env instantiates the algorithm
// for every registered environment here).
#include "dqn/train.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "core/dir_lock.h"
#include "core/errors.h"
#include "core/runtime.h"
#include "core/signals.h"
#include "dqn/dqn_state.h"
#include "dqn/resources.h"
#include "dqn/run.h"
#include "envs/registry.h"

namespace chdqn {
namespace fs = std::filesystem;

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

// The files chdqn writes in a run folder: all that --overwrite deletes. A folder that holds
// anything else (another run's folder, a user's file) is not a run folder to empty.
bool is_run_file(const fs::path& name) {
  static const std::set<std::string> kNames = {
      DirLock::kFileName, run_file::kConfig, run_file::kCurve, run_file::kEval,
      run_file::kSummary, run_file::kModel,  kCheckpointFile,  kPreviousCheckpointFile};
  return kNames.contains(name.string()) || name.extension() == ".tmp";
}

std::vector<std::string> foreign_entries(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const bool file = entry.is_regular_file(ec) && !entry.is_symlink(ec);
    if (!file || !is_run_file(entry.path().filename())) {
      out.push_back(entry.path().filename().string() + (entry.is_directory(ec) ? "/" : ""));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Why a folder with no usable checkpoint and no readable summary.json (status partial: a
// readable one says how the run ended) may hold a finished run that --resume must not train
// again ("" if nothing says so): its summary.json exists but cannot be read, it holds a
// model.pt (written when a run ends), or its rows already reach the budget. A run killed
// before its first checkpoint has none of these.
std::string finished_without_summary(const MemberSpec& m, const fs::path& dir, RunStatus status) {
  if (status != RunStatus::kPartial) return "";
  std::error_code ec;
  if (fs::exists(dir / run_file::kSummary, ec)) {
    return fmt::format("its {} cannot be read", run_file::kSummary);
  }
  if (fs::exists(dir / run_file::kModel, ec)) {
    return fmt::format("it has no {} but holds a {}, written when a run ends", run_file::kSummary,
                       run_file::kModel);
  }
  // The episodes in curve.csv, and the furthest env step it or eval.csv (whose final greedy
  // evaluation is written at the step a run ends) has reached.
  int64_t episodes = 0;
  int64_t furthest_step = 0;
  for (const char* file : {run_file::kCurve, run_file::kEval}) {
    std::ifstream in(dir / file, std::ios::binary);
    std::string line;
    for (bool header = true; std::getline(in, line); header = false) {
      if (header || line.empty()) continue;
      if (std::string_view(file) == run_file::kCurve) ++episodes;
      const auto comma = line.find(',');
      if (comma == std::string::npos) continue;
      try {
        furthest_step = std::max<int64_t>(furthest_step, std::stoll(line.substr(comma + 1)));
      } catch (const std::exception&) {
      }
    }
  }
  const auto& budget = m.config.budget;
  if ((budget.episodes > 0 && episodes >= budget.episodes) ||
      (budget.steps > 0 && furthest_step >= budget.steps)) {
    return fmt::format("its rows already reach the budget ({} episodes, env step {})", episodes,
                       furthest_step);
  }
  return "";
}

bool has_run_files(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename() != DirLock::kFileName) return true;
  }
  return false;
}

int64_t record_step(const StateRecord& r) { return r.values().value("global_step", int64_t{-1}); }

struct Checkpoint {
  fs::path file;
  StateRecord record;
};

// The intact checkpoints of a run folder that fit the member, newest first; an unusable one
// is reported if another can be used. Throws BadInput if there are checkpoints but none can
// be used, if one was made with another config, or if the budget is already spent.
std::vector<Checkpoint> usable_checkpoints(const MemberSpec& m, const fs::path& dir) {
  std::vector<Checkpoint> out;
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
    out.push_back({file, std::move(record)});
  }
  if (out.empty() && !problems.empty()) {
    throw BadInput(fmt::format("{}{}; no usable checkpoint: start over with --overwrite",
                               problems.front(),
                               problems.size() > 1 ? "; and " + problems.back() : ""));
  }
  for (const auto& p : problems) {
    spdlog::warn("{}; resuming from {} (env step {})", p, out.front().file.string(),
                 record_step(out.front().record));
  }
  return out;
}

std::unique_ptr<Population> make_population(const RunConfig& config,
                                            const std::vector<uint64_t>& seeds) {
  try {
    return visit_env(config.env, [&]<Environment E>() -> std::unique_ptr<Population> {
      return std::make_unique<Dqn<E>>(config, seeds);
    });
  } catch (const std::bad_alloc&) {  // the estimate was checked: the machine changed since
    throw BadInput(fmt::format(
        "out of memory allocating {} run{} of this config (estimated {}); train fewer seeds at "
        "once, or lower dqn.replay_capacity or network.hidden",
        seeds.size(), seeds.size() == 1 ? "" : "s",
        format_bytes(estimate_memory(config).total(static_cast<int64_t>(seeds.size())))));
  }
}

struct Pending {
  const MemberSpec* spec;
  fs::path dir;
  DirLock* lock;
  std::vector<Checkpoint> checkpoints;  // usable ones, newest first (none: a fresh start)
  std::optional<Checkpoint> chosen;
  int64_t step() const { return chosen ? record_step(chosen->record) : -1; }
};

// Groups members into populations that can step in lockstep. The members of a population
// killed halfway through saving its checkpoints hold the new checkpoint or only the previous
// one: the env step most members can resume from is chosen (the later one on ties), so they
// resume together; the others resume from their newest checkpoint, grouped by step, and
// members without a checkpoint start fresh together.
std::vector<std::vector<Pending>> choose_groups(std::vector<Pending> pending) {
  std::map<int64_t, int> count;
  for (const auto& p : pending) {
    for (const auto& c : p.checkpoints) ++count[record_step(c.record)];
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
                           [&](const Checkpoint& c) { return record_step(c.record) == shared; });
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

// The run-folder locks of phase 1. Unless phase 2 begins (keep()), the destructor puts the
// file system back as it was: the lock files and folders this call created are removed - each
// lock file while its lock is still held, so no other writer locks a file about to disappear
// (DirLock checks that the file it locked is still the one at the path) - and the locks are
// released.
class FolderLocks {
 public:
  FolderLocks() = default;
  FolderLocks(const FolderLocks&) = delete;
  FolderLocks& operator=(const FolderLocks&) = delete;
  ~FolderLocks() {
    if (keep_) return;
    for (auto& h : held_) {
      if (h.made_file) h.lock->remove_file();
    }
    held_.clear();
    std::sort(made_dirs_.begin(), made_dirs_.end(), [](const fs::path& a, const fs::path& b) {
      return a.string().size() > b.string().size();  // innermost first
    });
    std::error_code ec;
    for (const auto& d : made_dirs_) {
      if (fs::is_directory(d, ec) && fs::is_empty(d, ec)) fs::remove(d, ec);
    }
  }

  // Locks `dir` (creating it); throws BadInput naming the folder and the holder if another
  // writer holds it.
  DirLock& acquire(const fs::path& dir) {
    std::error_code ec;
    for (fs::path d = dir; !d.empty() && !fs::exists(d, ec) && !ec; d = d.parent_path()) {
      made_dirs_.push_back(d);
    }
    const bool made_file = !fs::exists(dir / DirLock::kFileName, ec);
    std::string holder;
    auto lock = DirLock::try_acquire(dir, &holder);
    if (!lock) {
      throw BadInput(fmt::format(
          "{} is being written by another chdqn process ({}); wait for it to finish, or stop it",
          dir.string(), holder));
    }
    held_.push_back({std::make_unique<DirLock>(std::move(*lock)), made_file});
    return *held_.back().lock;
  }

  std::vector<fs::path> dirs() const {
    std::vector<fs::path> out;
    for (const auto& h : held_) out.push_back(h.lock->dir());
    return out;
  }
  void keep() { keep_ = true; }

 private:
  struct Held {
    std::unique_ptr<DirLock> lock;
    bool made_file;  // the lock file did not exist before
  };
  std::vector<Held> held_;
  std::vector<fs::path> made_dirs_;
  bool keep_ = false;
};

}  // namespace

TrainResult train(const std::vector<MemberSpec>& members, const TrainOptions& options) {
  // ---- phase 1: check everything; nothing is written but the lock files (and their folders),
  // which `locks` removes again unless phase 2 begins.
  FolderLocks locks;
  TrainResult total;
  std::vector<std::unique_ptr<PopulationRun>> runs;
  std::vector<fs::path> to_run;
  try {
    check_population(members);
    check_memory(members.front().config, static_cast<int64_t>(members.size()), options.resume);
    std::vector<Pending> pending;
    for (const MemberSpec& m : members) {
      const fs::path dir = run_dir(m);
      DirLock& lock = locks.acquire(dir);
      const RunStatus status = read_run_status(dir);
      if (has_run_files(dir) && !options.resume && !options.overwrite) {
        throw BadInput(fmt::format(
            "{} already holds a run ({}); pass --resume to continue it or --overwrite to start "
            "over",
            dir.string(), to_string(status)));
      }
      if (options.overwrite) {
        if (const auto foreign = foreign_entries(dir); !foreign.empty()) {
          throw BadInput(fmt::format(
              "{} holds {} that chdqn did not write ({}{}); --overwrite empties only a run "
              "folder: choose another run_name or out_dir, or move them away",
              dir.string(), foreign.size() == 1 ? "an entry" : "entries",
              fmt::join(foreign.begin(), foreign.begin() + std::min<std::size_t>(foreign.size(), 5),
                        ", "),
              foreign.size() > 5 ? fmt::format(", ... {} in all", foreign.size()) : ""));
        }
      }
      if (options.resume && is_done(status)) {
        total.members.push_back(MemberResult{.run_dir = dir.string(),
                                             .status = status,
                                             .skipped = true,
                                             .message = "already " + to_string(status)});
        continue;
      }
      Pending p{.spec = &m, .dir = dir, .lock = &lock};
      if (options.resume) {
        p.checkpoints = usable_checkpoints(m, dir);
        if (p.checkpoints.empty() && has_run_files(dir)) {
          // A run killed before its first checkpoint starts over; a finished run whose
          // summary.json is lost or damaged is never trained again over its curve.
          if (const std::string why = finished_without_summary(m, dir, status); !why.empty()) {
            throw BadInput(fmt::format(
                "{} has no checkpoint to resume from and looks finished: {}; --resume does not "
                "train it again over its curve (restore its {}, or start over with --overwrite)",
                dir.string(), why, run_file::kSummary));
          }
          spdlog::warn("{} ({}) has no checkpoint to resume from: starting it over", dir.string(),
                       to_string(status));
        }
      }
      to_run.push_back(dir);
      pending.push_back(std::move(p));
    }

    for (auto& group : choose_groups(std::move(pending))) {
      std::vector<PreparedMember> prepared;
      std::vector<uint64_t> seeds;
      for (auto& p : group) {
        seeds.push_back(p.spec->config.seed);
        PreparedMember member{.spec = *p.spec, .dir = p.dir, .lock = p.lock};
        if (p.chosen) {
          member.resume = std::move(p.chosen->record);
          member.resume_file = p.chosen->file;
        }
        prepared.push_back(std::move(member));
      }
      runs.push_back(std::make_unique<PopulationRun>(
          std::move(prepared), make_population(group.front().spec->config, seeds), options));
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const BadInput&) {
    throw;
  } catch (const std::exception& e) {  // a folder that cannot be made, a file cut short, ...
    throw BadInput(one_line(e));
  }
  if (StopRequest::requested()) {  // a signal before the first write: stop, nothing written
    for (const auto& dir : to_run) {
      total.members.push_back(MemberResult{
          .run_dir = dir.string(),
          .status = RunStatus::kInterrupted,
          .message = fmt::format("signal {} before training started; nothing was written",
                                 StopRequest::signal_number())});
    }
    return total;
  }
  locks.keep();

  // ---- phase 2: write and train.
  if (options.overwrite) {  // only chdqn's files (phase 1 refused a folder with others)
    for (const auto& dir : locks.dirs()) {
      for (const auto& entry : fs::directory_iterator(dir)) {
        const fs::path name = entry.path().filename();
        if (name != DirLock::kFileName && is_run_file(name)) fs::remove(entry.path());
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
