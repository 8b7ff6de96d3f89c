// Config semantics, paths, resource limits and output errors under attack: each case an
// adversarial pass found - a key silently ignored, a section silently reset, a typo in a
// sweep silently a no-op, two jobs on one folder, a second YAML document, an alias bomb, an
// empty or trailing-comma --seeds, 100,000 threads, stdout on a full disk - gives a clear error
// naming the problem (exit 2, nothing written) or does what the user meant. The run-folder
// cases (an --overwrite that would empty a folder of other runs, a lock file that is a link, a
// finished run without its summary, an edited curve, SIGHUP, a diverged rerun) are in
// test_runs.cpp, tagged [attack].
#include <sched.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include "config/sweep.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;
using Catch::Contains;

namespace {

const fs::path kSource = CHDQN_SOURCE_DIR;
const std::string kCartPole = (kSource / "experiments/configs/cartpole.yaml").string();
const std::string kConfigs = (kSource / "experiments/configs").string() + "/";

RunConfig with_sets(const std::vector<std::string>& sets) {
  return read_run_config(kCartPole, command_line_overrides(sets)).config;
}

std::string write(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

}  // namespace

TEST_CASE("a mapping given for a section merges into it: the section's other keys stay",
          "[config][attack]") {
  const RunConfig base = with_sets({});
  REQUIRE(base.dqn.learning_rate != DqnConfig{}.learning_rate);  // cartpole.yaml sets it
  for (const std::string set : {"dqn={gamma: 0.9}", "dqn={gamma: 0.9, batch_size: 32}"}) {
    CAPTURE(set);
    const RunConfig c = with_sets({set});
    CHECK(c.dqn.gamma == 0.9);
    CHECK(c.dqn.learning_rate == base.dqn.learning_rate);  // was reset to 1e-3
    CHECK(c.dqn.target_update_every == base.dqn.target_update_every);
    CHECK(c.network == base.network);
  }
  // Nested: a mapping for the top level's section of a section.
  const RunConfig nested = with_sets({"exploration={decay_steps: 1234}"});
  CHECK(nested.exploration.decay_steps == 1234);
  CHECK(nested.exploration.epsilon_end == base.exploration.epsilon_end);
  // An empty mapping changes nothing; null or a number for a section is refused, not a reset.
  CHECK(with_sets({"dqn={}"}) == base);
  for (const std::string set : {"dqn=null", "dqn=", "dqn=5", "dqn=[1]"}) {
    CAPTURE(set);
    CHECK_THROWS_WITH(with_sets({set}),
                      Contains("--set " + set + ": dqn: is a section, not a key") &&
                          Contains("--set dqn.<key>=value"));
  }
  // An error in a merged key is located at the --set that gave it.
  CHECK_THROWS_WITH(with_sets({"dqn={gamma: 2}"}),
                    Contains("--set dqn={gamma: 2}: dqn.gamma: must be in (0, 1]"));
  CHECK_THROWS_WITH(with_sets({"dqn={gama: 0.9}"}),
                    Contains("--set dqn={gama: 0.9}: dqn.gama: unknown key"));
  // Text with braces unquoted is a mapping and more: named, with how to quote it.
  CHECK_THROWS_WITH(with_sets({"run_name={env}/x"}),
                    Contains("the value '{env}/x' is not one YAML value; quote text"));
}

TEST_CASE("a sweep model's section mapping merges too", "[config][sweep][attack]") {
  test::TempDir dir;
  const std::string sweep = write(
      dir.path() / "s.yaml", "name: s\nenvs: {cartpole: " + kCartPole +
                                 "}\nmodels:\n  mlp: {}\n  g: {dqn: {gamma: 0.95}}\nseeds: [0]\n");
  const SweepPlan plan = expand_sweep(sweep, SweepOptions{.out = dir / "r"});
  REQUIRE(plan.jobs.size() == 2);
  const auto& g = plan.jobs[0].model == "g" ? plan.jobs[0] : plan.jobs[1];
  const auto& mlp = plan.jobs[0].model == "g" ? plan.jobs[1] : plan.jobs[0];
  CHECK(g.runs[0].config.dqn.gamma == 0.95);
  CHECK(g.runs[0].config.dqn.learning_rate == mlp.runs[0].config.dqn.learning_rate);
}

TEST_CASE("sweeps: env_overrides and env_grid for an env the sweep lacks; duplicate grid values",
          "[config][sweep][attack]") {
  test::TempDir dir;
  const SweepOptions opt{.out = dir / "r"};
  const auto sweep = [&](const std::string& body) {
    return write(dir.path() / "s.yaml", "name: s\nenvs: {cartpole: " + kCartPole +
                                            "}\nmodels: {mlp: {}}\nseeds: [0]\n" + body);
  };
  for (const auto& [body, message] : std::vector<std::pair<std::string, std::string>>{
           {"env_overrides:\n  cartpol: {dqn.gamma: 0.9}\n",
            ":6: env_overrides.cartpol: 'cartpol' is not an env of this sweep (its envs: "
            "cartpole)"},
           {"env_grid:\n  acrobot: {dqn.gamma: [0.9, 0.95]}\n",
            ":6: env_grid.acrobot: 'acrobot' is not an env of this sweep"},
           {"env_overrides: [1]\n", ":5: env_overrides: expected env: {key.path: value}"},
           {"grid: {dqn.learning_rate: [1.0e-3, 1.0e-3]}\n",
            "grid.dqn.learning_rate: the value 1.0e-3 is listed twice"},
           {"env_grid:\n  cartpole: {dqn.gamma: [0.9, 0.95, 0.9]}\n",
            "env_grid.cartpole.dqn.gamma: the value 0.9 is listed twice"},
           {"grid: {dqn.learning_rate: [1.0e-3, 0.001]}\n",
            "are the same run (one config and seed)"},
       }) {
    CAPTURE(body);
    CHECK_THROWS_WITH(expand_sweep(sweep(body), opt), Contains(message));
  }
  CHECK(expand_sweep(sweep("env_overrides:\n  cartpole: {dqn.gamma: 0.9}\n"), opt)
            .jobs.at(0)
            .runs.at(0)
            .config.dqn.gamma == 0.9);
}

TEST_CASE("sweeps: an --out or a name with a plan.tsv separator is refused",
          "[config][sweep][attack]") {
  test::TempDir dir;
  const std::string sweep = write(dir.path() / "s.yaml", "name: s\nenvs: {cartpole: " + kCartPole +
                                                             "}\nmodels: {mlp: {}}\nseeds: [0]\n");
  CHECK_THROWS_WITH(expand_sweep(sweep, SweepOptions{.out = dir / "a,b"}),
                    Contains("--out: '") && Contains("contains a comma, which plan.tsv uses"));
  CHECK_THROWS_WITH(expand_sweep(sweep, SweepOptions{.out = dir / "a\tb"}),
                    Contains("contains a tab or newline"));
}

TEST_CASE("--seeds: no empty item, no seed above int64", "[config][sweep][attack]") {
  for (const char* bad : {",", "1,2,", ",1", "1,,2"}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(parse_seeds(bad, "--seeds", false),
                      Contains("--seeds: '") && Contains("has an empty item"));
  }
  CHECK_THROWS_WITH(parse_seeds("9223372036854775808", "--seeds", false),
                    Contains("--seeds: '9223372036854775808' has the seed 9223372036854775808, "
                             "above the largest seed 9223372036854775807"));
  CHECK_THROWS_WITH(parse_seeds("99999999999999999999", "--seeds", false),
                    Contains("--seeds: ") && Contains("above the largest seed"));
  CHECK(parse_seeds("9223372036854775807", "--seeds", false) ==
        std::vector<uint64_t>{9223372036854775807ULL});
}

TEST_CASE("YAML aliases are refused at once, in a file and in a --set value", "[config][attack]") {
  // 10 levels of 9 aliases each: 9^10 = 3.5e9 nodes expanded; refused before any expansion.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    bomb +=
        fmt::format("a{}: &a{} [*a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}]\n",
                    i, i, fmt::arg("p", i - 1));
  }
  const auto start = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(
      read_run_config_text("env: CartPole-v1\nbudget: {episodes: 10}\n" + bomb, "b", {}),
      Contains("b:4: a YAML alias (*name)"));
  CHECK_THROWS_WITH(with_sets({"dqn=" + std::string("{a: &a [1, 1], b: [*a, *a]}")}),
                    Contains("--set dqn=") && Contains("a YAML alias"));
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(5));
}

TEST_CASE("the command line: empty values, trailing commas, thread counts, stdout errors",
          "[config][cli][attack]") {
  test::TempDir out;
  std::string output;
  const std::vector<std::string> base = {"train",   "--config", kCartPole,
                                         "--quiet", "--set",    "budget.episodes=2"};
  const auto train = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    return test::run_cli(args, &output);
  };
  const std::string dir = out / "runs";
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  REQUIRE(sched_getaffinity(0, sizeof(cpus), &cpus) == 0);
  const int too_many = CPU_COUNT(&cpus) + 1;
  REQUIRE(too_many <= 1024);
  for (const auto& [args, message] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--out", dir, "--seeds", ""}, "--seeds: must not be empty"},
           {{"--out", dir, "--seeds", "1,2,"}, "--seeds: '1,2,' has an empty item"},
           {{"--out", dir, "--seeds", "99999999999999999999"}, "--seeds: '99999999999999999999'"},
           {{"--out", ""}, "--out: must not be empty"},
           {{"--out", dir, "--set", "threads=100000"}, "threads: must be in [1, 1024]"},
           {{"--out", dir, "--set", fmt::format("threads={}", too_many)},
            fmt::format("threads: {} is more than the {} core", too_many, too_many - 1)},
           {{"--out", dir, "--set", "run_name=."}, "run_name: must be a folder under out_dir"},
           {{"--out", dir, "--set", "run_name=a/../b"}, "run_name: must be a folder under out_dir"},
       }) {
    CAPTURE(args);
    CHECK(train(args) == 2);
    CHECK_THAT(output, Contains(message));
    CHECK_FALSE(fs::exists(dir));
  }
  // What a command prints cannot all be written (/dev/full): exit 1, named, never 0.
  for (const std::string& cmd : std::vector<std::string>{
           "sweep plan tests/data/sweeps/tiny.yaml --out " + dir,
           "config resolve --config " + kCartPole, "params", "config keys --format md"}) {
    CAPTURE(cmd);
    const std::string err = out / "stderr.txt";
    const int status = std::system(
        ("cd " + kSource.string() + " && " + test::kBinary + " " + cmd + " > /dev/full 2> " + err)
            .c_str());
    CHECK(WEXITSTATUS(status) == 1);
    // (fmt's own message where a print fails before the last flush: "cannot write to file")
    CHECK_THAT(test::slurp(err), Contains("cannot write") && Contains("No space left on device"));
  }
  // bench: ranges in words, and an unwritable --json before the benchmarks run.
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--threads 0", "--threads: must be an integer in [1, "},
           {"--populations 0", "--populations: must be an integer in [1, 4096] (got '0')"},
           {"--e2e-steps -5", "--e2e-steps: must be an integer in [1, "},
           {"--envs --json /nonexistent/dir/b.json",
            "--json /nonexistent/dir/b.json: cannot write"},
       }) {
    CAPTURE(args);
    CHECK(test::run_cli("bench --quick " + args, &output) == 2);
    CHECK_THAT(output, Contains(message));
    CHECK_THAT(output, !Contains("1.797"));
  }
}
