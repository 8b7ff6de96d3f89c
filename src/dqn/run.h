// PopulationRun: everything around the algorithm for one population of K members - the
// run-management room. It owns the run folders (locked for its whole life), records each
// member's episodes (curve.csv), greedy evaluations (eval.csv), summary.json and model.pt,
// schedules evaluations and checkpoints, polls the stop request (SIGINT/SIGTERM), prints
// progress, and turns any failure after the first write into a `failed` run instead of a
// half-written folder. The algorithm is behind the `Population` interface (dqn/population.h),
// so this room is ordinary, non-template code.
//
// Phases (docs/architecture.md): train() checks everything that can be checked and takes the
// locks before constructing a PopulationRun (bad input: exit 2, nothing written); from the
// constructor on, a problem ends the member as `failed` (exit 1) and a signal as
// `interrupted` (exit 3), each with a summary.json where it can still be written.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/dir_lock.h"
#include "core/files.h"
#include "core/rng.h"
#include "dqn/checkpoint.h"
#include "dqn/population.h"
#include "dqn/progress.h"
#include "dqn/run_status.h"
#include "dqn/train.h"

namespace chdqn {

// A member as train() hands it over: its spec, its locked folder, and the checked checkpoint
// to resume from (none: a fresh start).
struct PreparedMember {
  MemberSpec spec;
  std::filesystem::path dir;
  DirLock* lock = nullptr;  // held by train() for the whole call
  std::optional<StateRecord> resume;
  std::filesystem::path resume_file;  // the checkpoint file `resume` was read from
};

// Per-member history and counters: what summary.json is made of (checkpointed).
struct MemberHistory {
  std::vector<double> returns;     // environment return of every finished episode
  std::optional<double> best_avg;  // best mean over solve.window consecutive episodes
  std::optional<int64_t> solved_at_episode;
  std::optional<double> last_eval;
  int64_t last_eval_step = -1;  // env step of the last evaluation
  int64_t eval_points = 0;      // fixed-step evaluation points done (evaluation.every_steps)
  double wall_s = 0;            // training wall time of earlier sessions
  int64_t episodes() const { return static_cast<int64_t>(returns.size()); }
};

class PopulationRun final : private StepObserver {
 public:
  // Phase 1 (nothing written): restores the resumed members' records into memory and checks
  // their files; throws CheckpointMismatch or std::runtime_error naming the folder.
  PopulationRun(std::vector<PreparedMember> members, std::unique_ptr<Population> population,
                const TrainOptions& options);
  // Phase 2: opens the files and trains until every member has finished or a signal stops it.
  // Never throws for a problem of the run itself: it ends the members as `failed`.
  TrainResult run();

  // Member k's checkpoint record as it stands (what checkpoint.pt gets).
  StateRecord capture(int64_t k);

 private:
  struct Member {
    PreparedMember prepared;
    MemberHistory history;
    Rng eval_rng;  // evaluation.every_episodes and the final evaluation
    std::optional<CsvFile> curve;
    std::optional<CsvFile> eval;
    int64_t resume_curve_bytes = -1;  // restored members: the rows that belong to the
    int64_t resume_eval_bytes = -1;   //   checkpoint (later rows are cut when files open)
    bool finished = false;            // takes no further steps
    bool recorded = false;            // its outcome is in summary.json
    RunStatus status = RunStatus::kPartial;
    std::string message;
    int64_t env_steps = 0;  // when it finished
    int64_t gradient_updates = 0;
    const RunConfig& config() const { return prepared.spec.config; }
  };

  // StepObserver
  void diverged(int64_t k, const std::string& why) override;
  bool episode_ended(int64_t k, const EpisodeEnd& episode) override;

  void open_files(int64_t k);  // CSVs (fresh, or cut back to the checkpoint), config.yaml
  void after_step();           // fixed-step evaluations, step budgets
  void evaluate(const std::vector<int64_t>& which, const std::vector<Rng*>& rngs);
  void finish(int64_t k, RunStatus status, const std::string& message);
  void fail_all(const std::string& message);  // every member not yet recorded: failed
  void checkpoint_all();
  void visit_record(Member& m, StateIO& io);
  void write_summary(const Member& m) const;
  double wall_now() const;
  ProgressSnapshot snapshot() const;
  bool any_active() const;

  std::vector<Member> members_;
  std::unique_ptr<Population> pop_;
  TrainOptions options_;
  Progress progress_;
  std::chrono::steady_clock::time_point start_;
  int64_t start_step_ = 0;
  bool checkpoint_due_ = false;
};

}  // namespace chdqn
