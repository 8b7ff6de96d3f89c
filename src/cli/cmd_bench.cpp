// chdqn bench [--envs] [--updates] [--e2e] [--population] [--levers] [--network] [--json FILE]
//             [--quick]   (no selector: all of them)
//
// Prints the runtime (BLAS library actually loaded, threads), then one line per measurement:
//   env_steps_per_s  ENV  -      K=1   VALUE     env steps/s, random actions, one core
//   update_us        ENV  MODEL  K=1   VALUE     us per gradient update (batch 64)
//   train_sps        ENV  MODEL  K=1   VALUE     end-to-end training env steps/s
//   agent_updates_per_s ENV MODEL K=k  VALUE     population: member updates per second
//   adam_us / features_us ENV VARIANT K=1 VALUE   one optimisation lever, with and without
//   head_fwd_bwd_us / update_us / act_us / features_us / greedy_us / targets_us / ...
//                    ENV MODEL/VARIANT K=k VALUE  --network: the network's reference vs fast
//                                                 implementation, lever by lever (CPU time)
//   train_sps / loop_sps ENV MODEL/VARIANT K=1 VALUE   --network-e2e: the same end to end
// docs/performance.md records the numbers with the machine they were measured on.
#include <unistd.h>

#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench.h"
#include "cli/commands.h"
#include "core/files.h"
#include "core/runtime.h"

namespace chdqn::cli {
namespace fs = std::filesystem;

Command add_bench_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("bench", "Speed: env steps/s, us per update, training SPS, populations");
  struct Args {
    bool envs = false, updates = false, e2e = false, population = false, levers = false,
         network = false, network_e2e = false;
    std::string json;
    bool quick = false;
    int threads = 1;
    int network_repeats = 0;  // 0: BenchOptions' default (1 with --quick)
    int64_t e2e_steps = 0;    // 0: BenchOptions' default (3,000 with --quick)
    std::vector<std::string> models;
    std::vector<int> populations;
  };
  auto a = std::make_shared<Args>();
  cmd->add_flag("--envs", a->envs, "env steps/s per env (random actions)");
  cmd->add_flag("--updates", a->updates, "us per gradient update, per env x model");
  cmd->add_flag("--e2e", a->e2e, "end-to-end training SPS, CartPole mlp and cheb4");
  cmd->add_flag("--population", a->population,
                "agent-updates/s for population sizes 1..32, reference and fast network");
  cmd->add_option("--populations", a->populations,
                  "population sizes of --population (default: 1 4 8 16 32)")
      ->check(integer_in(1, 4096));
  cmd->add_flag("--levers", a->levers,
                "Adam per tensor vs flat; features per minibatch vs per step");
  cmd->add_flag("--network", a->network,
                "the network's implementations, reference vs fast (paired): head, update, "
                "acting step and their pieces (CPU time)");
  cmd->add_flag("--network-e2e", a->network_e2e,
                "training SPS with the network's reference vs fast implementation (interleaved)");
  cmd->add_option("--network-repeats", a->network_repeats,
                  "interleaved end-to-end runs per variant for --network-e2e (default 3)")
      ->check(integer_in(1, 1000));
  cmd->add_option("--e2e-steps", a->e2e_steps,
                  "env steps of each end-to-end run (--e2e, --network-e2e; default 20000)")
      ->check(integer_in(1, int64_t{1} << 40));
  cmd->add_option("--models", a->models,
                  "CartPole models of --network / --network-e2e (default: mlp cheb4)");
  cmd->add_option("--json", a->json, "also write the results as JSON to this file")
      ->check(non_empty_value());
  cmd->add_flag("--quick", a->quick, "fewer repetitions (a smoke test, noisy numbers)");
  cmd->add_option("--threads", a->threads, "LibTorch / OpenBLAS threads (default 1)")
      ->check(integer_in(1, usable_cores(), "the cores this process may run on"));
  return {cmd, [a]() {
            // The JSON file's folder is checked before the benchmarks run (minutes), and the file
            // is written atomically after them.
            if (!a->json.empty()) {
              const fs::path dir = fs::absolute(a->json).parent_path();
              std::error_code ec;
              if (!fs::is_directory(dir, ec) || ::access(dir.c_str(), W_OK) != 0 ||
                  fs::is_directory(a->json, ec)) {
                fmt::print(stderr, "chdqn bench: --json {}: {}\n", a->json,
                           fs::is_directory(a->json, ec)
                               ? "is a directory"
                               : fmt::format("cannot write a file in {}", dir.string()));
                return kExitBadInput;
              }
            }
            BenchOptions o;
            if (a->envs || a->updates || a->e2e || a->population || a->levers || a->network ||
                a->network_e2e) {
              o.envs = a->envs;
              o.updates = a->updates;
              o.end_to_end = a->e2e;
              o.population = a->population;
              o.levers = a->levers;
              o.network = a->network;
              o.network_e2e = a->network_e2e;
            }
            if (a->quick) {
              o.env_steps = 200000;
              o.update_reps = 100;
              o.e2e_steps = 3000;
              o.populations = {1, 8};
              o.network_repeats = 1;
            }
            if (a->network_repeats > 0) o.network_repeats = a->network_repeats;
            if (a->e2e_steps > 0) o.e2e_steps = a->e2e_steps;
            if (!a->models.empty()) o.network_models = a->models;
            if (!a->populations.empty()) o.populations = a->populations;
            set_compute_threads(a->threads);
            const RuntimeInfo rt = runtime_info();
            fmt::print(
                "blas {} ({}) blas_threads={} torch_threads={} interop_threads={} libtorch={}\n",
                rt.blas_library, rt.blas_kind, rt.blas_threads, rt.torch_threads,
                rt.torch_interop_threads, rt.torch_version);
            nlohmann::json results = nlohmann::json::array();
            run_benchmarks(o, [&](const BenchResult& r) {
              fmt::print("{} {} {} K={} {:.1f}\n", r.metric, r.env, r.model, r.population, r.value);
              std::fflush(stdout);
              results.push_back({{"metric", r.metric},
                                 {"env", r.env},
                                 {"model", r.model},
                                 {"population", r.population},
                                 {"value", r.value}});
            });
            if (!a->json.empty()) {
              const std::string text = nlohmann::json{{"runtime",
                                                       {{"blas", rt.blas_library},
                                                        {"blas_kind", rt.blas_kind},
                                                        {"blas_threads", rt.blas_threads},
                                                        {"torch_threads", rt.torch_threads},
                                                        {"libtorch", rt.torch_version}}},
                                                      {"results", results}}
                                           .dump(1) +
                                       "\n";
              try {
                atomic_write(a->json, text);
              } catch (const std::exception& e) {
                fmt::print(stderr, "chdqn bench: --json: {}\n", e.what());
                return kExitProblem;
              }
            }
            return kExitOk;
          }};
}

}  // namespace chdqn::cli
