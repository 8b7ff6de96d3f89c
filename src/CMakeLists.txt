# Libraries, lowest first; dependencies point one way (docs/architecture.md):
#   chdqn_envs, chdqn_runs (plain C++) <- chdqn_core (LibTorch: networks, trainer)
#   <- chdqn_bench (benchmarks), chdqn_config (YAML) <- the `chdqn` command line.

# --- build info (git commit) ---------------------------------------------------------------
set_source_files_properties(${CHDQN_VERSION_FILE} PROPERTIES GENERATED TRUE)
add_library(chdqn_version STATIC ${CHDQN_VERSION_FILE})
add_dependencies(chdqn_version chdqn_version_file)
target_include_directories(chdqn_version PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_version PRIVATE chdqn_options)

# --- environments: no LibTorch, fast to build and test --------------------------------------
# Every file of envs/ (an environment is one file pair there plus its entry in
# envs/registry.h's RegisteredEnvs; docs/extending.md).
file(GLOB CHDQN_ENV_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/envs/*.cpp)
add_library(chdqn_envs STATIC ${CHDQN_ENV_SOURCES})
target_include_directories(chdqn_envs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_envs PUBLIC fmt::fmt PRIVATE nlohmann_json::nlohmann_json chdqn_options)

# --- run folders and sweep plans: files, locks, statuses, plan.tsv; no LibTorch ----------------
# Everything `chdqn sweep status` and `chdqn sweep eta` need, so chdqn-follow runs them without
# loading LibTorch (cli/sweep_follow.h).
add_library(chdqn_runs STATIC
  core/files.cpp
  core/dir_lock.cpp
  core/signals.cpp
  dqn/run_status.cpp
  config/sweep_progress.cpp)
target_include_directories(chdqn_runs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_runs PUBLIC fmt::fmt PRIVATE nlohmann_json::nlohmann_json chdqn_options)

# --- networks and trainer: LibTorch ---------------------------------------------------------
# A precompiled <torch/torch.h> (about 25 s per translation unit otherwise); test binaries
# reuse it with REUSE_FROM.
# Every file of nets/bases/ (a basis is one file pair there plus its line in
# nets/bases/registry.cpp; docs/extending.md).
file(GLOB CHDQN_BASIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nets/bases/*.cpp)
add_library(chdqn_core STATIC
  ${CHDQN_BASIS_SOURCES}
  nets/basis.cpp
  nets/feature_layer.cpp
  nets/input_normalizer.cpp
  nets/batched_layer_norm.cpp
  nets/kernels/elementwise.cpp
  nets/kernels/mlp_kernels.cpp
  nets/kernels/sgemm_haswell.cpp
  nets/fused_mlp.cpp
  nets/batched_linear.cpp
  nets/q_network.cpp
  nets/param_table.cpp
  nets/flat_parameters.cpp
  core/runtime.cpp
  dqn/config.cpp
  dqn/resources.cpp
  dqn/network_options.cpp
  dqn/config_schema.cpp
  dqn/flat_adam.cpp
  dqn/replay.cpp
  dqn/checkpoint.cpp
  dqn/run_files.cpp
  dqn/progress.cpp
  dqn/run.cpp
  dqn/train.cpp
  bench/bench.cpp
  bench/bench_network.cpp)
target_include_directories(chdqn_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_core
  PUBLIC chdqn_envs chdqn_runs chdqn_version torch fmt::fmt spdlog::spdlog
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB chdqn_options ${CMAKE_DL_LIBS})
target_precompile_headers(chdqn_core PRIVATE <torch/torch.h>)

# --- benchmarks (`chdqn bench`): not in the production library ---------------------------------
add_library(chdqn_bench STATIC
  bench/bench.cpp
  bench/bench_network.cpp)
target_include_directories(chdqn_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_bench PUBLIC chdqn_core PRIVATE chdqn_options)
target_precompile_headers(chdqn_bench REUSE_FROM chdqn_core)

# --- configuration: the only code that includes yaml-cpp -------------------------------------
add_library(chdqn_config STATIC
  config/yaml_tree.cpp
  config/yaml_config.cpp
  config/sweep.cpp)
target_include_directories(chdqn_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_config PUBLIC chdqn_core yaml-cpp fmt::fmt
                                   PRIVATE nlohmann_json::nlohmann_json chdqn_options)

# --- command line ----------------------------------------------------------------------------
# `sweep status` and `sweep eta` (no LibTorch), compiled once for both programs below.
add_library(chdqn_sweep_follow OBJECT cli/sweep_follow.cpp)
target_link_libraries(chdqn_sweep_follow PRIVATE chdqn_runs CLI11::CLI11 chdqn_options)

# chdqn-torch is the program; `chdqn` is a libc-only launcher that execs it with SIGINT/SIGTERM
# blocked, so a signal while LibTorch loads (about 1 s) reaches the handler - exit 3 -
# instead of killing the process (cli/launcher.cpp).
add_executable(chdqn-torch
  cli/main.cpp
  cli/cmd_replay.cpp
  cli/cmd_params.cpp
  cli/cmd_train.cpp
  cli/cmd_sweep.cpp
  cli/cmd_bench.cpp
  cli/cmd_config.cpp
  cli/cmd_formats.cpp)
target_link_libraries(chdqn-torch PRIVATE chdqn_sweep_follow chdqn_bench chdqn_core chdqn_config chdqn_envs
                                          chdqn_version CLI11::CLI11 spdlog::spdlog
                                          nlohmann_json::nlohmann_json chdqn_options)
# chdqn-follow: `sweep status` and `sweep eta` without LibTorch; the launcher runs it for them.
add_executable(chdqn-follow cli/follow_main.cpp)
target_link_libraries(chdqn-follow PRIVATE chdqn_sweep_follow chdqn_runs chdqn_version CLI11::CLI11
                                           chdqn_options)
add_executable(chdqn cli/launcher.cpp)
target_link_libraries(chdqn PRIVATE chdqn_options)
add_dependencies(chdqn chdqn-torch chdqn-follow)
set_target_properties(chdqn chdqn-torch chdqn-follow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
