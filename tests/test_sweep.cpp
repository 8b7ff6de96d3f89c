// Sweeps in progress (config/sweep_progress.h): plan.tsv read by column name, job and run
// statuses recomputed from run folders, and the remaining wall time on run folders with known
// paces and episode lengths (what experiments/run_sweep.sh and the Slurm backend print).
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include "config/sweep.h"
#include "config/sweep_progress.h"
#include "core/errors.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

namespace {

// A run folder whose curve.csv has `episodes` episodes of `length` steps each.
std::string run_folder(const fs::path& root, const std::string& name, int episodes, int length,
                       double seconds_per_step, const std::string& status = "") {
  const fs::path d = root / name;
  fs::create_directories(d);
  std::ofstream f(d / "curve.csv");
  f << "episode,env_steps,return,shaped_return,length,epsilon,mean_loss,mean_q,clamp_fraction,"
       "wall_s\n";
  for (int e = 1; e <= episodes; ++e) {
    const int steps = e * length;
    f << fmt::format("{},{},{},{},{},0.05,0.1,1.0,0,{:.3f}\n", e, steps, length, length, length,
                     steps * seconds_per_step);
  }
  if (!status.empty()) std::ofstream(d / "summary.json") << "{\"status\": \"" << status << "\"}\n";
  return d.string();
}

std::vector<std::string> job(const std::string& env, int64_t est_steps, int64_t budget_episodes,
                             const std::vector<std::string>& dirs, double est_seconds = 99) {
  std::string joined;
  for (const auto& d : dirs) joined += (joined.empty() ? "" : ",") + d;
  return {env + "/m", "pending",
          env,        "m",
          "0",        std::to_string(est_steps),
          "job.yaml", joined,
          "pending",  std::to_string(budget_episodes),
          "0",        std::to_string(est_seconds)};
}

PlanTable plan(std::vector<std::vector<std::string>> rows) {
  return PlanTable{.name = "t", .root = "/tmp", .header = plan_columns(), .rows = std::move(rows)};
}

}  // namespace

TEST_CASE("sweep ETA: each run's pace and its recent episode length", "[config][sweep][eta]") {
  test::TempDir tmp;
  const auto done = run_folder(tmp.path(), "a", 20, 100, 0.01, "completed");
  // 10 of 20 episodes done at 100 steps each, 0.01 s per step: 10 more episodes, 10 s.
  const auto half = run_folder(tmp.path(), "b", 10, 100, 0.01);
  const auto started = job("cartpole", 10000, 20, {done, half});
  CHECK(remaining_seconds(plan({started}), 1) == Approx(10));
  // A job not started yet: its est_seconds times the calibration of the jobs with a pace. The
  // started job will take 20 s in all (its slower run: 10 s done, 10 s left) against an
  // estimate of 99 s, so a pending job estimated at 198 s needs 40 s.
  const auto pending = job("cartpole", 4000, 20, {(tmp.path() / "never").string()}, 198);
  CHECK(remaining_seconds(plan({started, pending}), 1) == Approx(50));
  CHECK(remaining_seconds(plan({started, pending}), 2) == Approx(40));  // the longest job bounds it
}

TEST_CASE("sweep ETA: finished jobs calibrate the cost model for the jobs not started",
          "[config][sweep][eta]") {
  test::TempDir tmp;
  // Two finished jobs took 30 s and 10 s (their slowest runs) where the plan said 60 s and
  // 20 s: the machine runs at half the cost model's estimate.
  const auto a = run_folder(tmp.path(), "a", 30, 100, 0.01, "completed");
  const auto b = run_folder(tmp.path(), "b", 10, 100, 0.01, "completed");
  const auto c = run_folder(tmp.path(), "c", 5, 100, 0.01, "diverged");
  const auto finished = job("mountaincar", 3000, 0, {a, c}, 60);
  const auto small = job("cartpole", 1000, 0, {b}, 20);
  // Not started, other envs and models: their own estimates, halved - whatever env ran before.
  const auto p1 = job("acrobot", 5000, 0, {(tmp.path() / "p1").string()}, 100);
  const auto p2 = job("pendulum", 5000, 0, {(tmp.path() / "p2").string()}, 10);
  CHECK(remaining_seconds(plan({finished, small, p1, p2}), 1) == Approx(55));
  CHECK(remaining_seconds(plan({finished, small, p1, p2}), 2) == Approx(50));
  // Nothing measured yet: the plan's estimates as they are.
  CHECK(remaining_seconds(plan({p1, p2}), 1) == Approx(110));
}

TEST_CASE("sweep ETA: a long curve is read from its end", "[config][sweep][eta]") {
  test::TempDir tmp;
  // 2,000 episodes (~120 KB, many of the reader's blocks) of 100 steps at 0.01 s per step,
  // budget 3,000 episodes: 1,000 more of 100 steps, 1,000 s - only from its very last row.
  const auto run = run_folder(tmp.path(), "long", 2000, 100, 0.01);
  CHECK(remaining_seconds(plan({job("cartpole", 300000, 3000, {run})}), 1) == Approx(1000));
  const auto done = run_folder(tmp.path(), "done", 2000, 100, 0.01, "completed");
  const auto pending = job("cartpole", 1000, 0, {(tmp.path() / "never").string()}, 40);
  // The finished job took 2,000 s (its last row's wall_s) for an estimate of 1,000 s: x2.
  CHECK(remaining_seconds(plan({job("cartpole", 200000, 0, {done}, 1000), pending}), 1) ==
        Approx(80));
}

TEST_CASE("sweep ETA: the plan's estimate until a run has a pace, 0 when all are done",
          "[config][sweep][eta]") {
  test::TempDir tmp;
  CHECK(remaining_seconds(plan({job("acrobot", 1000, 0, {(tmp.path() / "x").string()}, 42)}), 2) ==
        Approx(42));
  const auto done = run_folder(tmp.path(), "d", 5, 10, 0.01, "completed");
  CHECK(remaining_seconds(plan({job("acrobot", 1000, 0, {done})}), 2) == 0);
  const auto diverged = run_folder(tmp.path(), "v", 5, 10, 0.01, "diverged");
  CHECK(remaining_seconds(plan({job("acrobot", 1000, 0, {done, diverged})}), 2) == 0);
  // A step budget: the remaining steps at the run's pace (500 of 1,000 steps, 0.02 s each).
  const auto running = run_folder(tmp.path(), "r", 5, 100, 0.02);
  CHECK(remaining_seconds(plan({job("acrobot", 1000, 0, {done, running})}), 2) == Approx(10));
  // An interrupted or failed run is not done: it still counts.
  const auto stopped = run_folder(tmp.path(), "s", 5, 100, 0.02, "interrupted");
  CHECK(remaining_seconds(plan({job("acrobot", 1000, 0, {stopped})}), 1) == Approx(10));
}

TEST_CASE("sweep ETA: follows episodes that grow as the policy learns", "[config][sweep][eta]") {
  const int length = GENERATE(50, 400);
  test::TempDir tmp;
  const auto d = run_folder(tmp.path(), "grow", 10, 10, 0.01);  // 10 short episodes: 100 steps
  {
    std::ofstream f(fs::path(d) / "curve.csv", std::ios::app);  // then 20 of `length`
    int steps = 100;
    for (int e = 11; e <= 30; ++e) {
      steps += length;
      f << fmt::format("{},{},{},{},{},0.05,0.1,1.0,0,{:.3f}\n", e, steps, length, length, length,
                       steps * 0.01);
    }
  }
  // 70 episodes left at `length` steps, 0.01 s per step, capped at est_steps = 100,000.
  CHECK(remaining_seconds(plan({job("cartpole", 100000, 100, {d})}), 1) ==
        Approx(70 * length * 0.01).epsilon(0.01));
}

TEST_CASE("plan.tsv: columns by name, statuses recomputed from the run folders",
          "[config][sweep]") {
  test::TempDir tmp;
  const auto done = run_folder(tmp.path(), "a", 3, 10, 0.01, "completed");
  const auto failed = run_folder(tmp.path(), "b", 3, 10, 0.01, "failed");
  const std::string never = (tmp.path() / "c").string();
  PlanTable p = plan({job("cartpole", 100, 0, {done, failed}), job("cartpole", 100, 0, {never}),
                      job("cartpole", 100, 0, {done})});
  refresh_statuses(p);
  CHECK(p.at(0, "status") == "partial");
  CHECK(p.at(0, "run_statuses") == "completed,failed");
  CHECK(p.at(1, "status") == "pending");
  CHECK(p.at(2, "status") == "done");
  const std::string file = tmp / "plan.tsv";
  std::ofstream(file) << format_plan(p);
  const PlanTable back = read_plan(file);
  CHECK(back.rows == p.rows);
  CHECK(back.root == "/tmp");
  CHECK_THROWS_AS(back.column("no_such_column"), ConfigError);
  // A sweep file given where the plan is wanted: said so, not "no column 'env'".
  const std::string sweep_file = tmp / "sweep.yaml";
  std::ofstream(sweep_file) << "name: v2_tune\nenvs:\n  cartpole: x.yaml\n";
  CHECK_THROWS_WITH(read_plan(sweep_file), Catch::Contains("not a plan.tsv"));
}

TEST_CASE("--seeds: a count or a list, nothing else", "[config][sweep]") {
  CHECK(parse_seeds("3", "--seeds", true) == std::vector<uint64_t>{0, 1, 2});
  CHECK(parse_seeds("0-2,7", "--seeds", true) == std::vector<uint64_t>{0, 1, 2, 7});
  CHECK(parse_seeds("5", "--seeds", false) == std::vector<uint64_t>{5});
  for (const char* bad : {"0", "-3", "", "a", "3-1", "1,1", "0-100000", "1,,2"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(parse_seeds(bad, "--seeds", true), ConfigError);
  }
  CHECK(abbreviate_seeds({0, 1, 2, 3, 7, 9, 10, 12, 13, 14}) == "0-3,7,9,10,12-14");
  std::vector<uint64_t> many(1000);
  for (uint64_t i = 0; i < 1000; ++i) many[i] = i;
  CHECK(abbreviate_seeds(many) == "0-999");
}

TEST_CASE("sweeps: env_grid adds an env's own grid axes; cell_overrides set one cell's keys",
          "[config][sweep]") {
  test::TempDir dir;
  const std::string configs = std::string(CHDQN_SOURCE_DIR) + "/experiments/configs/";
  const std::string cells = dir / "tuned.yaml";
  std::ofstream(cells) << "cartpole/cheb4: {dqn.learning_rate: 0.002, exploration.decay_steps: "
                          "7000}\nmountaincar/mlp: {dqn.learning_rate: 0.003}\n";
  const auto write_sweep = [&](const std::string& grid) {
    const std::string path = dir / "s.yaml";
    std::ofstream(path) << "name: s\n"
                        << "envs: {cartpole: " << configs
                        << "cartpole.yaml, mountaincar: " << configs << "mountaincar.yaml}\n"
                        << "models: {mlp: {}, cheb4: {network.basis: chebyshev}}\n"
                        << "seeds: [100, 101]\n"
                        << "cell_overrides: " << cells << "\n"
                        << grid;
    return path;
  };
  const SweepOptions opt{.out = dir / "results"};
  std::map<std::string, const SweepJob*> by_id;
  const SweepPlan tuned = expand_sweep(write_sweep(""), opt);
  for (const auto& job : tuned.jobs) by_id[job.id] = &job;
  REQUIRE(by_id.size() == 4);
  const auto& cheb = by_id.at("cartpole/cheb4")->runs.at(1).config;
  CHECK(cheb.dqn.learning_rate == 0.002);
  CHECK(cheb.exploration.decay_steps == 7000);
  CHECK(cheb.seed == 101);
  CHECK(by_id.at("mountaincar/mlp")->runs.at(0).config.dqn.learning_rate == 0.003);
  const double default_lr = by_id.at("cartpole/mlp")->runs.at(0).config.dqn.learning_rate;
  CHECK(default_lr != 0.002);  // the other cells keep their configs' values

  // A grid point is applied after the cell's overrides; env_grid axes only in their env.
  const SweepPlan grid = expand_sweep(
      write_sweep("grid: {dqn.learning_rate: [1.0e-3, 5.0e-4]}\n"
                  "env_grid:\n  mountaincar: {exploration.decay_steps: [25000, 50000]}\n"),
      opt);
  by_id.clear();
  for (const auto& job : grid.jobs) by_id[job.id] = &job;
  CHECK(by_id.size() == 2 * 2 + 2 * 2 * 2);
  const SweepJob& point =
      *by_id.at("mountaincar/mlp/dqn.learning_rate=5.0e-4,exploration.decay_steps=25000");
  CHECK(point.runs.at(0).config.dqn.learning_rate == 5.0e-4);
  CHECK(point.runs.at(0).config.exploration.decay_steps == 25000);
  CHECK(point.runs.at(0).run_dir ==
        (dir.path() / "results/s/mountaincar/mlp/dqn.learning_rate=5.0e-4,"
                      "exploration.decay_steps=25000/seed100")
            .string());
  CHECK(by_id.count("cartpole/cheb4/dqn.learning_rate=1.0e-3") == 1);
  CHECK(by_id.at("cartpole/cheb4/dqn.learning_rate=1.0e-3")
            ->runs.at(0)
            .config.exploration.decay_steps == 7000);

  // A cell_overrides file that names a cell the sweep does not have, or a bad key, is refused.
  std::ofstream(cells) << "cartpole/cheb4: {dqn.learning_rat: 0.002}\n";
  CHECK_THROWS_WITH(expand_sweep(write_sweep(""), opt), Catch::Contains("dqn.learning_rat"));
  // A file may serve several sweeps (cells of other envs are fine there); inline, a cell the
  // sweep does not have is refused at its line; a key that is not env/model, anywhere.
  std::ofstream(cells) << "cartpole/cheb4: {dqn.learning_rate: 0.002}\nacrobot/mlp: {}\n";
  CHECK(expand_sweep(write_sweep(""), opt).jobs.size() == 4);
  std::ofstream(cells) << "cartpole: {dqn.learning_rate: 0.002}\n";
  CHECK_THROWS_WITH(expand_sweep(write_sweep(""), opt),
                    Catch::Contains(cells + ":1: cell_overrides: 'cartpole' is not env/model"));
  const std::string inline_sweep = dir / "i.yaml";
  std::ofstream(inline_sweep) << "name: i\nenvs: {cartpole: " << configs << "cartpole.yaml}\n"
                              << "models: {mlp: {}}\n"
                              << "cell_overrides:\n  cartpole/mlp: {dqn.learning_rate: 0.002}\n"
                              << "  acrobot/mlp: {dqn.learning_rate: 0.002}\n";
  CHECK_THROWS_WITH(expand_sweep(inline_sweep, opt),
                    Catch::Contains(inline_sweep + ":6: cell_overrides: 'acrobot/mlp' is not"));
}

TEST_CASE("plan.tsv: run folders of a two-key grid point (a comma in the name) are one folder each",
          "[config][sweep]") {
  CHECK(split_run_dirs("r/mc/mlp/lr=1,decay=2/seed100,r/mc/mlp/lr=1,decay=2/seed101") ==
        std::vector<std::string>{"r/mc/mlp/lr=1,decay=2/seed100", "r/mc/mlp/lr=1,decay=2/seed101"});
  CHECK(split_run_dirs("a/seed0,b/seed1") == std::vector<std::string>{"a/seed0", "b/seed1"});
  CHECK(split_run_dirs("").empty());
  test::TempDir tmp;
  const auto done = run_folder(tmp.path(), "mc/mlp/lr=1,decay=2/seed100", 3, 10, 0.01, "completed");
  const auto half = run_folder(tmp.path(), "mc/mlp/lr=1,decay=2/seed101", 3, 10, 0.01);
  PlanTable p = plan({job("mountaincar", 100, 0, {done, half})});
  refresh_statuses(p);
  CHECK(p.at(0, "run_statuses") == "completed,partial");
  CHECK(p.at(0, "status") == "partial");
  CHECK(remaining_seconds(p, 1) > 0);
}
