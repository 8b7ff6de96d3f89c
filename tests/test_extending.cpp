// docs/extending.md's worked examples, as the guide shows them (tests/extending/: the guide's
// code blocks are these files, checked by scripts/tests/test_docs.py): a new basis, `monomial`,
// registered the way a program outside the built-in list registers one, then
//   - every test of tests/test_bases.cpp, which this binary also compiles: the shared tests a
//     registered basis gets without a line of its own;
//   - a run config that names it (`network.basis: monomial`) loads, labels it mono4 and trains;
// and a new environment, LineWalk-v0, that satisfies the Environment concept and trains.
#define CATCH_CONFIG_RUNNER
#include <filesystem>

#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "config/yaml_config.h"
#include "dqn/dqn_state.h"
#include "dqn/run.h"
#include "dqn/train.h"
#include "extending/line_walk.h"
#include "extending/monomial.h"
#include "nets/basis.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  // Before anything reads the registry (the config schema and the labels are made from it).
  if (!register_basis(monomial_basis())) return 1;
  return Catch::Session().run(argc, argv);
}

TEST_CASE("the guide's basis: registered, named in a config, labelled, trained", "[extending]") {
  const BasisSpec* b = find_basis("monomial");
  REQUIRE(b != nullptr);
  test::TempDir tmp;
  const RunConfig c = parse_run_config(
      "config_version: 2\nenv: CartPole-v1\nnetwork: {basis: monomial, degree: 4}\n"
      "budget: {steps: 600}\ndqn: {learning_starts: 100}\nevaluation: {episodes: 1}\n"
      "checkpoint: {every_episodes: 0}\nrun_name: mono\nout_dir: " +
          tmp.path().string() + "\n",
      "monomial.yaml");
  CHECK(c.network.model == "mono4");
  const TrainResult r = train({make_member(c)}, TrainOptions{.quiet = true});
  REQUIRE(r.members.size() == 1);
  CHECK(r.members[0].status == RunStatus::kCompleted);
  CHECK(fs::exists(tmp.path() / "mono" / "model.pt"));
}

TEST_CASE("the guide's environment: the Environment concept, and a run of it", "[extending]") {
  static_assert(Environment<LineWalk>);
  LineWalk a, b;
  Rng ra(3, Stream::kEnvReset), rb(3, Stream::kEnvReset);
  CHECK(a.reset(ra) == b.reset(rb));  // the same seed, the same start
  int steps = 0;
  for (bool over = false; !over; ++steps) {
    const auto r = a.step(1);
    over = r.terminated || r.truncated;
  }
  CHECK(steps == 11);  // from within 0.5 of 0, +0.5 a step, past 5 at the 11th
  CHECK_THROWS_AS(a.step(1), std::logic_error);

  test::TempDir tmp;
  RunConfig c;
  c.env = LineWalk::kSpec.id;
  c.out_dir = tmp.path().string();
  c.run_name = "walk";
  c.network.basis = "monomial";
  c.network.degree = 3;
  c.network.hidden = {16};
  c.normalizer = {{LineWalk::kNormalizerLow.begin(), LineWalk::kNormalizerLow.end()},
                  {LineWalk::kNormalizerHigh.begin(), LineWalk::kNormalizerHigh.end()}};
  c.dqn.learning_starts = 100;
  c.budget.steps = 600;
  c.evaluation.episodes = 1;
  c.checkpoint.every_episodes = 0;
  std::vector<PreparedMember> members;
  members.push_back(PreparedMember{.spec = make_member(c), .dir = tmp.path() / "walk"});
  PopulationRun run(std::move(members), std::make_unique<Dqn<LineWalk>>(c, std::vector{c.seed}),
                    TrainOptions{.quiet = true});
  const TrainResult r = run.run();
  REQUIRE(r.members.size() == 1);
  CHECK(r.members[0].status == RunStatus::kCompleted);
  CHECK(r.members[0].env_steps == 600);
}
