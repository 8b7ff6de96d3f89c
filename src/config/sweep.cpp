#include "config/sweep.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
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
#include "dqn/resources.h"
#include "envs/registry.h"

namespace chdqn {
namespace fs = std::filesystem;

std::string SweepJob::status() const {
  bool all_done = true;
  bool any_progress = false;
  for (const auto& r : runs) {
    all_done = all_done && is_done(r.status);
    any_progress = any_progress || r.status != RunStatus::kPending;
  }
  return all_done ? "done" : any_progress ? "partial" : "pending";
}

std::vector<uint64_t> parse_seeds(const std::string& text, const std::string& key,
                                  bool count_allowed) {
  constexpr uint64_t kMaxSeeds = 100000;
  const auto bad = [&](const std::string& why) {
    return ConfigError(key, fmt::format("'{}' {}", text, why));
  };
  const auto number = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos) {
      throw bad(count_allowed ? "is not a seed count (K: seeds 0..K-1) or a list like 0,1,2 or 0-9"
                              : "is not a seed list like 0,1,2 or 0-9");
    }
    // A seed is at most 2^63 - 1 (the config's `seed` key holds what int64 holds).
    constexpr uint64_t kMaxSeed = (uint64_t{1} << 63) - 1;
    if (t.size() > 19 || std::stoull(t) > kMaxSeed) {
      throw bad(fmt::format("has the seed {}, above the largest seed {}", t, kMaxSeed));
    }
    return std::stoull(t);
  };
  if (text.empty() || text.front() == ',' || text.back() == ',' ||
      text.find(",,") != std::string::npos) {
    throw bad("has an empty item (a list is like 0,1,2 or 0-9, without empty items)");
  }
  std::vector<uint64_t> out;
  if (count_allowed && !text.empty() && text.find_first_of(",-") == std::string::npos) {
    const uint64_t k = number(text);
    if (k < 1) throw bad("must be a count >= 1 (seeds 0..K-1)");
    if (k > kMaxSeeds) throw bad(fmt::format("is more than {} seeds", kMaxSeeds));
    for (uint64_t s = 0; s < k; ++s) out.push_back(s);
    return out;
  }
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    const uint64_t a = number(item.substr(0, dash));
    const uint64_t b = dash == std::string::npos ? a : number(item.substr(dash + 1));
    if (b < a) throw bad(fmt::format("has a range {}-{} that runs backwards", a, b));
    if (b - a >= kMaxSeeds || out.size() + (b - a + 1) > kMaxSeeds) {
      throw bad(fmt::format("has more than {} seeds", kMaxSeeds));
    }
    for (uint64_t s = a; s <= b; ++s) out.push_back(s);
  }
  if (out.empty()) throw bad("has no seeds");
  std::vector<uint64_t> sorted = out;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) throw bad("repeats a seed");
  return out;
}

std::string abbreviate_seeds(const std::vector<uint64_t>& seeds) {
  std::string out;
  for (std::size_t i = 0; i < seeds.size();) {
    std::size_t j = i;
    while (j + 1 < seeds.size() && seeds[j + 1] == seeds[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += j >= i + 2
               ? fmt::format("{}-{}", seeds[i], seeds[j])
               : fmt::format("{}", seeds[i]) + (j == i + 1 ? fmt::format(",{}", seeds[j]) : "");
    i = j + 1;
  }
  return out;
}

double estimate_population_seconds(int64_t est_steps, int64_t members, int64_t parameters) {
  const double us_per_step =
      100.0 + 63.0 * static_cast<double>(members) * static_cast<double>(parameters) / 5634.0;
  return static_cast<double>(est_steps) * us_per_step * 1e-6;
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

// Grid axes (key.path -> list of values), crossed with each other and with `points`.
std::vector<std::vector<Override>> read_grid(const YAML::Node& grid, const std::string& where,
                                             const std::string& file,
                                             std::vector<std::vector<Override>> points) {
  if (!grid || grid.IsNull()) return points;
  if (!grid.IsMap()) throw ConfigError(where, "expected key.path: [values]", file, line_of(grid));
  for (const auto& axis : grid) {
    const auto key = axis.first.Scalar();
    if (!axis.second.IsSequence() || axis.second.size() == 0) {
      throw ConfigError(where + "." + key, "expected a non-empty list of values", file,
                        line_of(axis.second));
    }
    // The same value twice would make two jobs write one folder.
    for (std::size_t i = 0; i < axis.second.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (yaml_text(axis.second[i]) == yaml_text(axis.second[j])) {
          throw ConfigError(
              where + "." + key,
              fmt::format("the value {} is listed twice (at lines {} and {}); each grid value "
                          "makes its own job and folder",
                          yaml_text(axis.second[i]), line_of(axis.second[j]),
                          line_of(axis.second[i])),
              file, line_of(axis.second[i]));
        }
      }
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
  return points;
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

}  // namespace

SweepPlan expand_sweep(const std::string& path, const SweepOptions& opt) {
  const YAML::Node root = load_yaml_file(path);  // no directories, no duplicate keys
  if (!root.IsMap()) throw ConfigError("", "a sweep file is a mapping", path);
  const std::vector<std::string> known = {
      "name", "description", "envs", "models",   "seeds",         "overrides",
      "grid", "quick",       "skip", "env_grid", "env_overrides", "cell_overrides"};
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
  // plan.tsv separates its columns by tabs and a job's run folders by commas.
  if (const auto bad = plan.root.find_first_of(",\t\n\r"); bad != std::string::npos) {
    throw ConfigError(
        opt.out.find_first_of(",\t\n\r") != std::string::npos ? "--out" : "name",
        fmt::format("'{}' contains {}, which plan.tsv uses as a separator; choose a folder "
                    "without commas, tabs or newlines",
                    plan.root, plan.root[bad] == ',' ? "a comma" : "a tab or newline"),
        opt.out.find_first_of(",\t\n\r") != std::string::npos ? "" : path);
  }

  std::vector<uint64_t> seeds = {0, 1, 2};
  if (const YAML::Node s = root["seeds"]) seeds = read_seeds(s, path);
  if (opt.seeds) seeds = *opt.seeds;

  const YAML::Node envs = need_map("envs");
  const YAML::Node models = need_map("models");
  const auto overrides = read_overrides(root["overrides"], "overrides", path);
  const auto quick = read_overrides(root["quick"], "quick", path);
  const YAML::Node env_overrides = root["env_overrides"];
  if (env_overrides && !env_overrides.IsNull() && !env_overrides.IsMap()) {
    throw ConfigError("env_overrides", "expected env: {key.path: value}", path,
                      line_of(env_overrides));
  }

  const std::vector<std::vector<Override>> points = read_grid(root["grid"], "grid", path, {{}});
  const YAML::Node env_grid = root["env_grid"];
  if (env_grid && !env_grid.IsNull() && !env_grid.IsMap()) {
    throw ConfigError("env_grid", "expected env: {key.path: [values]}", path, line_of(env_grid));
  }
  // cell_overrides: env/model -> {key.path: value}, inline or in a file (e.g. the per-model
  // choices `scripts/select_tuned.py` writes from a tuning sweep).
  YAML::Node cells = root["cell_overrides"];
  std::string cells_file = path;
  if (cells && cells.IsScalar()) {
    cells_file = cells.Scalar();
    if (!fs::is_regular_file(cells_file)) {
      throw ConfigError("cell_overrides", fmt::format("no such file '{}'", cells_file), path,
                        line_of(cells));
    }
    cells = parse_yaml(read_file(cells_file), cells_file);
  }
  if (cells && !cells.IsNull() && !cells.IsMap()) {
    throw ConfigError("cell_overrides", "expected env/model: {key.path: value}, or a file of them",
                      cells_file, line_of(cells));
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

  // "env/model"; of_this_sweep: an env and a model this sweep declares.
  const auto is_cell = [&](const std::string& cell, bool of_this_sweep) {
    const auto slash = cell.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == cell.size()) return false;
    return !of_this_sweep || (envs[cell.substr(0, slash)] && models[cell.substr(slash + 1)]);
  };

  // skip: [env/model, ...] - cells of the envs x models cross that are not run.
  std::vector<std::string> skip;
  if (const YAML::Node sk = root["skip"]; sk && !sk.IsNull()) {
    if (!sk.IsSequence())
      throw ConfigError("skip", "expected a list of env/model", path, line_of(sk));
    for (const auto& item : sk) {
      const auto cell = scalar(item, "skip", "env/model", path);
      if (!is_cell(cell, true)) {
        throw ConfigError(
            "skip", fmt::format("'{}' is not env/model of this sweep's envs and models", cell),
            path, line_of(item));
      }
      skip.push_back(cell);
    }
  }

  // An env in env_overrides or env_grid that the sweep does not have is a typo, not a no-op.
  for (const char* key : {"env_overrides", "env_grid"}) {
    const YAML::Node n = root[key];
    if (!n || !n.IsMap()) continue;
    for (const auto& entry : n) {
      const std::string env = entry.first.Scalar();
      if (!envs[env]) {
        std::vector<std::string> names;
        for (const auto& e : envs) names.push_back(e.first.Scalar());
        throw ConfigError(fmt::format("{}.{}", key, env),
                          fmt::format("'{}' is not an env of this sweep (its envs: {})", env,
                                      fmt::join(names, ", ")),
                          path, line_of(entry.first));
      }
    }
  }

  // An inline cell the sweep does not have is a typo, not a no-op; a file may serve several
  // sweeps (experiments/tuned/v2.yaml: v2.yaml and v2_shaping.yaml), so there only the form.
  if (cells && cells.IsMap()) {
    const bool inline_cells = cells_file == path;
    for (const auto& entry : cells) {
      const auto cell = entry.first.Scalar();
      if (!is_cell(cell, inline_cells)) {
        throw ConfigError("cell_overrides",
                          fmt::format("'{}' is not env/model{}", cell,
                                      inline_cells ? " of this sweep's envs and models" : ""),
                          cells_file, line_of(entry.first));
      }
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
      const std::string cell = env_label + "/" + model_label;
      const auto cell_specific =
          cells && cells.IsMap() && cells[cell]
              ? read_overrides(cells[cell], "cell_overrides." + cell, cells_file)
              : std::vector<Override>{};
      const auto cell_points =
          env_grid && env_grid.IsMap() && env_grid[env_label]
              ? read_grid(env_grid[env_label], "env_grid." + env_label, path, points)
              : points;
      for (const auto& point : cell_points) {
        // Each override is located at its line of the sweep file in errors.
        std::vector<KeyOverride> sets;
        const auto add = [&](const std::string& assignment, int line) {
          sets.push_back({.assignment = assignment, .file = path, .line = line});
        };
        add("network.model=" + model_label, line_of(m.first));
        for (const auto* group : {&overrides, &env_specific, &model_overrides, &point}) {
          for (const auto& o : *group) add(o.key + "=" + o.value, o.line);
          if (group == &model_overrides) {  // the cell's own, before the grid point
            for (const auto& o : cell_specific) {
              sets.push_back(
                  {.assignment = o.key + "=" + o.value, .file = cells_file, .line = o.line});
            }
          }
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
        // Seeds per population: all of the cell's, at most --pack, and as many as fit the
        // memory a job may use.
        std::size_t pack = opt.pack > 0 ? static_cast<std::size_t>(opt.pack) : seeds.size();
        const MemoryEstimate mem = estimate_memory(base);
        if (opt.memory_per_job) {
          const int64_t room = *opt.memory_per_job - mem.process - mem.checkpoint_transient;
          const int64_t fit = room > 0 ? room / std::max<int64_t>(1, mem.per_member()) : 0;
          if (fit < 1) {
            throw ConfigError(
                "",
                fmt::format("one run of {} needs about {}, more than the {} a job "
                            "may use (--mem-per-job / --mem)",
                            id, format_bytes(mem.total(1)), format_bytes(*opt.memory_per_job)),
                path);
          }
          pack = std::min(pack, static_cast<std::size_t>(fit));
        }
        pack = std::max<std::size_t>(pack, 1);
        for (std::size_t first = 0; first < seeds.size(); first += pack) {
          SweepJob job;
          job.id = seeds.size() > pack ? fmt::format("{}#{}", id, first / pack) : id;
          job.env = env_label;
          job.model = model_label;
          job.variant = variant;
          job.est_steps = est;
          job.budget_episodes = base.budget.episodes;
          const auto members = static_cast<int64_t>(std::min(seeds.size(), first + pack) - first);
          job.est_memory = mem.total(members);
          job.est_seconds = estimate_population_seconds(est, members, network_parameters(base));
          job.config_path = (fs::path(plan.root) / id / "job.yaml").string();
          for (std::size_t i = first; i < std::min(seeds.size(), first + pack); ++i) {
            RunConfig c = base;
            c.seed = seeds[i];
            const std::string dir = (fs::path(c.out_dir) / resolved_run_name(c)).string();
            job.runs.push_back({c, dir, read_run_status(dir)});
          }
          plan.jobs.push_back(std::move(job));
        }
      }
    }
  }
  if (plan.jobs.empty()) throw ConfigError("", "the sweep selects no runs", path);
  // No two runs of a plan in one folder (grid values that differ only where folder names cannot,
  // 'a b' and 'a_b'), and no two runs of one config and seed under two names (1e-3 and 0.001).
  std::map<std::string, const SweepJob*> by_dir;
  std::map<std::string, std::pair<const SweepJob*, std::string>> by_config;
  for (const SweepJob& job : plan.jobs) {
    for (const SweepRun& r : job.runs) {
      const auto [it, fresh] = by_dir.emplace(r.run_dir, &job);
      if (!fresh) {
        throw ConfigError(
            "",
            fmt::format("jobs {} and {} would both write {}", it->second->id, job.id, r.run_dir),
            path);
      }
      const std::string key = fmt::format("{}\nseed {}", fingerprint(r.config), r.config.seed);
      const auto [c, new_config] = by_config.emplace(key, std::pair{&job, r.run_dir});
      if (!new_config) {
        throw ConfigError(
            "",
            fmt::format("{} and {} are the same run (one config and seed); give each grid "
                        "value once",
                        c->second.second, r.run_dir),
            path);
      }
    }
  }
  // Longest first, so parallel slots finish together (longest-processing-time scheduling).
  std::stable_sort(plan.jobs.begin(), plan.jobs.end(), [](const SweepJob& a, const SweepJob& b) {
    return a.est_seconds > b.est_seconds;
  });
  return plan;
}

void write_job_configs(const SweepPlan& plan) {
  for (const SweepJob& job : plan.jobs) {
    fs::create_directories(fs::path(job.config_path).parent_path());
    atomic_write(job.config_path, to_yaml(job.runs.front().config));
  }
}

}  // namespace chdqn
