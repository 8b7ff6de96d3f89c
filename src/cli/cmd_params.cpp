// chdqn params [--format md|csv]: the paper's Table 2 beside the parameter counts of the
// networks built here with the paper's stated architecture (docs/networks.md explains the
// MountainCar and Acrobot differences).
#include <fmt/format.h>

#include "cli/commands.h"
#include "dqn/config.h"
#include "dqn/resources.h"
#include "envs/registry.h"
#include "nets/basis.h"
#include "nets/param_table.h"

namespace chdqn::cli {

Command add_params_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("params", "Parameter counts per env and model vs the paper's Table 2");
  auto format = std::make_shared<std::string>("md");
  cmd->add_option("--format", *format, "md (Markdown table) or csv")
      ->check(CLI::IsMember({"md", "csv"}));
  return {cmd, [format]() {
            const auto rows = paper_parameter_table();
            if (*format == "csv") {
              fmt::print("env,model,architecture,ours,paper,differs\n");
              for (const auto& r : rows) {
                fmt::print("{},{},{},{},{},{}\n", r.env_id, r.model, r.architecture, r.ours,
                           r.paper ? fmt::format("{}", *r.paper) : "", r.differs() ? 1 : 0);
              }
              return kExitOk;
            }
            fmt::print("| env | model | architecture | ours | paper (Table 2) | check |\n");
            fmt::print("|---|---|---|---:|---:|---|\n");
            for (const auto& r : rows) {
              const std::string check = !r.paper ? ""
                                        : r.differs()
                                            ? fmt::format("differs by {:+}", r.ours - *r.paper)
                                            : "matches";
              fmt::print("| {} | {} | {} | {} | {} | {} |\n", r.env_id, r.model, r.architecture,
                         r.ours, r.paper ? fmt::format("{}", *r.paper) : "-", check);
            }
            // The capacity-matched control (network.match_chebyshev_parameters: mlp_wide).
            fmt::print("\n| env | control | hidden width | parameters | Ch-DQN it matches |\n");
            fmt::print("|---|---|---:|---:|---:|\n");
            for (const auto& env : {"CartPole-v1", "MountainCar-v0", "Acrobot-v1"}) {
              for (const int degree : {4, 6, 8}) {
                RunConfig wide = default_run_config(env);
                wide.network.degree = degree;
                RunConfig cheb = wide;
                cheb.network.basis = kChebyshev;
                wide.network.match_chebyshev_parameters = true;
                fmt::print("| {} | mlp_wide (N={}) | {} | {} | {} |\n", env, degree,
                           matched_mlp_width(wide, degree), network_parameters(wide),
                           network_parameters(cheb));
              }
            }
            // Every registered basis (nets/bases/) at N = 4 with its keys' defaults, and with
            // network.layer_norm: what a run of it trains (docs/networks.md, "Bases").
            fmt::print(
                "\n| env | basis | label | phi | replay stores | parameters | with layer_norm |\n");
            fmt::print("|---|---|---|---:|---:|---:|---:|\n");
            for (const auto id : kEnvIds) {
              for (const BasisSpec* b : bases()) {
                RunConfig c = default_run_config(std::string(id));
                c.network.basis = b->name;
                RunConfig ln = c;
                ln.network.layer_norm = true;
                const int64_t obs = env_spec(id).obs_dim;
                fmt::print("| {} | {} | {} | {} | {} | {} | {} |\n", id, b->name,
                           derived_model_label(c.network), feature_dim(c, obs),
                           stored_feature_dim(c, obs), network_parameters(c),
                           network_parameters(ln));
              }
            }
            return kExitOk;
          }};
}

}  // namespace chdqn::cli
