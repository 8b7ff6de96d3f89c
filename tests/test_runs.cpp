// Run folders that cannot be corrupted ([RUNS], issue 12 items 1-4, 10, 12; [CORE] exit codes by
// phase), tested the way a user or a lab sharing one results folder meets them: two writers on
// one folder, torn and damaged checkpoints, budgets already spent, a full disk, SIGTERM in the
// first instants, absurd sizes, and every documented training option past learning_starts.
//
// Tests tagged [cli] only run the binary; CHDQN_TEST_BINARY=<an older chdqn> runs them against
// another build (tests/test_util.h).
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <tuple>

#include <torch/torch.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "config/yaml_config.h"
#include "core/dir_lock.h"
#include "core/runtime.h"
#include "dqn/dqn_state.h"
#include "dqn/run.h"
#include "dqn/train.h"
#include "test_util.h"

namespace fs = std::filesystem;
using namespace chdqn;
using Catch::Contains;

namespace {

const std::string kConfig = fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/cartpole.yaml";
const fs::path kRun = "cartpole/mlp/seed0";

// `chdqn train` on CartPole with the MLP: 6,000 env steps (~170 episodes, about 0.9 s of one core
// on the project VM), a checkpoint every 10 episodes, a 2-episode evaluation every 25. `sets`
// replace or add keys.
std::vector<std::string> train_args(const std::string& out,
                                    const std::map<std::string, std::string>& sets = {},
                                    const std::vector<std::string>& flags = {}) {
  std::map<std::string, std::string> s = {{"budget.episodes", "0"},
                                          {"budget.steps", "6000"},
                                          {"dqn.learning_starts", "500"},
                                          {"checkpoint.every_episodes", "10"},
                                          {"evaluation.every_episodes", "25"},
                                          {"evaluation.episodes", "2"}};
  for (const auto& [k, v] : sets) s[k] = v;
  std::vector<std::string> a = {"train", "--config", kConfig, "--out", out, "--quiet"};
  for (const auto& [k, v] : s) {
    a.push_back("--set");
    a.push_back(k + "=" + v);
  }
  a.insert(a.end(), flags.begin(), flags.end());
  return a;
}

// The uninterrupted run of train_args(): its curve.csv and eval.csv without wall_s.
struct Reference {
  std::string curve, eval;
};
const Reference& reference() {
  static test::TempDir dir;
  static const Reference ref = [] {
    std::string out;
    const int code = test::run_cli(train_args(dir / "ref"), &out);
    INFO(out);
    REQUIRE(code == 0);
    const fs::path run = dir.path() / "ref" / kRun;
    return Reference{test::without_last_column(test::slurp(run / "curve.csv")),
                     test::without_last_column(test::slurp(run / "eval.csv"))};
  }();
  return ref;
}

std::string curve_of(const fs::path& run) {
  return test::without_last_column(test::slurp(run / "curve.csv"));
}
std::string eval_of(const fs::path& run) {
  return test::without_last_column(test::slurp(run / "eval.csv"));
}
nlohmann::json summary_of(const fs::path& run) {
  return nlohmann::json::parse(test::slurp(run / "summary.json"));
}

std::vector<fs::path> temporaries(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().extension() == ".tmp") out.push_back(e.path());
  }
  return out;
}

// LibTorch's backtrace or a raw std::bad_alloc: what no user input may ever produce.
void check_no_backtrace(const std::string& output) {
  CHECK_THAT(output, !Contains("Exception raised from"));
  CHECK_THAT(output, !Contains("frame #"));
  CHECK_THAT(output, !Contains("terminate called"));
  CHECK_THAT(output, !Contains("std::bad_alloc"));
}

// A run of train_args() stopped by SIGTERM once it has two checkpoints (checkpoint.pt and
// checkpoint.prev.pt); returns its run folder. The signal must land mid-run: a run that ended
// first (this thread descheduled for the ~0.3 s from that checkpoint to the run's end) is
// started again, up to 3 times.
fs::path interrupted_run(const test::TempDir& tmp, const std::string& name,
                         const std::map<std::string, std::string>& sets = {},
                         int signal = SIGTERM) {
  const fs::path run = tmp.path() / name / kRun;
  for (int attempt = 0; attempt < 3; ++attempt) {
    fs::remove_all(tmp.path() / name);
    const pid_t pid = test::spawn_cli(train_args(tmp / name, sets), tmp / (name + ".log"));
    REQUIRE(test::wait_for([&] { return fs::exists(run / "checkpoint.prev.pt"); }));
    ::kill(pid, signal);
    const int code = test::wait_child(pid);
    INFO(test::slurp(tmp / (name + ".log")));
    if (code == 0) {
      WARN("the run ended before SIGTERM reached it; starting it again");
      continue;
    }
    REQUIRE(code == 3);
    REQUIRE(fs::exists(run / "checkpoint.pt"));
    REQUIRE(fs::exists(run / "checkpoint.prev.pt"));
    return run;
  }
  FAIL("3 runs ended before SIGTERM reached them");
  return run;
}

void flip_bytes(const fs::path& file, std::size_t at, std::size_t n) {
  std::string bytes = test::slurp(file);
  REQUIRE(at + n <= bytes.size());
  for (std::size_t i = at; i < at + n; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

// A position in the middle of a checkpoint's tensor data: after the first tensor record of the
// zip archive LibTorch writes ("<archive>/data/0"), before its central directory.
std::size_t inside_tensor_data(const fs::path& file) {
  const std::string bytes = test::slurp(file);
  const std::size_t first = bytes.find("/data/0");
  const std::size_t directory = bytes.find("PK\x01\x02");
  REQUIRE(first != std::string::npos);
  REQUIRE(directory != std::string::npos);
  const std::size_t mid = bytes.size() / 2;
  REQUIRE(first < mid);
  REQUIRE(mid + 64 < directory);
  return mid;
}

}  // namespace

// ---- 1. one writer per run folder --------------------------------------------------------

TEST_CASE(
    "lock: two --resume writers started together on one fresh folder: one trains, the "
    "other exits 2 naming the folder and the holder's pid",
    "[runs][cli][lock]") {
  const Reference& ref = reference();
  test::TempDir tmp;
  const auto args = train_args(tmp / "out", {}, {"--resume"});
  const fs::path run = tmp.path() / "out" / kRun;
  const pid_t a = test::spawn_cli(args, tmp / "a.log");
  const pid_t b = test::spawn_cli(args, tmp / "b.log");
  // Whichever takes the lock writes its pid into .lock; paused there (SIGSTOP) it holds the
  // lock until the other has tried, however slowly that one starts on a loaded machine.
  pid_t holder = 0;
  REQUIRE(test::wait_for([&] {
    const std::string pid = fs::exists(run / ".lock") ? test::slurp(run / ".lock") : "";
    holder = pid.empty() ? 0 : static_cast<pid_t>(std::strtol(pid.c_str(), nullptr, 10));
    return holder == a || holder == b;
  }));
  REQUIRE(test::pause_child(holder));
  const pid_t other = holder == a ? b : a;
  const int code_other = test::wait_child(other);
  ::kill(holder, SIGCONT);
  const int code_holder = test::wait_child(holder);
  const int code_a = holder == a ? code_holder : code_other;
  const int code_b = holder == b ? code_holder : code_other;
  const std::string log_a = test::slurp(tmp / "a.log");
  const std::string log_b = test::slurp(tmp / "b.log");
  INFO("a: " << code_a << "\n" << log_a << "\nb: " << code_b << "\n" << log_b);
  REQUIRE(code_holder == 0);
  REQUIRE(code_other == 2);
  const pid_t winner = holder;
  const std::string refused = holder == a ? log_b : log_a;
  CHECK_THAT(refused, Contains(run.string()) && Contains("pid " + std::to_string(winner)));
  CHECK(test::lines_of(refused).size() == 1);
  check_no_backtrace(refused);
  CHECK(curve_of(run) == ref.curve);  // every row once, in order
  CHECK(eval_of(run) == ref.eval);
  CHECK(summary_of(run).at("status") == "completed");
}

TEST_CASE(
    "lock: held while a writer lives, released when it is SIGKILLed; --resume then "
    "completes the run",
    "[runs][cli][lock]") {
  const Reference& ref = reference();
  test::TempDir tmp;
  const fs::path run = tmp.path() / "out" / kRun;
  // The reference implementation (the same curves, bit for bit, ~3x slower): the holder must
  // still be training when its first checkpoint is seen.
  const auto args =
      train_args(tmp / "out", {{"network.implementation", "reference"}}, {"--resume"});
  const pid_t holder = test::spawn_cli(args, tmp / "holder.log");
  REQUIRE(test::wait_for([&] { return fs::exists(run / "checkpoint.pt"); }));
  // Paused (SIGSTOP) right after its first checkpoint, the holder keeps its lock however long
  // the second writer takes to start on a loaded machine, and cannot finish first.
  REQUIRE(test::pause_child(holder));
  std::string out;
  CHECK(test::run_cli(args, &out) == 2);  // while the holder lives
  CHECK_THAT(out, Contains(run.string()) && Contains("pid " + std::to_string(holder)));
  ::kill(holder, SIGKILL);
  CHECK(test::wait_child(holder) == 128 + SIGKILL);
  CHECK(fs::exists(run / ".lock"));  // the file stays; the kernel dropped the lock
  CHECK(test::run_cli(args, &out) == 0);
  INFO(out);
  CHECK(curve_of(run) == ref.curve);
  CHECK(eval_of(run) == ref.eval);
  CHECK(summary_of(run).at("status") == "completed");
}

TEST_CASE(
    "DirLock: one holder per folder, even within a process; the holder's pid for the "
    "refused; a removed lock file is made anew",
    "[runs][lock]") {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "a/b";
  std::string holder;
  auto first = DirLock::try_acquire(dir, &holder);
  REQUIRE(first);
  CHECK(test::slurp(dir / ".lock") == std::to_string(::getpid()) + "\n");
  CHECK_FALSE(DirLock::try_acquire(dir, &holder));  // open-file-description locks: per open()
  CHECK(holder == "pid " + std::to_string(::getpid()));
  first->remove_file();  // still held: a writer that opened the file before is refused
  CHECK_FALSE(fs::exists(dir / ".lock"));
  first.reset();
  auto second = DirLock::try_acquire(dir, &holder);
  REQUIRE(second);
  CHECK(fs::exists(dir / ".lock"));
}

// ---- 2. checkpoints: checksums, fallback, budgets ------------------------------------------

TEST_CASE(
    "a torn checkpoint.pt: --resume warns, resumes from checkpoint.prev.pt and finishes "
    "with the uninterrupted curve",
    "[runs][cli][checkpoint]") {
  const Reference& ref = reference();
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "torn");
  fs::resize_file(run / "checkpoint.pt", fs::file_size(run / "checkpoint.pt") / 2);
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "torn", {}, {"--resume"}), &out) == 0);
  INFO(out);
  CHECK_THAT(out, Contains((run / "checkpoint.pt").string() + ": corrupt checkpoint"));
  CHECK_THAT(out, Contains("resuming from " + (run / "checkpoint.prev.pt").string()));
  check_no_backtrace(out);
  CHECK(curve_of(run) == ref.curve);
  CHECK(eval_of(run) == ref.eval);
  CHECK(summary_of(run).at("status") == "completed");
}

TEST_CASE(
    "bytes flipped in checkpoint.pt's tensor data: caught by the checksum, --resume falls "
    "back to checkpoint.prev.pt",
    "[runs][cli][checkpoint]") {
  const Reference& ref = reference();
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "flip");
  flip_bytes(run / "checkpoint.pt", inside_tensor_data(run / "checkpoint.pt"), 64);
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "flip", {}, {"--resume"}), &out) == 0);
  INFO(out);
  CHECK_THAT(out, Contains((run / "checkpoint.pt").string() + ": corrupt checkpoint"));
  CHECK_THAT(out, Contains("resuming from " + (run / "checkpoint.prev.pt").string()));
  CHECK(curve_of(run) == ref.curve);
  CHECK(eval_of(run) == ref.eval);
  CHECK(summary_of(run).at("status") == "completed");
}

TEST_CASE(
    "after a fallback to checkpoint.prev.pt, the bad newer checkpoint never becomes the "
    "previous one",
    "[runs][cli][checkpoint]") {
  // Resuming from checkpoint.prev.pt, the next save would otherwise rename the bad (or, in a
  // population, newer) checkpoint.pt to checkpoint.prev.pt: one good checkpoint left, or a
  // "previous" one ahead of the latest. The resumed session saves only when it is stopped.
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "fb");
  fs::resize_file(run / "checkpoint.pt", 1000);
  const auto rows = fs::file_size(run / "curve.csv");
  const pid_t pid = test::spawn_cli(
      train_args(tmp / "fb", {{"checkpoint.every_episodes", "0"}}, {"--resume"}), tmp / "r.log");
  REQUIRE(test::wait_for([&] { return fs::file_size(run / "curve.csv") > rows; }));
  ::kill(pid, SIGTERM);
  CHECK(test::wait_child(pid) == 3);
  for (const char* name : {"checkpoint.pt", "checkpoint.prev.pt"}) {
    CAPTURE(name);
    CHECK_NOTHROW(load_checkpoint(run / name));
  }
}

TEST_CASE("both checkpoints bad: exit 2, one line naming both, no backtrace, nothing touched",
          "[runs][cli][checkpoint]") {
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "bad");
  fs::resize_file(run / "checkpoint.pt", fs::file_size(run / "checkpoint.pt") - 7);
  flip_bytes(run / "checkpoint.prev.pt", inside_tensor_data(run / "checkpoint.prev.pt"), 64);
  const auto before = test::snapshot(run);
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "bad", {}, {"--resume"}), &out) == 2);
  INFO(out);
  CHECK(test::lines_of(out).size() == 1);
  CHECK_THAT(out, Contains((run / "checkpoint.pt").string()) &&
                      Contains((run / "checkpoint.prev.pt").string()));
  check_no_backtrace(out);
  CHECK(test::snapshot(run) == before);
}

TEST_CASE("--resume with a budget at or below the checkpoint's progress: exit 2, nothing touched",
          "[runs][cli][checkpoint]") {
  test::TempDir tmp;
  // (The generator is made once: its values may not depend on this run's progress.)
  const auto [key, below] = GENERATE(std::pair<std::string, int>{"budget.steps", 0},
                                     std::pair<std::string, int>{"budget.steps", 1},
                                     std::pair<std::string, int>{"budget.episodes", 0},
                                     std::pair<std::string, int>{"budget.episodes", 1});
  const fs::path run = interrupted_run(tmp, "budget");
  const auto s = summary_of(run);  // written with the checkpoint: the same progress
  const int64_t value =
      s.at(key == "budget.steps" ? "env_steps" : "episodes").get<int64_t>() - below;
  CAPTURE(key, value);
  std::map<std::string, std::string> sets = {{key, std::to_string(value)}};
  if (key == "budget.episodes") sets["budget.steps"] = "0";
  const auto before = test::snapshot(run);
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "budget", sets, {"--resume"}), &out) == 2);
  INFO(out);
  CHECK_THAT(out, Contains(key + "=" + std::to_string(value)) && Contains("larger budget"));
  CHECK(test::snapshot(run) == before);
}

TEST_CASE("--resume when curve.csv is shorter than its checkpoint says: exit 2, nothing touched",
          "[runs][cli][checkpoint]") {
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "cut");
  fs::resize_file(run / "curve.csv", 200);
  const auto before = test::snapshot(run);
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "cut", {}, {"--resume"}), &out) == 2);
  INFO(out);
  CHECK_THAT(out, Contains((run / "curve.csv").string()) && Contains("--overwrite"));
  CHECK(test::snapshot(run) == before);
}

// ---- 3. write failures: a file-size limit, a full disk -------------------------------------

TEST_CASE(
    "a checkpoint write fails (RLIMIT_FSIZE): exit 1, summary failed naming the file, no "
    "temporaries, the last good checkpoint resumes to the uninterrupted curve",
    "[runs][cli][disk]") {
  // 288,000 bytes: every curve.csv / eval.csv / config.yaml / summary.json write fits, and the
  // checkpoints up to episode ~140 (<= 269 KB); the next one (~307 KB) does not.
  const Reference& ref = reference();
  test::TempDir tmp;
  const fs::path run = tmp.path() / "full" / kRun;
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "full"), &out, {.file_size = 288000}) == 1);
  INFO(out);
  check_no_backtrace(out);
  const auto s = summary_of(run);
  CHECK(s.at("status") == "failed");
  CHECK_THAT(s.at("message").get<std::string>(), Contains("checkpoint.pt"));
  CHECK(temporaries(tmp.path()).empty());
  CHECK_FALSE(fs::exists(run / "model.pt"));
  REQUIRE_NOTHROW(load_checkpoint(run / "checkpoint.pt"));  // the previous one, intact
  CHECK(test::run_cli(train_args(tmp / "full", {}, {"--resume"}), &out) == 0);
  CHECK(curve_of(run) == ref.curve);
  CHECK(eval_of(run) == ref.eval);
  CHECK(summary_of(run).at("status") == "completed");
}

TEST_CASE(
    "model.pt cannot be written (RLIMIT_FSIZE): exit 1, summary failed naming model.pt, no "
    "temporaries; --resume then completes",
    "[runs][cli][disk]") {
  // No checkpoints and 1,500 steps: every file but model.pt (~24 KB) stays below 16,000 bytes.
  test::TempDir tmp;
  const fs::path run = tmp.path() / "m" / kRun;
  const auto args =
      train_args(tmp / "m", {{"budget.steps", "1500"}, {"checkpoint.every_episodes", "0"}});
  std::string out;
  CHECK(test::run_cli(args, &out, {.file_size = 16000}) == 1);
  INFO(out);
  check_no_backtrace(out);
  REQUIRE(fs::exists(run / "summary.json"));
  const auto s = summary_of(run);
  CHECK(s.at("status") == "failed");
  CHECK_THAT(s.at("message").get<std::string>(), Contains("model.pt"));
  CHECK(temporaries(tmp.path()).empty());
  CHECK_FALSE(fs::exists(run / "model.pt"));
  const std::string curve = curve_of(run);
  CHECK(test::run_cli(args, &out) == 2);  // a failed run is not overwritten by accident
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  CHECK(test::run_cli(resume, &out) == 0);  // no checkpoint: it starts over, and says so
  CHECK_THAT(out, Contains(run.string() + " (failed) has no checkpoint to resume from"));
  CHECK(summary_of(run).at("status") == "completed");
  CHECK(fs::exists(run / "model.pt"));
  CHECK(curve_of(run) == curve);
}

TEST_CASE("a full disk (a 632 KB tmpfs): exit 1, summary failed, no temporaries, resumable",
          "[runs][cli][disk][tmpfs]") {
  // Needs a private mount namespace (root, or CAP_SYS_ADMIN): skipped where that is refused.
  if (std::system("unshare -m true >/dev/null 2>&1") != 0) {
    test::skip_binary("cannot create a mount namespace here (unshare -m)");
  }
  const Reference& ref = reference();
  test::TempDir tmp;
  const std::string mnt = tmp / "mnt";
  const std::string copy = tmp / "copy";
  fs::create_directories(mnt);
  fs::create_directories(copy);
  // The run sees a 632 KB disk: its checkpoints fit until three of them (previous, latest and
  // the one being written) no longer do. The folder is copied out before the mount goes away.
  std::string cmd = "mount -t tmpfs -o size=632k tmpfs " + mnt + " || exit 77; " + test::kBinary;
  for (const auto& a : train_args(mnt)) cmd += " '" + a + "'";
  cmd += " > " + (tmp / "log.txt") + " 2>&1; rc=$?; cp -a " + mnt + "/. " + copy + "/; exit $rc";
  std::ofstream(tmp / "run.sh") << cmd << "\n";
  const int status = std::system(("unshare -m sh " + (tmp / "run.sh")).c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 77) {
    test::skip_binary("cannot mount a tmpfs here");
  }
  const std::string log = test::slurp(tmp / "log.txt");
  INFO(log);
  CHECK(code == 1);
  check_no_backtrace(log);
  const fs::path run = fs::path(copy) / kRun;
  const auto s = summary_of(run);
  CHECK(s.at("status") == "failed");
  CHECK_THAT(s.at("message").get<std::string>(), Contains("No space left on device"));
  CHECK(temporaries(copy).empty());
  std::string out;
  CHECK(test::run_cli(train_args(copy, {}, {"--resume"}), &out) == 0);
  INFO(out);
  CHECK(curve_of(run) == ref.curve);
  CHECK(eval_of(run) == ref.eval);
}

// ---- 4. signals from the first instant -----------------------------------------------------

TEST_CASE(
    "SIGTERM at any moment of startup exits 3, never 143; before the first write, nothing "
    "is written",
    "[runs][cli][signal]") {
  // -1: pending before the exec, so it arrives the instant the handler is installed (a signal
  // timed from outside cannot promise that: the first write follows the handler by ~16 ms);
  // else sent that many ms after the exec.
  const int delay_ms = GENERATE(-1, 50, 150, 300, 500);
  CAPTURE(delay_ms);
  test::TempDir tmp;
  // A budget no machine finishes in 500 ms (the signal ends the run long before).
  const pid_t pid = test::spawn_cli(train_args(tmp / "out", {{"budget.steps", "1000000"}}),
                                    tmp / "log.txt", {.sigterm_pending = delay_ms < 0});
  if (delay_ms >= 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(pid, SIGTERM);
  }
  const int code = test::wait_child(pid);
  const std::string log = test::slurp(tmp / "log.txt");
  INFO(log);
  CHECK(code == 3);
  check_no_backtrace(log);
  const fs::path run = tmp.path() / "out" / kRun;
  if (delay_ms < 0 || !fs::exists(run / "summary.json")) {
    CHECK(test::snapshot(tmp.path() / "out").empty());  // not even the lock file or a folder
  } else {
    CHECK(summary_of(run).at("status") == "interrupted");
    CHECK(fs::exists(run / "checkpoint.pt"));
  }
}

TEST_CASE("commands that do not checkpoint keep the default SIGINT: Ctrl-C stops them",
          "[runs][cli][signal]") {
  test::TempDir tmp;
  const pid_t pid = test::spawn_cli({"bench", "--updates"}, tmp / "log.txt");  // ~4 s
  // Once it prints, it is past startup (where a SIGINT would meet the default action anyway).
  REQUIRE(test::wait_for([&] { return !test::slurp(tmp / "log.txt").empty(); }));
  ::kill(pid, SIGINT);
  CHECK(test::wait_child(pid) == 128 + SIGINT);
}

// ---- 5. sizes no machine has ---------------------------------------------------------------

TEST_CASE(
    "absurd sizes: exit 2 within seconds with the memory estimate, never a backtrace or "
    "std::bad_alloc",
    "[runs][cli][sizes]") {
  // `estimate`: the message must carry the memory estimate (values per-key limits accept);
  // otherwise a per-key limit may refuse the value first, as a config error naming the key.
  struct Case {
    std::vector<std::string> args;
    std::string names;  // what the message must name if it is not the estimate
    bool estimate;
  };
  const Case c = GENERATE(
      Case{{"--set", "network.hidden=[100000000]"}, "network.hidden", false},
      Case{{"--set", "network.hidden=[65536,65536,65536]"}, "", true},
      // 4e18 parameters: an estimate that wrapped around int64 let it through to the allocator
      Case{{"--set", "network.hidden=[2000000000,2000000000]"}, "network.hidden", false},
      Case{{"--set", "dqn.replay_capacity=2000000000"}, "", true},
      Case{{"--seeds", "0-99999"}, "", true}, Case{{"--seeds", "0-100000"}, "--seeds", false});
  CAPTURE(c.args);
  test::TempDir tmp;
  std::vector<std::string> args = {"train", "--config", kConfig, "--out", tmp / "out", "--quiet"};
  args.insert(args.end(), c.args.begin(), c.args.end());
  const auto start = std::chrono::steady_clock::now();
  std::string out;
  // An 8 GiB address-space limit: a binary that tries to allocate fails fast instead of
  // swapping the machine.
  const int code = test::run_cli(args, &out, {.address_space = 8LL << 30});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO(out);
  CAPTURE(seconds);
  CHECK(code == 2);
  CHECK(seconds < 20);  // measured: ~1 s; the limit leaves room for a loaded machine
  check_no_backtrace(out);
  CHECK(test::lines_of(out).size() == 1);
  if (c.estimate || !Contains("config error").match(out)) {
    CHECK_THAT(out, Contains(" about ") && Contains(" is available"));
  } else {
    CHECK_THAT(out, Contains("config error: ") && Contains(c.names));
  }
  CHECK(test::snapshot(tmp.path() / "out").empty());
}

// ---- 6. every documented option past learning_starts ----------------------------------------

TEST_CASE("dqn.loss: huber and dqn.max_grad_norm train past learning_starts from the command line",
          "[runs][cli][options]") {
  test::TempDir tmp;
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "h", {{"budget.steps", "1500"},
                                             {"dqn.learning_starts", "200"},
                                             {"dqn.loss", "huber"},
                                             {"dqn.max_grad_norm", "10"}}),
                      &out) == 0);
  INFO(out);
  const auto s = summary_of(tmp.path() / "h" / kRun);
  CHECK(s.at("status") == "completed");
  CHECK(s.at("gradient_updates") == 1301);
}

namespace {

// mean_loss and mean_q of every curve.csv row that has them.
std::vector<std::pair<double, double>> losses(const fs::path& curve) {
  std::vector<std::pair<double, double>> out;
  std::stringstream in(test::slurp(curve));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> col;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) col.push_back(cell);
    REQUIRE(col.size() == 10);
    if (col[6].empty()) continue;
    out.emplace_back(std::stod(col[6]), std::stod(col[7]));
  }
  return out;
}

}  // namespace

TEST_CASE(
    "every loss x max_grad_norm x basis x shaping trains past learning_starts with finite "
    "losses",
    "[runs][options]") {
  const LossKind loss = GENERATE(LossKind::kMse, LossKind::kHuber);
  const double max_grad_norm = GENERATE(0.0, 10.0);
  const std::string basis =
      GENERATE(as<std::string>{}, "none", "chebyshev", "fourier", "fourier_coupled");
  // Shaping needs a height: MountainCar (track height) and Acrobot (tip height).
  const ShapingKind shaping =
      GENERATE(ShapingKind::kNone, ShapingKind::kHeightBonus, ShapingKind::kPotential);
  const std::string env = shaping == ShapingKind::kNone          ? "CartPole-v1"
                          : shaping == ShapingKind::kHeightBonus ? "MountainCar-v0"
                                                                 : "Acrobot-v1";
  CAPTURE(to_string(loss), max_grad_norm, basis, to_string(shaping), env);
  test::TempDir tmp;
  RunConfig c = default_run_config(env);
  c.out_dir = tmp.path().string();
  c.run_name = "run";
  c.network.basis = basis;
  // fourier_coupled: (N+1)^D features, 3^6 = 729 on Acrobot
  c.network.degree = basis == "fourier_coupled" ? 2 : 3;
  c.network.model = basis == kNoBasis     ? "mlp"
                    : basis == kChebyshev ? "cheb3"
                    : basis == "fourier"  ? "fourier"
                                          : "fourier_coupled";
  c.network.hidden = {32};
  c.dqn.loss = loss;
  c.dqn.max_grad_norm = max_grad_norm;
  c.dqn.learning_starts = 100;
  c.dqn.replay_capacity = 1000;
  c.dqn.batch_size = 32;
  c.exploration.decay_steps = 300;
  c.reward_shaping = {.kind = shaping, .coef = shaping == ShapingKind::kNone ? 0.0 : 0.5};
  // Enough steps for two episodes ending after learning starts (Acrobot's run to its limit).
  const int64_t steps = env == "CartPole-v1" ? 500 : env == "MountainCar-v0" ? 500 : 1100;
  c.budget = {.episodes = 0, .steps = steps};
  c.evaluation = {.every_episodes = 0, .episodes = 1};
  c.checkpoint.every_episodes = 0;
  const TrainResult r = train({make_member(c)}, {.quiet = true});
  REQUIRE(r.members.size() == 1);
  INFO(r.members[0].message);
  CHECK(r.members[0].status == RunStatus::kCompleted);
  const auto s = nlohmann::json::parse(test::slurp(tmp.path() / "run/summary.json"));
  CHECK(s.at("gradient_updates") == steps - 100 + 1);
  const auto l = losses(tmp.path() / "run/curve.csv");
  CHECK(l.size() >= 1);
  for (const auto& [mean_loss, mean_q] : l) {
    CHECK(std::isfinite(mean_loss));
    CHECK(std::isfinite(mean_q));
    CHECK(mean_loss >= 0);
  }
}

TEST_CASE("the Huber loss on the TD error equals torch::huber_loss, values and gradient",
          "[runs][huber]") {
  // Dqn::train_step builds the TD targets under InferenceMode (no autograd bookkeeping for the
  // target network); torch::huber_loss saves its target for backward, which an inference
  // tensor cannot be. regression_loss() (what regress differentiates) computes Huber on the TD
  // error instead: the same function.
  const double delta = GENERATE(1.0, 0.3);
  torch::manual_seed(3);
  const int64_t k = 3, b = 64;
  const torch::Tensor q0 = torch::randn({k, b}) * 2;
  torch::Tensor y;
  {
    torch::InferenceMode guard;
    y = torch::randn({k, b}) * 2;
  }
  const torch::Tensor q = q0.clone().requires_grad_(true);
  const torch::Tensor per_member = regression_loss(q - y, {.huber = true, .huber_delta = delta});
  per_member.sum().backward();

  const torch::Tensor qr = q0.clone().requires_grad_(true);
  const torch::Tensor yr = y.clone();  // a normal tensor: what torch::huber_loss accepts
  const torch::Tensor ref =
      torch::huber_loss(qr, yr, at::Reduction::None, delta).mean(1);  // per member
  ref.sum().backward();
  CHECK(per_member.sizes() == ref.sizes());
  CHECK(torch::allclose(per_member, ref, 1e-6, 0));
  CHECK(torch::allclose(q.grad(), qr.grad(), 1e-6, 0));
  // Both branches are exercised.
  CHECK(((q0 - y).abs() > delta).any().item<bool>());
  CHECK(((q0 - y).abs() < delta).any().item<bool>());
  // MSE for reference: the mean squared TD error.
  CHECK(torch::allclose(regression_loss(q0 - y, {.huber = false, .huber_delta = delta}),
                        (q0 - y).square().mean(1)));
}

TEST_CASE("FlatAdam computes exactly what torch::optim::Adam does for a population of 3",
          "[runs][adam]") {
  set_compute_threads(1);  // the fused step is used with one LibTorch thread
  torch::manual_seed(0);
  const int64_t k = 3;
  QNetwork a(QNetworkOptions(4, 2).hidden({16, 16}).population(k));
  auto b = std::dynamic_pointer_cast<QNetworkImpl>(a->clone());
  torch::optim::Adam reference(b->parameters(),
                               torch::optim::AdamOptions(3e-3).betas({0.8, 0.99}).eps(1e-7));
  FlatParameters flat(*a, k, true);
  FlatAdam adam(flat, {.lr = 3e-3, .beta1 = 0.8, .beta2 = 0.99, .eps = 1e-7});
  for (int step = 0; step < 25; ++step) {
    const auto x = torch::randn({k, 32, 4});
    const auto y = torch::randn({k, 32, 2});
    flat.zero_grad();
    (a->forward(x) - y).square().mean({1, 2}).sum().backward();  // one loss per member
    adam.step();
    reference.zero_grad();
    (b->forward(x) - y).square().mean({1, 2}).sum().backward();
    reference.step();
  }
  if (__builtin_cpu_supports("avx512f")) CHECK(adam.fused());  // the fused pass was checked
  const auto pa = a->parameters();
  const auto pb = b->parameters();
  REQUIRE(pa.size() == pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    CHECK(pa[i].size(0) == k);
    CHECK(torch::equal(pa[i], pb[i]));
  }
}

TEST_CASE("FlatAdam: a step taken member by member equals one step of all members",
          "[runs][adam]") {
  set_compute_threads(1);
  torch::manual_seed(1);
  const int64_t k = 5;
  QNetwork a(QNetworkOptions(4, 2).hidden({16, 16}).population(k));
  auto b = std::dynamic_pointer_cast<QNetworkImpl>(a->clone());
  FlatParameters flat_a(*a, k, true), flat_b(*b, k, true);
  FlatAdam whole(flat_a, {.lr = 3e-3}), parts(flat_b, {.lr = 3e-3});
  // Members updated early, in varying order and number (none, some, all); end_step() the rest.
  const std::vector<std::vector<int64_t>> early = {{}, {0}, {4, 1}, {0, 1, 2, 3, 4}, {2, 2, 3}};
  for (int step = 0; step < 20; ++step) {
    const auto x = torch::randn({k, 32, 4});
    const auto y = torch::randn({k, 32, 2});
    flat_a.zero_grad();
    (a->forward(x) - y).square().mean({1, 2}).sum().backward();
    whole.step();
    flat_b.zero_grad();
    (b->forward(x) - y).square().mean({1, 2}).sum().backward();
    parts.begin_step();
    for (const int64_t m : early[step % early.size()]) parts.update_member(m);
    parts.end_step();
  }
  CHECK(parts.steps() == whole.steps());
  CHECK(torch::equal(flat_a.data(), flat_b.data()));
  CHECK(torch::equal(whole.exp_avg(), parts.exp_avg()));
  CHECK(torch::equal(whole.exp_avg_sq(), parts.exp_avg_sq()));
  CHECK_THROWS_AS(parts.update_member(0), std::logic_error);  // outside a step
  CHECK_THROWS_AS(parts.end_step(), std::logic_error);
  parts.begin_step();
  CHECK_THROWS_AS(parts.begin_step(), std::logic_error);  // twice
  parts.cancel_step();  // a gradient pass that threw: the next step may begin
  CHECK_NOTHROW(parts.begin_step());
  CHECK_NOTHROW(parts.end_step());
}

// ---- 7. the checkpoint's field list ----------------------------------------------------------

namespace {

void check_same_record(const StateRecord& a, const StateRecord& b,
                       const std::set<std::string>& approximate = {}) {
  REQUIRE(a.names() == b.names());
  for (const auto& [name, value] : a.values().items()) {
    CAPTURE(name);
    if (approximate.count(name) != 0) {
      CHECK(b.values().at(name).get<double>() == Approx(value.get<double>()).margin(30));
    } else {
      CHECK(b.values().at(name) == value);
    }
  }
  for (const auto& [name, t] : a.tensors()) {
    CAPTURE(name);
    const torch::Tensor& u = b.tensors().at(name);
    CHECK(t.scalar_type() == u.scalar_type());
    CHECK(t.sizes() == u.sizes());
    CHECK(torch::equal(t, u));
  }
}

RunConfig small_cartpole(const fs::path& out) {
  RunConfig c = default_run_config("CartPole-v1");
  c.out_dir = out.string();
  c.run_name = "run";
  c.network.hidden = {16};
  c.network.basis = kChebyshev;
  c.network.model = "cheb4";
  c.dqn.learning_starts = 100;
  c.dqn.replay_capacity = 500;  // wraps: the cursor is not at the end
  c.dqn.batch_size = 16;
  c.budget.steps = 2000;
  return c;
}

struct NullObserver final : StepObserver {
  int episodes = 0;
  void diverged(int64_t, const std::string&) override {}
  bool episode_ended(int64_t, const EpisodeEnd&) override {
    ++episodes;
    return true;
  }
};

StateRecord capture(Population& p, int64_t k) {
  StateRecord r;
  StateIO io = StateIO::capture(r);
  p.visit_state(k, io);
  return r;
}

void apply(Population& p, int64_t k, const StateRecord& r) {
  StateIO io = StateIO::apply(r);
  p.visit_state(k, io);
  io.finish_apply();
}

}  // namespace

TEST_CASE(
    "the algorithm's checkpoint fields: capture -> file -> apply -> capture is the "
    "identity, and the run continues bit for bit",
    "[runs][state]") {
  test::TempDir tmp;
  const RunConfig c = small_cartpole(tmp.path());
  Dqn<CartPole> a(c, {c.seed, c.seed + 7});  // a population of 2: member 1 is checked
  a.start({0, 1});
  NullObserver oa;
  for (int i = 0; i < 700; ++i) a.step(oa);  // past learning_starts, the replay wrapped
  REQUIRE(a.replay().size() == 500);
  REQUIRE(oa.episodes > 0);
  const StateRecord r1 = capture(a, 1);
  save_checkpoint(tmp.path(), r1);
  const StateRecord r2 = load_checkpoint(tmp.path() / "checkpoint.pt");
  check_same_record(r1, r2);

  Dqn<CartPole> b(c, {c.seed, c.seed + 7});
  apply(b, 0, capture(a, 0));
  apply(b, 1, r2);
  check_same_record(r1, capture(b, 1));

  NullObserver ob;
  for (int i = 0; i < 300; ++i) {
    a.step(oa);
    b.step(ob);
  }
  check_same_record(capture(a, 0), capture(b, 0));
  check_same_record(capture(a, 1), capture(b, 1));
}

TEST_CASE(
    "save_checkpoint: checkpoint.pt exists at every moment of a save, checkpoint.prev.pt is "
    "the one before, and no temporaries are left",
    "[runs][state]") {
  // A reader (a sweep's status check, a test, a person) polling checkpoint.pt must never find
  // a run that has checkpointed without one; the rotation used to move checkpoint.pt away
  // before renaming the new one in (found by tests/slurm_test.sh polling a running task).
  test::TempDir tmp;
  const fs::path cur = tmp.path() / "checkpoint.pt";
  auto record = [](int i) {
    StateRecord r;
    r.values()["i"] = i;
    r.tensors()["w"] = torch::full({256}, static_cast<float>(i));
    return r;
  };
  save_checkpoint(tmp.path(), record(0));
  std::atomic<bool> stop{false};
  std::atomic<int64_t> polls{0};
  std::atomic<int64_t> missing{0};
  std::thread reader([&] {
    while (!stop.load()) {
      if (!fs::exists(cur)) ++missing;
      ++polls;
    }
  });
  for (int i = 1; i <= 200; ++i) {
    save_checkpoint(tmp.path(), record(i));
    if (i % 50 == 0) {
      CHECK(load_checkpoint(cur).values().at("i") == i);
      CHECK(load_checkpoint(tmp.path() / "checkpoint.prev.pt").values().at("i") == i - 1);
    }
  }
  stop = true;
  reader.join();
  INFO(polls.load() << " polls");
  CHECK(polls.load() > 1000);
  CHECK(missing.load() == 0);
  CHECK(temporaries(tmp.path()).empty());

  // Both names one file (a crash between linking and renaming): the next save still rotates
  // and leaves no temporary behind.
  fs::remove(tmp.path() / "checkpoint.prev.pt");
  fs::create_hard_link(cur, tmp.path() / "checkpoint.prev.pt");
  save_checkpoint(tmp.path(), record(201));
  CHECK(load_checkpoint(cur).values().at("i") == 201);
  CHECK(load_checkpoint(tmp.path() / "checkpoint.prev.pt").values().at("i") == 200);
  CHECK(temporaries(tmp.path()).empty());
}

TEST_CASE("a checkpoint with a field missing, or one this run does not have, is refused by name",
          "[runs][state]") {
  test::TempDir tmp;
  const RunConfig c = small_cartpole(tmp.path());
  Dqn<CartPole> a(c, {c.seed});
  a.start({0});
  NullObserver o;
  for (int i = 0; i < 150; ++i) a.step(o);
  const StateRecord full = capture(a, 0);
  REQUIRE(full.names().size() > 25);
  for (const std::string& name : full.names()) {
    CAPTURE(name);
    StateRecord r = full;
    if (r.values().contains(name)) {
      r.values().erase(name);
    } else {
      r.tensors().erase(name);
    }
    Dqn<CartPole> b(c, {c.seed});
    CHECK_THROWS_WITH(apply(b, 0, r), Contains("'" + name + "'") && Contains("missing"));
  }
  StateRecord extra = full;
  extra.values()["replay.priorities"] = 1;
  extra.tensors()["policy.momentum"] = torch::zeros({3});
  Dqn<CartPole> b(c, {c.seed});
  CHECK_THROWS_WITH(apply(b, 0, extra),
                    Contains("policy.momentum") && Contains("replay.priorities"));
}

TEST_CASE(
    "a run's whole checkpoint (algorithm and run management) round-trips through "
    "PopulationRun, and a missing field is refused by name",
    "[runs][state]") {
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "s");
  const StateRecord saved = load_checkpoint(run / "checkpoint.pt");
  const RunConfig config = load_run_config((run / "config.yaml").string());
  const MemberSpec spec = make_member(config);
  const auto population_run = [&](const StateRecord& record) {
    std::vector<PreparedMember> members;
    members.push_back(PreparedMember{.spec = spec, .dir = run, .resume = record});
    return PopulationRun(std::move(members),
                         std::make_unique<Dqn<CartPole>>(config, std::vector{config.seed}),
                         TrainOptions{.quiet = true});
  };
  PopulationRun restored = population_run(saved);
  // history.wall_s is the training time so far: captured again a moment later.
  check_same_record(saved, restored.capture(0), {"history.wall_s"});
  for (const std::string& name : saved.names()) {
    CAPTURE(name);
    StateRecord r = saved;
    if (r.values().contains(name)) {
      r.values().erase(name);
    } else {
      r.tensors().erase(name);
    }
    CHECK_THROWS_WITH(population_run(r), Contains("'" + name + "'") && Contains(run.string()));
  }
}

// ---- phase 1 leaves nothing behind -----------------------------------------------------------

TEST_CASE("an --out that cannot be created: exit 2 (nothing was written), one line",
          "[runs][cli][phase]") {
  test::TempDir tmp;
  std::ofstream(tmp / "file") << "x";
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "file/sub"), &out) == 2);
  INFO(out);
  CHECK_THAT(out, Contains(tmp / "file/sub"));
  CHECK(test::lines_of(out).size() == 1);
}

TEST_CASE(
    "a population refused in phase 1 removes the folders and lock files it made, and "
    "touches nothing else",
    "[runs][cli][phase]") {
  test::TempDir tmp;
  const fs::path taken = tmp.path() / "out/cartpole/mlp/seed2";
  fs::create_directories(taken);
  std::ofstream(taken / "curve.csv") << "episode\n";  // a run started by someone else
  const auto before = test::snapshot(tmp.path() / "out");
  std::string out;
  CHECK(test::run_cli(train_args(tmp / "out", {}, {"--seeds", "0-3"}), &out) == 2);
  INFO(out);
  CHECK_THAT(out, Contains(taken.string()) && Contains("already holds a run"));
  CHECK(test::snapshot(tmp.path() / "out") == before);  // seed0, seed1: no folder, no .lock
  CHECK_FALSE(fs::exists(taken / ".lock"));
}

// ---- run folders under attack (an adversarial pass's cases)
// -----------------------------------------------------

TEST_CASE(
    "--overwrite empties only a run folder: run_name '.' is refused, and a folder with "
    "files chdqn did not write is left alone",
    "[runs][cli][attack]") {
  test::TempDir tmp;
  const fs::path out = tmp.path() / "out";
  fs::create_directories(out / "other_run");
  std::ofstream(out / "other_run/curve.csv") << "episode\n1\n";
  std::ofstream(out / "notes.txt") << "mine";
  const auto before = test::snapshot(out);
  std::string log;
  for (const std::string name : {".", "./", "a/..", "\"{env}/.\"", "x//y"}) {
    CAPTURE(name);
    CHECK(test::run_cli(train_args(out.string(), {{"run_name", name}}, {"--overwrite"}), &log) ==
          2);
    CHECK_THAT(log, Contains("run_name: must be a folder under out_dir"));
    CHECK(test::snapshot(out) == before);
  }
  // A run folder that holds something else too: --overwrite touches nothing, names it.
  const fs::path run = out / kRun;
  REQUIRE(test::run_cli(train_args(out.string(), {{"budget.steps", "600"}}), &log) == 0);
  std::ofstream(run / "my_analysis.csv") << "keep me";
  fs::create_directories(run / "plots");
  const auto with_run = test::snapshot(out);
  CHECK(test::run_cli(train_args(out.string(), {{"budget.steps", "600"}}, {"--overwrite"}), &log) ==
        2);
  CHECK_THAT(log, Contains(run.string()) && Contains("my_analysis.csv, plots/") &&
                      Contains("that chdqn did not write"));
  CHECK(test::snapshot(out) == with_run);
  // Without them, --overwrite starts over in it as before.
  fs::remove(run / "my_analysis.csv");
  fs::remove(run / "plots");
  CHECK(test::run_cli(train_args(out.string(), {{"budget.steps", "600"}}, {"--overwrite"}), &log) ==
        0);
  CHECK(test::slurp(out / "notes.txt") == "mine");
  CHECK(fs::exists(out / "other_run/curve.csv"));
}

TEST_CASE("a run folder's .lock that is a symbolic or hard link is refused, its target untouched",
          "[runs][cli][attack]") {
  test::TempDir tmp;
  const fs::path run = tmp.path() / "out" / kRun;
  const fs::path victim = tmp.path() / "precious.txt";
  for (const bool hard : {false, true}) {
    CAPTURE(hard);
    fs::remove_all(tmp.path() / "out");
    fs::create_directories(run);
    std::ofstream(victim) << "precious data";
    if (hard) {
      fs::create_hard_link(victim, run / ".lock");
    } else {
      fs::create_symlink(victim, run / ".lock");
    }
    std::string log;
    CHECK(test::run_cli(train_args(tmp / "out"), &log) == 2);
    CHECK_THAT(log, Contains((run / ".lock").string()) &&
                        Contains(hard ? "a hard link" : "a symbolic link"));
    CHECK(test::slurp(victim) == "precious data");
    CHECK_FALSE(fs::exists(run / "curve.csv"));
  }
  // A dangling link is refused too (O_CREAT would create its target).
  fs::remove_all(tmp.path() / "out");
  fs::create_directories(run);
  fs::create_symlink(tmp.path() / "made_by_link", run / ".lock");
  std::string log;
  CHECK(test::run_cli(train_args(tmp / "out"), &log) == 2);
  CHECK_FALSE(fs::exists(tmp.path() / "made_by_link"));
}

TEST_CASE("--resume never trains a finished run again: summary.json missing or unreadable",
          "[runs][cli][attack]") {
  test::TempDir tmp;
  const fs::path run = tmp.path() / "out" / kRun;
  const auto args = train_args(tmp / "out", {{"budget.steps", "1500"}});
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  std::string log;
  REQUIRE(test::run_cli(args, &log) == 0);
  const std::string summary = test::slurp(run / "summary.json");
  for (const std::string damage : {"missing", "torn", "list", "no model.pt either"}) {
    CAPTURE(damage);
    std::ofstream(run / "summary.json", std::ios::trunc) << summary;
    if (damage == "missing" || damage == "no model.pt either") fs::remove(run / "summary.json");
    if (damage == "torn") fs::resize_file(run / "summary.json", 40);
    if (damage == "list") std::ofstream(run / "summary.json", std::ios::trunc) << "[1, 2]\n";
    if (damage == "no model.pt either") fs::rename(run / "model.pt", tmp.path() / "model.pt");
    const auto before = test::snapshot(run);
    CHECK(test::run_cli(resume, &log) == 2);
    CHECK_THAT(log,
               Contains(run.string()) && Contains("looks finished") && Contains("--overwrite"));
    CHECK(test::snapshot(run) == before);
    if (damage == "no model.pt either") fs::rename(tmp.path() / "model.pt", run / "model.pt");
  }
  // A run killed before its first checkpoint (a few rows, no summary, no model) starts over.
  fs::remove(run / "summary.json");
  fs::remove(run / "model.pt");
  const std::string eval = test::slurp(run / "eval.csv");
  std::ofstream(run / "eval.csv", std::ios::trunc) << eval.substr(0, eval.find('\n') + 1);
  const std::string curve = test::slurp(run / "curve.csv");
  std::ofstream(run / "curve.csv", std::ios::trunc)
      << curve.substr(0, curve.find('\n', curve.find('\n', curve.find('\n') + 1) + 1) + 1);
  CHECK(test::run_cli(resume, &log) == 0);
  CHECK_THAT(log, Contains("has no checkpoint to resume from: starting it over"));
  CHECK(test::without_last_column(test::slurp(run / "curve.csv")) ==
        test::without_last_column(curve));
}

TEST_CASE(
    "--resume verifies the rows it keeps: an edited curve.csv or eval.csv is refused, "
    "not cut mid-row",
    "[runs][cli][attack]") {
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "edit");
  const std::string curve = test::slurp(run / "curve.csv");
  const std::string eval = test::slurp(run / "eval.csv");
  const auto edit = [&](const std::string& file, const std::string& text) {
    std::ofstream(run / "curve.csv", std::ios::trunc | std::ios::binary) << curve;
    std::ofstream(run / "eval.csv", std::ios::trunc | std::ios::binary) << eval;
    std::ofstream(run / file, std::ios::trunc | std::ios::binary) << text;
  };
  // Row 3's return made longer (the rest shifts: the checkpoint's byte count lands mid-row).
  const auto row3 = [&](const std::string& csv) {
    std::size_t at = 0;
    for (int i = 0; i < 3; ++i) at = csv.find('\n', at) + 1;
    return at;
  };
  const std::size_t r3 = row3(curve);
  const std::size_t ret = curve.find(',', curve.find(',', r3) + 1) + 1;
  for (const auto& [file, text, message] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"curve.csv", curve.substr(0, ret) + "1" + curve.substr(ret), "is not the end of a row"},
           {"curve.csv", curve.substr(0, ret) + "9" + curve.substr(ret + 1),
            "row 3 is not episode 3 with the return"},
           {"curve.csv", "x" + curve.substr(1), "does not begin with its header"},
           {"eval.csv", "episode," + eval, "does not begin with its header"},
       }) {
    CAPTURE(file, message);
    edit(file, text);
    const auto before = test::snapshot(run);
    std::string log;
    CHECK(test::run_cli(train_args(tmp / "edit", {}, {"--resume"}), &log) == 2);
    CHECK_THAT(log, Contains((run / file).string()) && Contains(message) &&
                        Contains("was edited or replaced since its checkpoint"));
    CHECK(test::snapshot(run) == before);
  }
  // The files as written: resumes to the uninterrupted run.
  edit("curve.csv", curve);
  std::string log;
  CHECK(test::run_cli(train_args(tmp / "edit", {}, {"--resume"}), &log) == 0);
  CHECK(curve_of(run) == reference().curve);
}

TEST_CASE("SIGHUP (a closed terminal) stops a run like SIGTERM: checkpoint, exit 3, resumable",
          "[runs][cli][attack]") {
  test::TempDir tmp;
  const fs::path run = interrupted_run(tmp, "hup", {}, SIGHUP);
  CHECK(summary_of(run).at("status") == "interrupted");
  std::string log;
  CHECK(test::run_cli(train_args(tmp / "hup", {}, {"--resume"}), &log) == 0);
  CHECK(curve_of(run) == reference().curve);
  CHECK(eval_of(run) == reference().eval);
}

TEST_CASE("a diverged run stays diverged: the rerun that skips it exits 1 too",
          "[runs][cli][attack]") {
  test::TempDir tmp;
  const auto args = train_args(
      tmp / "out",
      {{"dqn.learning_rate", "1e30"}, {"dqn.learning_starts", "100"}, {"budget.steps", "3000"}});
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  std::string log;
  REQUIRE(test::run_cli(args, &log) == 1);
  INFO(log);
  REQUIRE(summary_of(tmp.path() / "out" / kRun).at("status") == "diverged");
  CHECK(test::run_cli(resume, &log) == 1);
  CHECK_THAT(log, Contains("skipped") && Contains("already diverged"));
}
