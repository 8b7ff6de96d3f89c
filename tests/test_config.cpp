// The YAML edge: every file in tests/data/bad_configs/ must fail with exit 2 and the message its
// first line names, writing nothing; the key schema is the one source of the parser, the
// resolved YAML, the fingerprint and the docs table; duplicate keys, bad --set values and
// absurd sizes are refused where they are given; version-1 configs (every committed result)
// load, migrated, and rerun bit-identically; the model label follows the network.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "config/sweep.h"
#include "config/yaml_config.h"
#include "core/errors.h"
#include "core/runtime.h"
#include "dqn/config_schema.h"
#include "nets/basis.h"
#include "test_util.h"

using namespace chdqn;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = CHDQN_SOURCE_DIR;
const std::string kCartPole = (kSource / "experiments/configs/cartpole.yaml").string();

// The number of fields of an aggregate (the schema must have a key for each).
struct AnyField {
  template <class T>
  operator T() const;  // NOLINT: only used unevaluated
};
template <class T, class... A>
constexpr std::size_t field_count() {
  if constexpr (requires { T{A{}..., AnyField{}}; }) {
    return field_count<T, A..., AnyField>();
  } else {
    return sizeof...(A);
  }
}

std::size_t keys_under(const std::string& section) {
  return static_cast<std::size_t>(
      std::count_if(config_keys().begin(), config_keys().end(),
                    [&](const ConfigKey& k) { return k.path.starts_with(section + "."); }));
}

// A valid value of `key` other than `v` (nullopt where there is none: a single choice).
std::optional<KeyValue> other_value(const ConfigKey& key, const KeyValue& v) {
  const auto other_number = [&](double x) {
    for (const double y : {x + 1, x - 1, x / 2, x * 2, x + 0.25, x - 0.25}) {
      if (y != x && key.number_problem(y).empty()) return y;
    }
    FAIL("no other value for " << key.path);
    return x;
  };
  switch (key.type) {
    case KeyType::kBool:
      return !std::get<bool>(v);
    case KeyType::kInt:
      return static_cast<int64_t>(other_number(static_cast<double>(std::get<int64_t>(v))));
    case KeyType::kReal:
      return other_number(std::get<double>(v));
    case KeyType::kText:
      return std::get<std::string>(v) + "x";
    case KeyType::kChoice:
      for (const auto& c : key.choices) {
        if (c != std::get<std::string>(v)) return c;
      }
      return std::nullopt;
    case KeyType::kIntList: {
      auto x = std::get<std::vector<int64_t>>(v);
      x.front() = static_cast<int64_t>(other_number(static_cast<double>(x.front())));
      return x;
    }
    case KeyType::kRealList: {
      auto x = std::get<std::vector<double>>(v);
      x.front() = other_number(x.front());
      return x;
    }
  }
  return std::nullopt;
}

std::string expect_line(const std::string& text) {
  REQUIRE(text.rfind("# expect: ", 0) == 0);
  return text.substr(10, text.find('\n') - 10);
}

// Every config.yaml and job.yaml under results/.
std::vector<fs::path> committed_configs() {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(kSource / "results")) {
    const auto name = e.path().filename();
    if (name == "config.yaml" || name == "job.yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string without_lines(const std::string& text, const std::vector<std::string>& needles) {
  std::stringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    const bool drop = std::any_of(needles.begin(), needles.end(), [&](const std::string& n) {
      return line.find(n) != std::string::npos;
    });
    if (!drop) out += line + "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("every bad config fails with a clear message and writes nothing", "[config][cli]") {
  // Each file's message, read in-process (fast); then exit 2 and an untouched --out through
  // `chdqn train` for one file per phase of reading (the CLI reports every ConfigError the same
  // way, and a process start costs about a second of LibTorch initialisation).
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(test::kData + "/bad_configs")) {
    const std::string expect = expect_line(test::slurp(entry.path()));
    CAPTURE(entry.path().filename().string(), expect);
    CHECK_THROWS_WITH(read_run_config(entry.path().string(), {}),
                      Catch::Contains(entry.path().string()) && Catch::Contains(expect));
    ++checked;
  }
  CHECK(checked >= 45);
  for (const char* name : {"malformed", "duplicate_section", "complex_key", "top_level_list",
                           "version_too_new", "unknown_key", "int_overflow", "layer_too_wide",
                           "label_contradicts_basis", "no_budget", "shaping_cartpole"}) {
    const fs::path path = fs::path(test::kData) / "bad_configs" / (std::string(name) + ".yaml");
    CAPTURE(path.string());
    test::TempDir out;
    std::string output;
    const int code = test::run_cli(
        "train --config " + path.string() + " --out " + (out / "runs") + " --quiet", &output);
    CHECK(code == 2);
    CHECK_THAT(output, Catch::Contains(path.string() + ":") &&
                           Catch::Contains(expect_line(test::slurp(path))));
    CHECK_FALSE(fs::exists(out / "runs"));
  }
}

TEST_CASE("a missing file, a directory and bad --set values are errors naming where",
          "[config][cli]") {
  test::TempDir out;
  std::string output;
  const auto train = [&](const std::string& args) {
    return test::run_cli("train " + args + " --quiet --out " + (out / "r"), &output);
  };
  CHECK(train("--config /nonexistent.yaml") == 2);
  CHECK_THAT(output, Catch::Contains("/nonexistent.yaml: no such file"));
  const std::string dir = (kSource / "experiments/configs").string();
  for (const std::string& d : {dir, dir + "/"}) {
    CAPTURE(d);
    CHECK(train("--config " + d) == 2);
    CHECK_THAT(output, Catch::Contains(d + ": is a directory, not a YAML file"));
  }
  // A bad value names the --set argument, and the value as given (before converting it).
  CHECK(train("--config " + kCartPole + " --set dqn.replay_capacity=3e9") == 2);
  CHECK_THAT(output, Catch::Contains("--set dqn.replay_capacity=3e9: dqn.replay_capacity: must be "
                                     "in [1, 2147483647] (got 3e9)"));
  CHECK_THAT(output, !Catch::Contains("cartpole.yaml") && !Catch::Contains("-2147483648"));
  CHECK(train("--config " + kCartPole + " --seeds 1,x") == 2);
  CHECK_THAT(output, Catch::Contains("--seeds"));
  CHECK_FALSE(fs::exists(out / "r"));

  const auto error = [](const std::string& set) {
    try {
      load_run_config(kCartPole, {set});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(error("dqn.gamma=2") == "--set dqn.gamma=2: dqn.gamma: must be in (0, 1] (got 2)");
  CHECK_THAT(error("dqn.gama=0.9"), Catch::StartsWith("--set dqn.gama=0.9: dqn.gama: unknown key "
                                                      "(known keys of dqn: gamma, learning_rate,"));
  CHECK(error("network.hidden=[100000000]") ==
        "--set network.hidden=[100000000]: network.hidden[0]: must be in [1, 65536] (got "
        "100000000)");
  CHECK_THAT(error("dqn={gamma: 0.9, gamma: 0.5}"),
             Catch::StartsWith("--set dqn={gamma: 0.9, gamma: 0.5}: dqn.gamma: duplicate key"));
  CHECK_THAT(error("seed.x=1"),
             Catch::StartsWith("--set seed.x=1: seed.x: 'seed' is not a mapping"));
  // A rule that relates keys is located at the --set argument that broke it.
  CHECK(error("dqn.batch_size=60000") ==
        "--set dqn.batch_size=60000: dqn.batch_size: must be <= dqn.replay_capacity (50000) (got "
        "60000)");
  CHECK(error("nokey") == "--set nokey: 'nokey': expected key.path=value");
  // --out is text as given (braces, quotes, colons), and named as --out in errors.
  const std::string odd = R"(runs/{a}: "b" \c)";
  CHECK(
      read_run_config(kCartPole, {text_override("out_dir", odd, "--out " + odd)}).config.out_dir ==
      odd);
  CHECK_THROWS_WITH(read_run_config(kCartPole, {text_override("out_dir", "", "--out ")}),
                    Catch::Equals("--out : out_dir: must not be empty"));
}

TEST_CASE("files larger than a config can be are refused before they are parsed", "[config]") {
  test::TempDir dir;
  const std::string path = dir / "huge.yaml";
  {
    std::ofstream f(path);
    f << "env: CartPole-v1\nnormalizer:\n  low: [0";
    for (int i = 0; i < 2'600'000; ++i) f << ", 0";
    f << "]\n";
  }
  CHECK_THROWS_WITH(load_run_config(path),
                    Catch::Contains(path + ": 7800040 bytes; a config or sweep file is at most "
                                           "262144 bytes"));
}

TEST_CASE(
    "duplicate keys are refused in run configs, --set values and sweep files, naming "
    "both lines",
    "[config][sweep]") {
  CHECK_THROWS_WITH(
      parse_run_config("env: CartPole-v1\nseed: 1\nbudget: {steps: 10}\nseed: 2\n", "inline"),
      Catch::Equals("inline:4: seed: duplicate key (first at line 2, again at line "
                    "4); YAML would keep only one of them: remove one"));
  CHECK_THROWS_WITH(
      parse_run_config("dqn:\n  gamma: 0.9\nbudget: {steps: 10}\ndqn:\n  learning_rat: 0.1\n",
                       "inline"),
      Catch::StartsWith("inline:4: dqn: duplicate key (first at line 1, again at line 4)"));
  CHECK_THROWS_WITH(parse_run_config("dqn:\n  gamma: 0.9\n  gamma: 0.5\n", "inline"),
                    Catch::StartsWith("inline:3: dqn.gamma: duplicate key (first at line 2"));

  test::TempDir dir;
  const std::string configs = (kSource / "experiments/configs").string() + "/";
  const auto sweep = [&](const std::string& body) {
    const std::string path = dir / "s.yaml";
    std::ofstream(path) << "name: s\nenvs: {cartpole: " << configs << "cartpole.yaml}\n" << body;
    return path;
  };
  const SweepOptions opt{.out = dir / "results"};
  std::string path = sweep("models:\n  mlp: {}\n  cheb4: {network.basis: chebyshev}\n  mlp: {}\n");
  CHECK_THROWS_WITH(expand_sweep(path, opt),
                    Catch::StartsWith(path + ":6: models.mlp: duplicate key (first at line 4, "
                                             "again at line 6)"));
  path = sweep("models: {mlp: {}}\nseeds: 2\nseeds: [0, 1, 2]\n");
  CHECK_THROWS_WITH(expand_sweep(path, opt),
                    Catch::StartsWith(path + ":5: seeds: duplicate key (first at line 4"));
  path = sweep("models: {cheb: {network.basis: chebyshev, network.basis: none}}\n");
  CHECK_THROWS_WITH(expand_sweep(path, opt),
                    Catch::StartsWith(path + ":3: models.cheb.network.basis: duplicate key"));
  CHECK_THROWS_WITH(expand_sweep(dir.path().string(), opt),
                    Catch::Contains("is a directory, not a YAML file"));
}

TEST_CASE("sweep files: seeds and overrides are checked where they are written",
          "[config][sweep]") {
  test::TempDir dir;
  const std::string configs = (kSource / "experiments/configs").string() + "/";
  const auto sweep = [&](const std::string& body) {
    const std::string path = dir / "s.yaml";
    std::ofstream(path) << "name: s\nenvs: {cartpole: " << configs
                        << "cartpole.yaml}\nmodels: {mlp: {}}\n"
                        << body;
    return path;
  };
  const SweepOptions opt{.out = dir / "results"};
  for (const auto& [body, message] : std::vector<std::pair<std::string, std::string>>{
           {"seeds: 0\n", ":4: seeds: must be in [1, 10000] (got 0)"},
           {"seeds: -3\n", ":4: seeds: must be in [1, 10000] (got -3)"},
           {"seeds: x\n", ":4: seeds: expected an integer, got 'x'"},
           {"seeds: []\n", ":4: seeds: expected a count or a list of 1 to 10000 seeds"},
           {"seeds: [0, 1, 1]\n", ":4: seeds: seed 1 is listed twice"},
           {"seeds: [0, -1]\n", ":4: seeds: [1]: must be >= 0 (got -1)"},
           {"overrides:\n  dqn.gama: 1\n", ":5: dqn.gama: unknown key (known keys of dqn:"},
           {"overrides:\n  dqn.gamma: 2\n", ":5: dqn.gamma: must be in (0, 1] (got 2) (in sweep"},
           {"name: [a]\n", "name: duplicate key"},
       }) {
    CAPTURE(body);
    const std::string path = sweep(body);
    CHECK_THROWS_WITH(expand_sweep(path, opt), Catch::Contains(message));
  }
  const SweepPlan plan = expand_sweep(sweep("seeds: [3, 7]\n"), opt);
  REQUIRE(plan.jobs.size() == 1);
  CHECK(plan.jobs[0].runs.size() == 2);
  CHECK(plan.jobs[0].runs[1].config.seed == 7);
}

TEST_CASE("the schema: one key per field, session keys outside the fingerprint", "[config]") {
  // Every field of RunConfig and of each section struct has exactly one key.
  CHECK(config_section_children("").size() == field_count<RunConfig>() + 1);  // + config_version
  // network: one key per field but basis_values, which holds every registered basis' own keys.
  std::size_t basis_keys = 0;
  for (const BasisSpec* b : bases()) basis_keys += b->keys.size();
  CHECK(keys_under("network") == field_count<NetworkConfig>() - 1 + basis_keys);
  CHECK(keys_under("normalizer") == field_count<NormalizerConfig>());
  CHECK(keys_under("dqn") == field_count<DqnConfig>());
  CHECK(keys_under("exploration") == field_count<ExplorationConfig>());
  CHECK(keys_under("budget") == field_count<BudgetConfig>());
  CHECK(keys_under("evaluation") == field_count<EvaluationConfig>());
  CHECK(keys_under("checkpoint") == field_count<CheckpointConfig>());
  CHECK(keys_under("reward_shaping") == field_count<RewardShapingConfig>());
  CHECK(keys_under("solve") == field_count<SolveConfig>());
  CHECK(keys_under("pendulum") == field_count<PendulumConfig>());
  std::vector<std::string> paths;
  for (const ConfigKey& k : config_keys()) paths.push_back(k.path);
  std::sort(paths.begin(), paths.end());
  CHECK(std::adjacent_find(paths.begin(), paths.end()) == paths.end());
  CHECK_THROWS_AS(config_key("dqn.no_such_key"), std::logic_error);

  // Changing one key changes that key only; the fingerprint follows the role.
  const RunConfig base = make_member(default_run_config("Acrobot-v1")).config;
  for (const ConfigKey& k : config_keys()) {
    CAPTURE(k.path);
    const auto v = other_value(k, k.get(base));
    if (!v || k.role == KeyRole::kFormat) continue;
    RunConfig c = base;
    k.set(c, *v);
    CHECK(k.get(c) == *v);
    for (const ConfigKey& other : config_keys()) {
      // A key that is not written (another basis' key) may follow the env: its default is.
      if (&other != &k && other.is_written(base)) CHECK(other.get(c) == other.get(base));
    }
    if (!k.is_written(c)) {  // a key that means nothing here (a basis' key, another basis)
      CHECK(to_yaml(c) == to_yaml(base));
      CHECK(fingerprint(c) == fingerprint(base));
      continue;
    }
    CHECK((to_yaml(c) != to_yaml(base)));
    CHECK((fingerprint(c) != fingerprint(base)) == (k.role == KeyRole::kRun));
  }
  for (const char* session :
       {"budget.episodes", "budget.steps", "checkpoint.every_episodes", "out_dir", "run_name"}) {
    CHECK(config_key(session).role == KeyRole::kSession);
  }
}

TEST_CASE("docs/configuration.md carries the generated keys table", "[config][docs]") {
  const std::string doc = test::slurp(kSource / "docs/configuration.md");
  const std::string begin =
      "<!-- keys:begin (generated: build/chdqn config keys --format md) -->\n";
  const std::string end = "<!-- keys:end -->";
  const auto b = doc.find(begin);
  const auto e = doc.find(end);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  const std::string table = doc.substr(b + begin.size(), e - b - begin.size());
  CHECK(table == config_keys_table(KeysFormat::kMarkdown));
  std::string output;
  REQUIRE(test::run_cli("config keys --format md", &output) == 0);
  CHECK(output == table);
  REQUIRE(test::run_cli("config keys", &output) == 0);
  CHECK_THAT(output, Catch::Contains("dqn.gamma  (number in (0, 1]; default 0.99)"));
}

TEST_CASE("docs/networks.md carries the generated bases table", "[config][docs]") {
  const std::string doc = test::slurp(kSource / "docs/networks.md");
  const std::string begin = "<!-- bases:begin (generated: build/chdqn config bases) -->\n";
  const auto b = doc.find(begin);
  const auto e = doc.find("<!-- bases:end -->");
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  const std::string table = doc.substr(b + begin.size(), e - b - begin.size());
  CHECK(table == bases_table());
  for (const BasisSpec* spec : bases()) {
    CAPTURE(spec->name);
    CHECK_THAT(table, Catch::Contains("| `" + std::string(spec->name) + "` |"));
  }
}

TEST_CASE("the shipped configs load, and resolve to YAML that loads to the same config",
          "[config]") {
  for (const char* name : {"cartpole", "mountaincar", "acrobot"}) {
    CAPTURE(name);
    const auto loaded = read_run_config(
        (kSource / "experiments/configs" / (std::string(name) + ".yaml")).string(), {});
    CHECK(loaded.warnings.empty());
    CHECK(loaded.file_version == kConfigVersion);
    const RunConfig& c = loaded.config;
    const RunConfig again = parse_run_config(to_yaml(c), "resolved");
    CHECK(again == c);
    CHECK(fingerprint(again) == fingerprint(c));
    CHECK(to_yaml(again) == to_yaml(c));
    CHECK(c.network.model == "mlp");
    CHECK(c.network.implementation == NetworkImplementation::kFast);
    CHECK(c.dqn.gamma == 0.99);
    CHECK(c.dqn.replay_capacity == 50000);
    CHECK(c.dqn.batch_size == 64);
    CHECK(c.dqn.target_update_every == 500);
    CHECK(to_yaml(c).find("\nconfig_version: 2\nenv: ") != std::string::npos);
  }
}

TEST_CASE("defaults, overrides and the fingerprint", "[config]") {
  const RunConfig c = parse_run_config("env: Acrobot-v1\nbudget: {steps: 1e5}\n", "inline",
                                       {"network.basis=chebyshev", "network.degree=8", "seed=3"});
  CHECK(c.budget.steps == 100000);
  CHECK(c.network.basis == kChebyshev);
  CHECK(c.network.degree == 8);
  CHECK(c.seed == 3);
  CHECK(c.network.hidden == std::vector<int>{128, 128});  // the paper's Acrobot size
  CHECK(c.normalizer.high.size() == 6);
  CHECK(c.solve.threshold == -100.0);  // Gymnasium's reward_threshold
  CHECK(resolved_run_name(c) == "acrobot__cheb8__seed3");
  RunConfig longer = c;
  longer.budget.steps = 200000;
  longer.out_dir = "elsewhere";
  CHECK(fingerprint(longer) == fingerprint(c));  // budget and paths may change on resume
  RunConfig other = c;
  other.dqn.learning_rate *= 2;
  CHECK(fingerprint(other) != fingerprint(c));
  CHECK_THROWS_AS(parse_run_config("env: [", "inline"), ConfigError);
  // Integers: 1e5 and 50000.0 are integers, hex too; 1.5 is not.
  CHECK(
      parse_run_config("budget: {steps: 50000.0}\ndqn: {batch_size: 0x20}\n", "i").dqn.batch_size ==
      32);
  CHECK_THROWS_WITH(parse_run_config("budget: {steps: 1.5}\n", "i"),
                    Catch::Contains("budget.steps: expected an integer, got '1.5'"));
  CHECK(short_env_name("MountainCar-v0") == "mountaincar");
  CHECK(short_env_name("Unknown-v3") == "Unknown-v3");
}

TEST_CASE("the model label is derived from the network, and a set label must agree with it",
          "[config][label]") {
  const auto label = [](const std::string& yaml) {
    return parse_run_config("config_version: 2\nbudget: {steps: 10}\nnetwork: " + yaml + "\n",
                            "inline")
        .network.model;
  };
  CHECK(label("{}") == "mlp");
  CHECK(label("{basis: chebyshev, degree: 6}") == "cheb6");
  CHECK(label("{basis: fourier, degree: 3}") == "fourier3");
  CHECK(label("{basis: fourier_coupled, degree: 2}") == "fourier_coupled2");
  CHECK(label("{normalize_input: true}") == "mlp_norm");
  CHECK(label("{match_chebyshev_parameters: true, degree: 8}") == "mlp_wide8");
  CHECK(label("{normalize_input: true, match_chebyshev_parameters: true}") == "mlp_norm_wide4");
  // Kept: labels that agree (with or without the degree), free labels, suffixes.
  CHECK(label("{model: cheb, basis: chebyshev, degree: 8}") == "cheb");
  CHECK(label("{model: cheb8_lr3, basis: chebyshev, degree: 8}") == "cheb8_lr3");
  CHECK(label("{model: mlp_wide, match_chebyshev_parameters: true}") == "mlp_wide");
  CHECK(label("{model: mlp_huber}") == "mlp_huber");
  CHECK(label("{model: baseline, basis: chebyshev}") == "baseline");
  // Refused: labels that name another network, or begin like a family name but are none.
  for (const std::string bad :
       {"{model: mlp, basis: chebyshev}", "{model: cheb4, basis: chebyshev, degree: 6}",
        "{model: cheb, basis: fourier}", "{model: fourier, basis: fourier_coupled}",
        "{model: mlp_wide, normalize_input: true}", "{model: mlp_norm}", "{model: mlp4}",
        "{model: Cheb4, basis: chebyshev}", "{model: chebx, basis: chebyshev}",
        "{model: cheb-1, basis: chebyshev}", "{model: cheb100, basis: chebyshev}"}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(label(bad), Catch::Contains("network.model: '"));
  }
  // The docs' own example: a Ch-DQN from the MLP config lands in cheb6/, labelled cheb6.
  test::TempDir out;
  std::string output;
  REQUIRE(test::run_cli("train --config " + kCartPole +
                            " --set network.basis=chebyshev --set network.degree=6 --set "
                            "budget.episodes=0 --set budget.steps=100 --set evaluation.episodes=0 "
                            "--quiet --out " +
                            out.path().string(),
                        &output) == 0);
  const fs::path run = out.path() / "cartpole/cheb6/seed0";
  CHECK_THAT(test::slurp(run / "summary.json"), Catch::Contains("\"model\": \"cheb6\""));
  CHECK_THAT(test::slurp(run / "config.yaml"), Catch::Contains("  model: cheb6\n"));
  CHECK_FALSE(fs::exists(out.path() / "cartpole/mlp"));
}

TEST_CASE("apply_model_label sets the network a label names", "[config][label]") {
  NetworkConfig n;
  apply_model_label(n, "cheb6");
  CHECK(n.model == "cheb6");
  CHECK(n.basis == kChebyshev);
  CHECK(n.degree == 6);
  apply_model_label(n, "mlp_wide8");
  CHECK(n.basis == kNoBasis);
  CHECK(n.match_chebyshev_parameters);
  CHECK(n.degree == 8);
  apply_model_label(n, "mlp");
  CHECK(n.basis == kNoBasis);
  CHECK_FALSE(n.match_chebyshev_parameters);
  for (const NetworkConfig& m :
       {NetworkConfig{.basis = "fourier_coupled", .degree = 3},
        NetworkConfig{.normalize_input = true}, NetworkConfig{.basis = "fourier"}}) {
    NetworkConfig x;
    apply_model_label(x, derived_model_label(m));
    CHECK(derived_model_label(x) == derived_model_label(m));
  }
  for (const char* bad : {"chebx", "cheb-1", "MLP", "baseline"}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(apply_model_label(n, bad), Catch::Contains("network.model") &&
                                                     Catch::Contains(std::string("'") + bad + "'"));
  }
}

TEST_CASE("version 1: migrated with a warning; version 2 read as written", "[config][version]") {
  const auto read = [](const std::string& yaml) {
    return read_run_config_text("budget: {steps: 10}\n" + yaml, "v.yaml", {});
  };
  const LoadedConfig off = read("network: {match_parameters_of_degree: -1, degree: 6}\n");
  CHECK(off.file_version == 1);
  REQUIRE(off.warnings.size() == 1);
  CHECK_THAT(off.warnings[0],
             Catch::StartsWith("v.yaml: no config_version: read as version 1 and migrated to "
                               "version 2 (network.match_parameters_of_degree: -1 (off) dropped; "
                               "network.implementation: reference"));
  CHECK_FALSE(off.config.network.match_chebyshev_parameters);
  CHECK(off.config.network.degree == 6);
  CHECK(off.config.network.implementation == NetworkImplementation::kReference);
  CHECK(off.config.network.model == "mlp");

  // N >= 0 widened the MLP to the Ch-DQN of degree N, whatever network.degree said.
  const LoadedConfig wide = read("network: {match_parameters_of_degree: 8, degree: 4}\n");
  CHECK(wide.config.network.match_chebyshev_parameters);
  CHECK(wide.config.network.degree == 8);
  CHECK(wide.config.network.model == "mlp_wide8");
  CHECK_THAT(wide.warnings.at(0),
             Catch::Contains("network.match_parameters_of_degree: 8 -> "
                             "network.match_chebyshev_parameters: true, network.degree: 8 (was 4, "
                             "unused by basis none)"));

  const LoadedConfig v1_bare = read("");
  CHECK(v1_bare.config.network.implementation == NetworkImplementation::kReference);
  const LoadedConfig v2 = read("config_version: 2\n");
  CHECK(v2.warnings.empty());
  CHECK(v2.config.network.implementation == NetworkImplementation::kFast);
  // A migrated config resolves to version 2 that reads back without a warning.
  const LoadedConfig again = read_run_config_text(to_yaml(wide.config), "again.yaml", {});
  CHECK(again.warnings.empty());
  CHECK(again.config == wide.config);
  std::string output;
  CHECK(test::run_cli("config resolve --config " +
                          (kSource / "results/paper/cartpole/cheb4/seed0/config.yaml").string(),
                      &output) == 0);
  CHECK_THAT(output, Catch::Contains("no config_version: read as version 1") &&
                         Catch::Contains("\nconfig_version: 2\n") &&
                         Catch::Contains("  implementation: reference\n"));
}

TEST_CASE("every committed config.yaml and job.yaml loads, migrated, to the same resolved keys",
          "[config][version][results]") {
  const auto files = committed_configs();
  CHECK(files.size() >= 300);
  std::set<std::string> labels;
  int version_1 = 0;
  for (const fs::path& f : files) {
    CAPTURE(f.string());
    const LoadedConfig loaded = read_run_config(f.string(), {});
    if (loaded.file_version == 2) {  // the v2 study's: read without a word, resolved as written
      CHECK(loaded.warnings.empty());
      CHECK(to_yaml(loaded.config) == test::slurp(f));
      continue;
    }
    ++version_1;
    CHECK(loaded.file_version == 1);
    REQUIRE(loaded.warnings.size() == 1);
    CHECK_THAT(loaded.warnings[0], Catch::Contains("migrated to version 2"));
    CHECK(loaded.config.network.implementation == NetworkImplementation::kReference);
    labels.insert(loaded.config.network.model);
    // The resolved YAML is the committed file plus the version-2 keys (the old spelling of
    // match_chebyshev_parameters aside).
    const std::vector<std::string> changed = {"config_version:",
                                              "  implementation:",
                                              "  match_parameters_of_degree:",
                                              "  match_chebyshev_parameters:",
                                              "  every_steps:",
                                              "pendulum:",
                                              "  torque_levels:"};
    CHECK(without_lines(to_yaml(loaded.config), changed) == without_lines(test::slurp(f), changed));
  }
  CHECK(version_1 >= 300);  // results/paper, paper10, ablations
  CHECK(labels == std::set<std::string>{"cheb", "cheb4", "cheb6", "cheb8", "fourier",
                                        "fourier_coupled", "mlp", "mlp_norm", "mlp_wide"});
}

TEST_CASE("a committed run reruns bit-identically from its config.yaml", "[config][rerun]") {
  // The committed runs' rounding is OpenBLAS's Haswell kernels' (core/runtime.h); with other
  // kernels the rerun is as valid but not the same bits, so the test cannot run here.
  if (const RuntimeInfo rt = runtime_info(); !reference_blas_kernels(rt)) {
    test::skip_binary("the BLAS is " + rt.blas_library + " with kernels '" + rt.blas_core +
                      "', not OpenBLAS's " + kReferenceBlasCore + " kernels of the committed runs");
  }
  const fs::path run = kSource / "results/paper10/cartpole/cheb4/seed0";
  test::TempDir out;
  std::string output;
  REQUIRE(test::run_cli("train --config " + (run / "config.yaml").string() +
                            " --set budget.episodes=120 --quiet --out " + out.path().string(),
                        &output) == 0);
  CHECK_THAT(output, Catch::Contains("migrated to version 2"));
  const auto ours = test::without_last_column(
      test::slurp(out.path() / "cartpole/cheb4/seed0/curve.csv"));  // without wall_s
  const auto committed = test::without_last_column(test::slurp(run / "curve.csv"));
  REQUIRE(std::count(ours.begin(), ours.end(), '\n') == 121);
  CHECK(committed.compare(0, ours.size(), ours) == 0);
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
  for (const auto& job : some.jobs) {
    ids.push_back(job.id);
    if (job.id == "cartpole/coupled") {
      CHECK(job.runs.at(0).config.network.basis == "fourier_coupled");
    }
  }
  std::sort(ids.begin(), ids.end());  // the plan lists jobs longest first
  CHECK(ids == std::vector<std::string>{"cartpole/coupled", "cartpole/mlp", "mountaincar/mlp"});
  for (const std::string bad : {"acrobot/mlp", "cartpole/cheb4", "cartpole"}) {
    CAPTURE(bad);
    const std::string path = write_sweep("skip:\n  - " + bad + "\n");
    CHECK_THROWS_WITH(expand_sweep(path, opt), Catch::Contains(path + ":6: skip: '" + bad + "'"));
  }
  // A model label that contradicts its overrides is refused at the model's line.
  const std::string path = dir / "t.yaml";
  std::ofstream(path) << "envs: {cartpole: " << configs << "cartpole.yaml}\n"
                      << "models:\n  cheb4: {network.basis: chebyshev, network.degree: 6}\n";
  CHECK_THROWS_WITH(expand_sweep(path, opt),
                    Catch::Contains(path + ":3: network.model: 'cheb4' names another network"));
}
