// The YAML edge: every file in tests/data/bad_configs/ must fail with exit 2 and the message its
// first line names, writing nothing; good configs round-trip through the resolved YAML; --set
// overrides and defaults behave as documented.
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "config/sweep.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

TEST_CASE("every bad config fails with a clear message and writes nothing", "[config][cli]") {
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(test::kData + "/bad_configs")) {
    const std::string text = test::slurp(entry.path());
    REQUIRE(text.rfind("# expect: ", 0) == 0);
    const std::string expect = text.substr(10, text.find('\n') - 10);
    CAPTURE(entry.path().filename().string(), expect);
    test::TempDir out;
    std::string output;
    const int code = test::run_cli(
        "train --config " + entry.path().string() + " --out " + (out / "runs") + " --quiet",
        &output);
    CHECK(code == 2);
    CHECK_THAT(output, Catch::Contains(entry.path().string()));
    CHECK_THAT(output, Catch::Contains(expect));
    CHECK_FALSE(fs::exists(out / "runs"));
    ++checked;
  }
  CHECK(checked >= 20);
}

TEST_CASE("a missing config file and a bad --set are errors too", "[config][cli]") {
  test::TempDir out;
  std::string output;
  CHECK(test::run_cli("train --config /nonexistent.yaml --out " + (out / "r"), &output) == 2);
  CHECK_THAT(output, Catch::Contains("/nonexistent.yaml: no such file"));
  const std::string good = fs::path(CHDQN_SOURCE_DIR) / "experiments/configs/cartpole.yaml";
  CHECK(test::run_cli("train --config " + good + " --set dqn.gamma=2 --out " + (out / "r"),
                      &output) == 2);
  CHECK_THAT(output,
             Catch::Contains("dqn.gamma: must be in (0, 1] (got 2) (set by --set dqn.gamma=...)"));
  CHECK(test::run_cli("train --config " + good + " --set dqn.gama=0.9 --out " + (out / "r"),
                      &output) == 2);
  CHECK_THAT(output, Catch::Contains("dqn.gama: unknown key"));
  CHECK(test::run_cli("train --config " + good + " --set nokey --out " + (out / "r"), &output) ==
        2);
  CHECK_THAT(output, Catch::Contains("expected key.path=value"));
  CHECK(test::run_cli("train --config " + good + " --seeds 1,x --out " + (out / "r"), &output) ==
        2);
  CHECK_THAT(output, Catch::Contains("--seeds"));
  CHECK_FALSE(fs::exists(out / "r"));
}

TEST_CASE("the shipped configs load, and resolve to YAML that loads to the same config",
          "[config]") {
  for (const char* name : {"cartpole", "mountaincar", "acrobot"}) {
    CAPTURE(name);
    const std::string path =
        fs::path(CHDQN_SOURCE_DIR) / "experiments/configs" / (std::string(name) + ".yaml");
    const RunConfig c = load_run_config(path);
    const RunConfig again = parse_run_config(to_yaml(c), "resolved");
    CHECK(again == c);
    CHECK(fingerprint(again) == fingerprint(c));
    CHECK(c.dqn.gamma == 0.99);
    CHECK(c.dqn.replay_capacity == 50000);
    CHECK(c.dqn.batch_size == 64);
    CHECK(c.dqn.target_update_every == 500);
  }
}

TEST_CASE("defaults, overrides and the fingerprint", "[config]") {
  const RunConfig c = parse_run_config("env: Acrobot-v1\nbudget: {steps: 1e5}\n", "inline",
                                       {"network.basis=chebyshev", "network.degree=8", "seed=3"});
  CHECK(c.budget.steps == 100000);
  CHECK(c.network.basis == Basis::kChebyshev);
  CHECK(c.network.degree == 8);
  CHECK(c.seed == 3);
  CHECK(c.network.hidden == std::vector<int>{128, 128});  // the paper's Acrobot size
  CHECK(c.normalizer.high.size() == 6);
  CHECK(c.solve.threshold == -100.0);  // Gymnasium's reward_threshold
  CHECK(resolved_run_name(c) == "acrobot__mlp__seed3");
  RunConfig longer = c;
  longer.budget.steps = 200000;
  longer.out_dir = "elsewhere";
  CHECK(fingerprint(longer) == fingerprint(c));  // budget and paths may change on resume
  RunConfig other = c;
  other.dqn.learning_rate *= 2;
  CHECK(fingerprint(other) != fingerprint(c));
  CHECK_THROWS_AS(parse_run_config("env: [", "inline"), ConfigError);
}

TEST_CASE("the paper's model names set the network", "[config]") {
  NetworkConfig n;
  set_paper_model(n, "cheb6");
  CHECK(n.model == "cheb6");
  CHECK(n.basis == Basis::kChebyshev);
  CHECK(n.degree == 6);
  set_paper_model(n, "mlp");
  CHECK(n.basis == Basis::kNone);
  for (const char* bad : {"cheb", "chebx", "cheb-1", "fourier4", "MLP"}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(set_paper_model(n, bad), Catch::Contains("network.model") &&
                                                   Catch::Contains(std::string("'") + bad + "'"));
  }
}

TEST_CASE("sweeps: skip drops env/model cells, and names a bad one", "[config][sweep]") {
  test::TempDir dir;
  const std::string configs = std::string(CHDQN_SOURCE_DIR) + "/experiments/configs/";
  const auto write_sweep = [&](const std::string& skip) {
    const std::string path = dir / "s.yaml";
    std::ofstream(path) << "name: s\n"
                        << "envs: {cartpole: " << configs
                        << "cartpole.yaml, mountaincar: " << configs << "mountaincar.yaml}\n"
                        << "models: {mlp: {}, coupled: {network.basis: fourier_coupled}}\n"
                        << "seeds: 2\n"
                        << skip;
    return path;
  };
  const SweepOptions opt{.out = dir / "results"};
  const SweepPlan all = expand_sweep(write_sweep(""), opt);
  CHECK(all.jobs.size() == 4);
  const SweepPlan some = expand_sweep(write_sweep("skip: [mountaincar/coupled]\n"), opt);
  std::vector<std::string> ids;
  for (const auto& job : some.jobs) ids.push_back(job.id);
  CHECK(ids == std::vector<std::string>{"cartpole/mlp", "cartpole/coupled", "mountaincar/mlp"});
  CHECK(some.jobs[1].runs.at(0).config.network.basis == Basis::kFourierCoupled);
  for (const std::string bad : {"acrobot/mlp", "cartpole/cheb4", "cartpole"}) {
    CAPTURE(bad);
    const std::string path = write_sweep("skip:\n  - " + bad + "\n");
    CHECK_THROWS_WITH(expand_sweep(path, opt), Catch::Contains(path + ":6: skip: '" + bad + "'"));
  }
}
