#include "dqn/run.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <string_view>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "core/runtime.h"
#include "core/signals.h"
#include "dqn/run_files.h"

namespace chdqn {
namespace fs = std::filesystem;

namespace {

std::size_t count_fields(std::string_view row) {
  return static_cast<std::size_t>(std::count(row.begin(), row.end(), ',')) + 1;
}

// The problem with the first `bytes` bytes of a CSV file that a checkpoint says are its rows
// ("" if none): resuming cuts the file there, so they must be exactly the header and whole rows
// of the header's width, ending at a row's end; for curve.csv (`returns` given) one row per
// episode of the checkpoint, numbered from 1, each with that episode's return. A file edited
// since (a row made longer, say) would otherwise be cut mid-row and appended to.
std::string csv_prefix_problem(const fs::path& file, int64_t bytes, std::string_view header,
                               const std::vector<double>* returns) {
  std::ifstream in(file, std::ios::binary);
  std::string text(static_cast<std::size_t>(bytes), '\0');
  if (!in.read(text.data(), bytes)) return "cannot be read";
  if (bytes == 0) return returns != nullptr && !returns->empty() ? "is empty" : "";
  if (!text.starts_with(std::string(header) + "\n")) return "does not begin with its header";
  if (text.back() != '\n') {
    return fmt::format("byte {} (where the checkpoint's rows end) is not the end of a row", bytes);
  }
  const std::size_t fields = count_fields(header);
  std::size_t row = 0;
  for (std::size_t pos = header.size() + 1; pos < text.size(); ++row) {
    const std::size_t end = text.find('\n', pos);
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    if (count_fields(line) != fields) {
      return fmt::format("row {} has {} fields, not the header's {}", row + 1, count_fields(line),
                         fields);
    }
    if (returns == nullptr) continue;
    if (row >= returns->size()) break;
    const auto comma1 = line.find(',');
    const auto comma2 = line.find(',', comma1 + 1);
    const auto comma3 = line.find(',', comma2 + 1);
    const std::string_view episode = line.substr(0, comma1);
    const std::string_view ret = line.substr(comma2 + 1, comma3 - comma2 - 1);
    if (episode != std::to_string(row + 1) || ret != fmt::format("{}", (*returns)[row])) {
      return fmt::format("row {} is not episode {} with the return {} the checkpoint recorded",
                         row + 1, row + 1, (*returns)[row]);
    }
  }
  if (returns != nullptr && row != returns->size()) {
    return fmt::format("holds {} rows where the checkpoint recorded {} episodes", row,
                       returns->size());
  }
  return "";
}

void remove_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".tmp") fs::remove(entry.path(), ec);
  }
}

}  // namespace

PopulationRun::PopulationRun(std::vector<PreparedMember> members,
                             std::unique_ptr<Population> population, const TrainOptions& options)
    : pop_(std::move(population)),
      options_(options),
      progress_(resolved_run_name(members.at(0).spec.config), options.quiet),
      start_(std::chrono::steady_clock::now()) {
  for (auto& p : members) {
    const uint64_t seed = p.spec.config.seed;
    members_.push_back(Member{.prepared = std::move(p), .eval_rng = Rng(seed, Stream::kEvalReset)});
  }
  for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
    Member& m = members_[k];
    if (!m.prepared.resume) continue;
    const fs::path& dir = m.prepared.dir;
    try {
      StateIO io = StateIO::apply(*m.prepared.resume);
      pop_->visit_state(k, io);
      visit_record(m, io);
      io.finish_apply();
    } catch (const CheckpointMismatch& e) {
      throw CheckpointMismatch(fmt::format(
          "{}: the checkpoint does not fit this run: {}; start over with --overwrite, or resume "
          "with the run's config.yaml",
          dir.string(), e.what()));
    }
    m.prepared.resume.reset();  // free the record's copy of the replay memory
    for (const auto& [file, bytes] : {std::pair{run_file::kCurve, m.resume_curve_bytes},
                                      std::pair{run_file::kEval, m.resume_eval_bytes}}) {
      std::error_code ec;
      const auto size = fs::file_size(dir / file, ec);
      if (ec || static_cast<int64_t>(size) < bytes) {
        throw std::runtime_error(fmt::format(
            "{}: {} bytes, but its checkpoint holds {} (the file was cut or replaced); start over "
            "with --overwrite",
            (dir / file).string(), ec ? 0 : size, bytes));
      }
      const bool curve = std::string_view(file) == run_file::kCurve;
      if (const std::string problem =
              csv_prefix_problem(dir / file, bytes, curve ? kCurveHeader : kEvalHeader,
                                 curve ? &m.history.returns : nullptr);
          !problem.empty()) {
        throw std::runtime_error(fmt::format(
            "{}: {}: the file was edited or replaced since its checkpoint, so resuming would cut "
            "it at byte {}; restore it, or start over with --overwrite",
            (dir / file).string(), problem, bytes));
      }
    }
  }
}

void PopulationRun::open_files(int64_t k) {
  Member& m = members_[k];
  const fs::path& dir = m.prepared.dir;
  fs::create_directories(dir);
  const bool resumed = m.resume_curve_bytes >= 0;
  if (resumed && m.prepared.resume_file.filename() == kPreviousCheckpointFile) {
    // Resumed from the previous checkpoint: the latest one (damaged, or ahead of the step its
    // population resumes from) must not become the "previous" one at the next save.
    fs::remove(dir / kCheckpointFile);
  }
  m.curve.emplace(dir / run_file::kCurve, kCurveHeader, resumed ? m.resume_curve_bytes : 0);
  m.eval.emplace(dir / run_file::kEval, kEvalHeader, resumed ? m.resume_eval_bytes : 0);
  atomic_write(dir / run_file::kConfig, m.prepared.spec.resolved_yaml);
  std::error_code ec;
  fs::remove(dir / run_file::kSummary, ec);
}

// The run-management half of a member's checkpoint (the algorithm lists its own half).
void PopulationRun::visit_record(Member& m, StateIO& io) {
  std::string fingerprint = m.prepared.spec.fingerprint;
  io.field("fingerprint", fingerprint);
  if (io.applying() && fingerprint != m.prepared.spec.fingerprint) {
    throw CheckpointMismatch("made with a different config");
  }
  io.field("history.returns", m.history.returns);
  io.field("history.best_avg", m.history.best_avg);
  io.field("history.solved_at_episode", m.history.solved_at_episode);
  io.field("history.last_eval", m.history.last_eval);
  io.field("history.last_eval_step", m.history.last_eval_step);
  io.field("history.eval_points", m.history.eval_points);
  double wall = io.applying() ? 0.0 : m.history.wall_s + wall_now();
  io.field("history.wall_s", wall);
  if (io.applying()) m.history.wall_s = wall;
  io.field("rng.eval", m.eval_rng);
  // Before its files are opened, a restored member's rows are those of its checkpoint.
  int64_t curve_bytes = m.curve ? m.curve->bytes() : std::max<int64_t>(m.resume_curve_bytes, 0);
  int64_t eval_bytes = m.eval ? m.eval->bytes() : std::max<int64_t>(m.resume_eval_bytes, 0);
  io.field("files.curve_bytes", curve_bytes);
  io.field("files.eval_bytes", eval_bytes);
  if (io.applying()) {  // rows written after the checkpoint (e.g. before a SIGKILL) are cut
    m.resume_curve_bytes = curve_bytes;
    m.resume_eval_bytes = eval_bytes;
  }
}

void PopulationRun::diverged(int64_t k, const std::string& why) {
  finish(k, RunStatus::kDiverged, why);
}

bool PopulationRun::episode_ended(int64_t k, const EpisodeEnd& e) {
  Member& m = members_[k];
  const RunConfig& c = m.config();
  m.history.returns.push_back(e.ret);
  const int64_t episode = m.history.episodes();
  const auto window = static_cast<std::size_t>(c.solve.window);
  if (m.history.returns.size() >= window) {
    const double avg = tail_mean(m.history.returns, window);
    m.history.best_avg = std::max(m.history.best_avg.value_or(avg), avg);
    if (!m.history.solved_at_episode && avg >= c.solve.threshold) {
      m.history.solved_at_episode = episode;
    }
  }
  m.curve->row(format_row(CurveRow{.episode = episode,
                                   .env_steps = pop_->global_step(),
                                   .ret = e.ret,
                                   .shaped_ret = e.shaped_ret,
                                   .length = e.length,
                                   .epsilon = pop_->epsilon(),
                                   .mean_loss = e.mean_loss,
                                   .mean_q = e.mean_q,
                                   .clamp_fraction = e.clamp_fraction,
                                   .wall_s = wall_now() + m.history.wall_s}));
  const auto& ev = c.evaluation;
  if (ev.episodes > 0 && ev.every_episodes > 0 && episode % ev.every_episodes == 0) {
    evaluate({k}, {&m.eval_rng});
  }
  // Checkpoints follow the episodes of the lead member: the first one still running.
  const auto lead =
      std::find_if(members_.begin(), members_.end(), [&](const Member& x) { return !x.finished; });
  if (lead != members_.end() && lead - members_.begin() == k && c.checkpoint.every_episodes > 0 &&
      episode % c.checkpoint.every_episodes == 0) {
    checkpoint_due_ = true;
  }
  if (c.budget.episodes > 0 && episode >= c.budget.episodes) {
    finish(k, RunStatus::kCompleted, "");
    return false;
  }
  return true;
}

void PopulationRun::after_step() {
  const int64_t step = pop_->global_step();
  // Fixed-step evaluation points: every member due is evaluated at once (members share the
  // step). Each point has a stream of its own: its start states do not depend on how many
  // evaluations ran before it, and are the same for every model at that point and seed.
  std::vector<int64_t> due;
  std::vector<Rng> point_rngs;
  for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
    const Member& m = members_[k];
    const auto& ev = m.config().evaluation;
    if (!m.finished && ev.episodes > 0 && ev.every_steps > 0 && step % ev.every_steps == 0) {
      due.push_back(k);
      point_rngs.push_back(
          Rng::substream(m.config().seed, Stream::kEvalPoint, step / ev.every_steps));
    }
  }
  if (!due.empty()) {
    std::vector<Rng*> rngs;
    for (auto& r : point_rngs) rngs.push_back(&r);
    evaluate(due, rngs);
    for (const int64_t k : due) ++members_[k].history.eval_points;
  }
  for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
    Member& m = members_[k];
    if (!m.finished && m.config().budget.steps > 0 && step >= m.config().budget.steps) {
      finish(k, RunStatus::kCompleted, "");
    }
  }
}

void PopulationRun::evaluate(const std::vector<int64_t>& which, const std::vector<Rng*>& rngs) {
  const int episodes = members_.front().config().evaluation.episodes;
  const auto results = pop_->evaluate(which, episodes, rngs);
  for (std::size_t i = 0; i < which.size(); ++i) {
    Member& m = members_[which[i]];
    const std::vector<double>& returns = results[i];
    const double mean = std::accumulate(returns.begin(), returns.end(), 0.0) / returns.size();
    double var = 0;
    for (const double r : returns) var += (r - mean) * (r - mean);
    m.history.last_eval = mean;
    m.history.last_eval_step = pop_->global_step();
    m.eval->row(format_row(EvalRow{.episode = m.history.episodes(),
                                   .env_steps = pop_->global_step(),
                                   .mean = mean,
                                   .std = std::sqrt(var / returns.size()),
                                   .min = *std::min_element(returns.begin(), returns.end()),
                                   .max = *std::max_element(returns.begin(), returns.end()),
                                   .episodes = episodes,
                                   .wall_s = wall_now() + m.history.wall_s}));
  }
}

void PopulationRun::finish(int64_t k, RunStatus status, const std::string& message) {
  Member& m = members_[k];
  pop_->stop(k);
  m.finished = true;
  m.status = status;
  m.message = message;
  m.env_steps = pop_->global_step();
  m.gradient_updates = pop_->gradient_updates();
  const fs::path& dir = m.prepared.dir;
  if (status == RunStatus::kCompleted && m.config().evaluation.episodes > 0 &&
      m.history.last_eval_step != pop_->global_step()) {
    evaluate({k}, {&m.eval_rng});  // the final greedy evaluation, unless one ran at this step
  }
  if (m.curve) m.curve->sync();
  if (m.eval) m.eval->sync();
  if (status == RunStatus::kCompleted || status == RunStatus::kDiverged) {
    pop_->save_model(k, dir / run_file::kModel);
  }
  write_summary(m);
  m.recorded = true;
  if (is_done(status)) {  // a finished run is never resumed
    for (const auto& f : checkpoint_files(dir)) fs::remove(f);
  }
}

// After a failure: every member whose outcome is not recorded yet - unfinished, or finishing
// when the failure came (e.g. its model.pt could not be written) - is marked failed where a
// summary can still be written; temporaries are removed; the last good checkpoints stay for
// --resume.
void PopulationRun::fail_all(const std::string& message) {
  for (Member& m : members_) {
    remove_temporaries(m.prepared.dir);
    if (m.recorded) continue;
    m.finished = true;
    m.status = RunStatus::kFailed;
    m.message = message;
    m.env_steps = pop_->global_step();
    m.gradient_updates = pop_->gradient_updates();
    for (auto* csv : {&m.curve, &m.eval}) {
      try {
        if (*csv) (*csv)->sync();
      } catch (const std::exception& e) {
        spdlog::error("{}", one_line(e));
      }
    }
    try {
      write_summary(m);
      m.recorded = true;
    } catch (const std::exception& e) {
      spdlog::error("{}: cannot write {} either: {}", m.prepared.dir.string(), run_file::kSummary,
                    one_line(e));
    }
    remove_temporaries(m.prepared.dir);
  }
}

void PopulationRun::write_summary(const Member& m) const {
  const RunConfig& c = m.config();
  const double wall = wall_now() + m.history.wall_s;
  const PopulationFacts f = pop_->facts();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const int64_t peak_rss = static_cast<int64_t>(usage.ru_maxrss) * 1024;  // Linux: in KiB
  const RunSummary s{
      .status = to_string(m.status),
      .message = m.message,
      .env = c.env,
      .model = model_label(c.network),
      .seed = c.seed,
      .episodes = m.history.episodes(),
      .env_steps = m.env_steps,
      .gradient_updates = m.gradient_updates,
      .wall_s = wall,
      .steps_per_s = wall > 0 ? static_cast<double>(m.env_steps) / wall : 0,
      .parameters = f.parameters_per_member,
      .feature_dim = f.feature_dim,
      .replay_bytes = f.replay_bytes_per_member,
      .population = pop_->size(),
      .peak_rss_bytes = peak_rss,
      .peak_rss_bytes_per_member = peak_rss / std::max<int64_t>(1, pop_->size()),
      .score_window = c.score_window,
      .final_score = tail_mean(m.history.returns, static_cast<std::size_t>(c.score_window)),
      .final_eval = m.history.last_eval,
      .best_avg = m.history.best_avg,
      .solve_threshold = c.solve.threshold,
      .solve_window = c.solve.window,
      .solved_at_episode = m.history.solved_at_episode,
      .diverged_at_step =
          m.status == RunStatus::kDiverged ? std::optional(m.env_steps) : std::nullopt};
  atomic_write(m.prepared.dir / run_file::kSummary, summary_json(s));
}

void PopulationRun::checkpoint_all() {
  checkpoint_due_ = false;
  for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
    Member& m = members_[k];
    if (m.finished) continue;
    m.curve->sync();
    m.eval->sync();
    save_checkpoint(m.prepared.dir, capture(k));
  }
}

StateRecord PopulationRun::capture(int64_t k) {
  StateRecord record;
  StateIO io = StateIO::capture(record);
  pop_->visit_state(k, io);
  visit_record(members_[k], io);
  return record;
}

double PopulationRun::wall_now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool PopulationRun::any_active() const {
  return std::any_of(members_.begin(), members_.end(), [](const Member& m) { return !m.finished; });
}

ProgressSnapshot PopulationRun::snapshot() const {
  ProgressSnapshot s;
  int64_t min_ep = std::numeric_limits<int64_t>::max();
  double avg = 0;
  int active = 0;
  const RunConfig& c = members_.front().config();
  for (const Member& m : members_) {
    if (m.finished) continue;
    ++active;
    min_ep = std::min(min_ep, m.history.episodes());
    if (!m.history.returns.empty()) {
      avg += tail_mean(m.history.returns, static_cast<std::size_t>(c.score_window));
    }
  }
  s.members = static_cast<int>(members_.size());
  s.episodes = active > 0 ? min_ep : 0;
  s.avg_return = active > 0 ? avg / active : 0;
  s.score_window = c.score_window;
  s.env_steps = pop_->global_step();
  s.epsilon = pop_->epsilon();
  const double wall = wall_now();
  s.steps_per_s = wall > 0 ? static_cast<double>(s.env_steps - start_step_) / wall : 0;
  double remaining = -1;
  if (c.budget.steps > 0) remaining = static_cast<double>(c.budget.steps - s.env_steps);
  if (c.budget.episodes > 0 && s.episodes > 0) {
    const double per_episode = static_cast<double>(s.env_steps) / static_cast<double>(s.episodes);
    const double by_ep = per_episode * static_cast<double>(c.budget.episodes - s.episodes);
    remaining = remaining < 0 ? by_ep : std::min(remaining, by_ep);
  }
  s.eta_s = remaining >= 0 && s.steps_per_s > 0 ? remaining / s.steps_per_s : -1;
  return s;
}

TrainResult PopulationRun::run() {
  start_ = std::chrono::steady_clock::now();
  bool interrupted = false;
  try {
    std::vector<int64_t> fresh;
    for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
      open_files(k);
      if (members_[k].resume_curve_bytes < 0) fresh.push_back(k);
    }
    pop_->start(fresh);
    start_step_ = pop_->global_step();
    while (any_active()) {
      pop_->step(*this);
      after_step();
      if (StopRequest::requested()) {
        interrupted = true;
        break;
      }
      if (checkpoint_due_) checkpoint_all();
      progress_.update(snapshot());
    }
    if (interrupted) {
      checkpoint_all();
      for (int64_t k = 0; k < static_cast<int64_t>(members_.size()); ++k) {
        if (!members_[k].finished) {
          finish(k, RunStatus::kInterrupted,
                 fmt::format("signal {} at env step {}; rerun with --resume",
                             StopRequest::signal_number(), pop_->global_step()));
        }
      }
    }
  } catch (const std::exception& e) {
    const std::string why = one_line(e);
    spdlog::error("[{}] failed at env step {}: {}", resolved_run_name(members_.front().config()),
                  pop_->global_step(), why);
    fail_all(why);
  }
  TrainResult result;
  result.wall_s = wall_now();
  for (const Member& m : members_) {
    const RunConfig& c = m.config();
    result.members.push_back(MemberResult{
        .run_dir = m.prepared.dir.string(),
        .status = m.status,
        .message = m.message,
        .episodes = m.history.episodes(),
        .env_steps = m.env_steps,
        .final_score = tail_mean(m.history.returns, static_cast<std::size_t>(c.score_window)),
        .final_eval = m.history.last_eval,
        .solved_at_episode = m.history.solved_at_episode});
  }
  progress_.finish(fmt::format("{} after {} env steps, {}", interrupted ? "interrupted" : "done",
                               pop_->global_step(), format_duration(result.wall_s)));
  return result;
}

}  // namespace chdqn
