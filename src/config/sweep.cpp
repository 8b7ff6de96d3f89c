#include "config/sweep.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "config/yaml_config.h"
#include "config/yaml_tree.h"
#include "core/errors.h"
#include "core/files.h"
#include "envs/registry.h"

namespace chdqn {
namespace fs = std::filesystem;

std::string SweepJob::status() const {
  bool all_final = true;
  bool any_progress = false;
  for (const auto& r : runs) {
    all_final = all_final && (r.status == "completed" || r.status == "diverged");
    any_progress = any_progress || r.status != "pending";
  }
  return all_final ? "done" : any_progress ? "partial" : "pending";
}

namespace {

struct Override {
  std::string key;
  std::string value;  // YAML text of the value
  int line = 0;       // in the sweep file
};

// A sweep may run at most this many seeds per cell (a count or a list).
constexpr int64_t kMaxSweepSeeds = 10000;

std::string yaml_text(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetMapFormat(YAML::Flow);
  e.SetSeqFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

std::string folder_safe(std::string s) {
  for (char& c : s) {
    if (c == '/' || c == ' ' || c == '[' || c == ']' || c == ',' || c == '{' || c == '}') c = '_';
  }
  return s;
}

// Reads a mapping of key.path: value into overrides.
std::vector<Override> read_overrides(const YAML::Node& n, const std::string& where,
                                     const std::string& file) {
  std::vector<Override> out;
  if (!n || n.IsNull()) return out;
  if (!n.IsMap())
    throw ConfigError(where, "expected a mapping of key.path: value", file, line_of(n));
  for (const auto& kv : n) {
    out.push_back({kv.first.Scalar(), yaml_text(kv.second), line_of(kv.first)});
  }
  return out;
}

std::string scalar(const YAML::Node& n, const std::string& key, const std::string& what,
                   const std::string& file) {
  if (!n.IsScalar() || n.Scalar().empty()) {
    throw ConfigError(key, fmt::format("expected {}, got {}", what, describe_node(n)), file,
                      line_of(n));
  }
  return n.Scalar();
}

// seeds: a count K (seeds 0..K-1) or a list of distinct seeds.
std::vector<uint64_t> read_seeds(const YAML::Node& s, const std::string& file) {
  std::vector<uint64_t> seeds;
  const auto fail = [&](const YAML::Node& at, const std::string& problem) {
    return ConfigError("seeds", problem, file, line_of(at));
  };
  if (s.IsScalar()) {
    const IntegerRead r = read_integer(s, Interval::closed(1, kMaxSweepSeeds), Interval::any());
    if (!r.problem.empty()) throw fail(s, r.problem);
    for (int64_t i = 0; i < r.value; ++i) seeds.push_back(static_cast<uint64_t>(i));
    return seeds;
  }
  if (!s.IsSequence() || s.size() == 0 || s.size() > kMaxSweepSeeds) {
    throw fail(s, fmt::format("expected a count or a list of 1 to {} seeds", kMaxSweepSeeds));
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    const IntegerRead r =
        read_integer(s[i], Interval::at_least(0), Interval::right_open(0, 0x1p63));
    if (!r.problem.empty()) throw fail(s[i], fmt::format("[{}]: {}", i, r.problem));
    const auto seed = static_cast<uint64_t>(r.value);
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
      throw fail(s[i], fmt::format("seed {} is listed twice", seed));
    }
    seeds.push_back(seed);
  }
  return seeds;
}

std::string run_status(const fs::path& dir) {
  const fs::path summary = dir / "summary.json";
  if (fs::exists(summary)) {
    try {
      const auto status = nlohmann::json::parse(read_file(summary)).value("status", "");
      if (status == "interrupted") return "partial";
      if (!status.empty()) return status;
    } catch (const std::exception&) {
      return "partial";
    }
  }
  if (fs::exists(dir / "checkpoint.pt") || fs::exists(dir / "checkpoint.prev.pt")) return "partial";
  if (fs::exists(dir / "curve.csv")) return "partial";
  return "pending";
}

}  // namespace

SweepPlan expand_sweep(const std::string& path, const SweepOptions& opt) {
  const YAML::Node root = load_yaml_file(path);  // no directories, no duplicate keys
  if (!root.IsMap()) throw ConfigError("", "a sweep file is a mapping", path);
  const std::vector<std::string> known = {"name",  "description",  "envs", "models",
                                          "seeds", "overrides",    "grid", "quick",
                                          "skip",  "env_overrides"};
  for (const auto& kv : root) {
    const auto key = kv.first.Scalar();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      throw ConfigError(key, fmt::format("unknown key (known: {})", fmt::join(known, ", ")), path,
                        line_of(kv.first));
    }
  }
  const auto need_map = [&](const char* key) {
    const YAML::Node n = root[key];
    if (!n || !n.IsMap() || n.size() == 0) {
      throw ConfigError(key, "needs a non-empty mapping", path, line_of(n));
    }
    return n;
  };
  SweepPlan plan;
  plan.name =
      root["name"] ? scalar(root["name"], "name", "a name", path) : fs::path(path).stem().string();
  if (plan.name.find('/') != std::string::npos || plan.name.starts_with(".")) {
    throw ConfigError("name",
                      fmt::format("'{}' must be a folder name (no '/', no leading '.')", plan.name),
                      path, line_of(root["name"]));
  }
  if (opt.quick) plan.name += "-quick";
  plan.root = (fs::path(opt.out) / plan.name).string();

  std::vector<uint64_t> seeds = {0, 1, 2};
  if (const YAML::Node s = root["seeds"]) seeds = read_seeds(s, path);
  if (opt.seeds) {
    if (*opt.seeds < 1) throw ConfigError("--seeds", "must be >= 1");
    seeds.clear();
    for (int i = 0; i < *opt.seeds; ++i) seeds.push_back(i);
  }

  const YAML::Node envs = need_map("envs");
  const YAML::Node models = need_map("models");
  const auto overrides = read_overrides(root["overrides"], "overrides", path);
  const auto quick = read_overrides(root["quick"], "quick", path);
  const YAML::Node env_overrides = root["env_overrides"];

  // Grid axes: key.path -> list of values, crossed.
  std::vector<std::vector<Override>> points = {{}};
  if (const YAML::Node grid = root["grid"]; grid && !grid.IsNull()) {
    if (!grid.IsMap())
      throw ConfigError("grid", "expected key.path: [values]", path, line_of(grid));
    for (const auto& axis : grid) {
      const auto key = axis.first.Scalar();
      if (!axis.second.IsSequence() || axis.second.size() == 0) {
        throw ConfigError("grid." + key, "expected a non-empty list of values", path,
                          line_of(axis.second));
      }
      std::vector<std::vector<Override>> next;
      for (const auto& p : points) {
        for (const auto& v : axis.second) {
          auto q = p;
          q.push_back({key, yaml_text(v), line_of(v)});
          next.push_back(q);
        }
      }
      points = next;
    }
  }

  const auto selected = [](const std::vector<std::string>& filter, const std::string& label) {
    return filter.empty() || std::find(filter.begin(), filter.end(), label) != filter.end();
  };
  for (const auto& f : opt.envs) {
    if (!envs[f]) throw ConfigError("--envs", fmt::format("'{}' is not an env of {}", f, path));
  }
  for (const auto& f : opt.models) {
    if (!models[f])
      throw ConfigError("--models", fmt::format("'{}' is not a model of {}", f, path));
  }

  // skip: [env/model, ...] - cells of the envs x models cross that are not run.
  std::vector<std::string> skip;
  if (const YAML::Node sk = root["skip"]; sk && !sk.IsNull()) {
    if (!sk.IsSequence())
      throw ConfigError("skip", "expected a list of env/model", path, line_of(sk));
    for (const auto& item : sk) {
      const auto cell = scalar(item, "skip", "env/model", path);
      const auto slash = cell.find('/');
      if (slash == std::string::npos || !envs[cell.substr(0, slash)] ||
          !models[cell.substr(slash + 1)]) {
        throw ConfigError(
            "skip", fmt::format("'{}' is not env/model of this sweep's envs and models", cell),
            path, line_of(item));
      }
      skip.push_back(cell);
    }
  }

  std::set<std::string> warned;  // migration warnings, once per base config
  for (const auto& e : envs) {
    const auto env_label = e.first.Scalar();
    if (!selected(opt.envs, env_label)) continue;
    const auto base_path = scalar(e.second, "envs." + env_label, "a run config path", path);
    const auto env_specific =
        env_overrides && env_overrides[env_label]
            ? read_overrides(env_overrides[env_label], "env_overrides." + env_label, path)
            : std::vector<Override>{};
    for (const auto& m : models) {
      const auto model_label = m.first.Scalar();
      if (!selected(opt.models, model_label)) continue;
      if (std::find(skip.begin(), skip.end(), env_label + "/" + model_label) != skip.end())
        continue;
      const auto model_overrides = read_overrides(m.second, "models." + model_label, path);
      for (const auto& point : points) {
        // Each override is located at its line of the sweep file in errors.
        std::vector<KeyOverride> sets;
        const auto add = [&](const std::string& assignment, int line) {
          sets.push_back({.assignment = assignment, .file = path, .line = line});
        };
        add("network.model=" + model_label, line_of(m.first));
        for (const auto* group : {&overrides, &env_specific, &model_overrides, &point}) {
          for (const auto& o : *group) add(o.key + "=" + o.value, o.line);
        }
        if (opt.quick) {
          for (const auto& o : quick) add(o.key + "=" + o.value, o.line);
        }
        std::string variant;
        for (const auto& o : point) {
          if (!variant.empty()) variant += ',';
          variant += folder_safe(o.key + "=" + o.value);
        }
        sets.push_back(text_override("out_dir", plan.root, path));
        sets.push_back(text_override(
            "run_name",
            fmt::format("{{env}}/{{model}}/{}seed{{seed}}", variant.empty() ? "" : variant + "/"),
            path));
        RunConfig base;
        try {
          LoadedConfig loaded = read_run_config(base_path, sets);
          for (const auto& w : loaded.warnings) {
            if (warned.insert(w).second) spdlog::warn("{}", w);
          }
          base = std::move(loaded.config);
        } catch (const ConfigError& err) {
          throw ConfigError(err.key(),
                            fmt::format("{} (in sweep {}, env {}, model {})", err.problem(), path,
                                        env_label, model_label),
                            err.file(), err.line());
        }
        if (short_env_name(base.env) != env_label) {
          // Folder names use the env's short name; keep the sweep's label consistent with it.
          throw ConfigError(
              "envs." + env_label,
              fmt::format("label must be '{}' for {}", short_env_name(base.env), base.env), path);
        }
        const EnvSpec& spec = env_spec(base.env);
        const int64_t est =
            base.budget.steps > 0
                ? (base.budget.episodes > 0
                       ? std::min(base.budget.steps, base.budget.episodes * spec.max_episode_steps)
                       : base.budget.steps)
                : base.budget.episodes * spec.max_episode_steps;
        const std::string id =
            fmt::format("{}/{}{}", env_label, model_label, variant.empty() ? "" : "/" + variant);
        const std::size_t pack = opt.pack > 0 ? static_cast<std::size_t>(opt.pack) : seeds.size();
        for (std::size_t first = 0; first < seeds.size(); first += pack) {
          SweepJob job;
          job.id = seeds.size() > pack ? fmt::format("{}#{}", id, first / pack) : id;
          job.env = env_label;
          job.model = model_label;
          job.variant = variant;
          job.est_steps = est;
          job.budget_episodes = base.budget.episodes;
          job.config_path = (fs::path(plan.root) / id / "job.yaml").string();
          for (std::size_t i = first; i < std::min(seeds.size(), first + pack); ++i) {
            RunConfig c = base;
            c.seed = seeds[i];
            const std::string dir = (fs::path(c.out_dir) / resolved_run_name(c)).string();
            job.runs.push_back({c, dir, run_status(dir)});
          }
          plan.jobs.push_back(std::move(job));
        }
      }
    }
  }
  if (plan.jobs.empty()) throw ConfigError("", "the sweep selects no runs", path);
  return plan;
}

void write_job_configs(const SweepPlan& plan) {
  for (const SweepJob& job : plan.jobs) {
    fs::create_directories(fs::path(job.config_path).parent_path());
    atomic_write(job.config_path, to_yaml(job.runs.front().config));
  }
}

}  // namespace chdqn
