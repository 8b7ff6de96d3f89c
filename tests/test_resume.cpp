// Checkpoint and resume with real signals: a run stopped by SIGTERM (how Slurm preempts) or
// killed by SIGKILL after a checkpoint, then resumed, produces exactly the rows and the final
// weights of a run that was never interrupted; corrupt or mismatched checkpoints are refused
// without touching the run folder. (tests/test_runs.cpp: locks, checkpoint fallbacks, budgets,
// write failures, early signals.)
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "test_util.h"

namespace fs = std::filesystem;
using namespace chdqn;

namespace {

const std::string kConfig = fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/cartpole.yaml";

std::vector<std::string> train_args(const std::string& out,
                                    const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {"train", "--config",
                                kConfig, "--out",
                                out,     "--quiet",
                                "--set", "budget.episodes=0",
                                "--set", "budget.steps=12000",
                                "--set", "checkpoint.every_episodes=10",
                                "--set", "evaluation.every_episodes=25",
                                "--set", "evaluation.episodes=2",
                                "--set", "network.model=cheb4",
                                "--set", "network.basis=chebyshev"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

const fs::path kRun = "cartpole/cheb4/seed0";

// The uninterrupted reference run.
std::string reference_curve(const test::TempDir& dir) {
  REQUIRE(test::run_cli(join(train_args(dir / "ref"))) == 0);
  return test::without_last_column(test::slurp(dir.path() / "ref" / kRun / "curve.csv"));
}

}  // namespace

TEST_CASE("SIGTERM checkpoints and exits 3; --resume finishes with the same curve", "[resume]") {
  test::TempDir tmp;
  const std::string ref = reference_curve(tmp);
  const fs::path run = tmp.path() / "int" / kRun;
  const pid_t pid = test::spawn_cli(train_args(tmp / "int"), tmp / "log1.txt");
  REQUIRE(test::wait_for([&] { return fs::exists(run / "checkpoint.pt"); }));
  REQUIRE(test::wait_for([&] { return test::count_lines(run / "curve.csv") > 25; }));
  ::kill(pid, SIGTERM);
  CHECK(test::wait_child(pid) == 3);
  CHECK_THAT(test::slurp(run / "summary.json"), Catch::Contains("\"status\": \"interrupted\""));
  REQUIRE(test::count_lines(run / "curve.csv") <
          test::count_lines(tmp.path() / "ref" / kRun / "curve.csv"));
  std::string out;
  CHECK(test::run_cli(join(train_args(tmp / "int", {"--resume"})), &out) == 0);
  CHECK(test::without_last_column(test::slurp(run / "curve.csv")) == ref);
  CHECK_THAT(test::slurp(run / "summary.json"), Catch::Contains("\"status\": \"completed\""));
  CHECK_FALSE(fs::exists(run / "checkpoint.pt"));
  // The final weights are the uninterrupted run's bit for bit (model.pt is written
  // deterministically): the policy, the target and Adam's moments and step count all resumed.
  CHECK(test::slurp(run / "model.pt") == test::slurp(tmp.path() / "ref" / kRun / "model.pt"));
}

TEST_CASE("SIGKILL after a checkpoint: --resume cuts the extra rows and gives the same curve",
          "[resume]") {
  test::TempDir tmp;
  const std::string ref = reference_curve(tmp);
  const fs::path run = tmp.path() / "kill" / kRun;
  const pid_t pid = test::spawn_cli(train_args(tmp / "kill"), tmp / "log1.txt");
  REQUIRE(test::wait_for([&] { return fs::exists(run / "checkpoint.prev.pt"); }));
  // Killed a few episodes past a checkpoint (header + 10k + 3..8 lines), so curve.csv has rows
  // the checkpoint does not: the child is paused (SIGSTOP) while its file is looked at, so the
  // look and the kill see the same moment however fast it runs.
  REQUIRE(test::wait_for([&] {
    test::pause_child(pid);
    const int past = (test::count_lines(run / "curve.csv") - 1) % 10;
    if (past >= 2 && past <= 7) return true;
    ::kill(pid, SIGCONT);
    return false;
  }));
  ::kill(pid, SIGKILL);
  CHECK(test::wait_child(pid) == 128 + SIGKILL);
  CHECK_FALSE(fs::exists(run / "summary.json"));
  std::string out;
  CHECK(test::run_cli(join(train_args(tmp / "kill", {"--resume"})), &out) == 0);
  CHECK(test::without_last_column(test::slurp(run / "curve.csv")) == ref);
  CHECK(test::without_last_column(test::slurp(run / "eval.csv")) ==
        test::without_last_column(test::slurp(tmp.path() / "ref" / kRun / "eval.csv")));
  CHECK(test::slurp(run / "model.pt") == test::slurp(tmp.path() / "ref" / kRun / "model.pt"));
}

TEST_CASE("a corrupt or mismatched checkpoint is refused and nothing is overwritten", "[resume]") {
  test::TempDir tmp;
  const fs::path run = tmp.path() / "c" / kRun;
  const pid_t pid = test::spawn_cli(train_args(tmp / "c"), tmp / "log.txt");
  REQUIRE(test::wait_for([&] { return fs::exists(run / "checkpoint.pt"); }));
  ::kill(pid, SIGTERM);
  REQUIRE(test::wait_child(pid) == 3);
  const std::string curve = test::slurp(run / "curve.csv");
  const std::string ckpt = test::slurp(run / "checkpoint.pt");
  std::string out;

  SECTION("another config") {
    CHECK(test::run_cli(
              join(train_args(tmp / "c", {"--resume", "--set", "dqn.learning_rate=0.01"})), &out) ==
          2);
    CHECK_THAT(out, Catch::Contains("different config"));
    CHECK_THAT(out, Catch::Contains(run.string()));
  }
  SECTION("a corrupt file") {
    std::ofstream(run / "checkpoint.pt", std::ios::binary) << "not a checkpoint";
    if (fs::exists(run / "checkpoint.prev.pt")) fs::remove(run / "checkpoint.prev.pt");
    CHECK(test::run_cli(join(train_args(tmp / "c", {"--resume"})), &out) == 2);
    CHECK_THAT(out, Catch::Contains((run / "checkpoint.pt").string() + ": corrupt checkpoint"));
    CHECK(test::slurp(run / "checkpoint.pt") == "not a checkpoint");
  }
  CHECK(test::slurp(run / "curve.csv") == curve);
}
