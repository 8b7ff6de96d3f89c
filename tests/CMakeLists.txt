# Catch2 test binaries and their registration with ctest: one ctest entry per tag group, run
# with `--warn NoTests` so a group that matches nothing fails instead of passing silently.
# Labels: `quick` - every Catch2 group and the formats check, the unit and run-folder tests
# (101 s of test time, 1.7 min on one core once built: `scripts/test.sh -L quick`); `scripts` -
# the Python suite; `sweep` - the end-to-end sweep, runner and Slurm tests.
function(chdqn_test_group target name tags)
  add_test(NAME ${name} COMMAND ${target} "${tags}" --warn NoTests --order lex)
  set_tests_properties(${name} PROPERTIES LABELS quick)
endfunction()

add_executable(chdqn_env_tests
  main.cpp
  test_envs.cpp
  test_gymnasium.cpp)
target_link_libraries(chdqn_env_tests PRIVATE chdqn_envs Catch2::Catch2 chdqn_options)
target_compile_definitions(chdqn_env_tests PRIVATE
  CHDQN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CHDQN_BINARY="$<TARGET_FILE:chdqn>")
add_dependencies(chdqn_env_tests chdqn)

chdqn_test_group(chdqn_env_tests env.conformance "[conformance]")
chdqn_test_group(chdqn_env_tests env.reset "[reset],[time_limit],[rng]")
chdqn_test_group(chdqn_env_tests env.pendulum "[pendulum]~[gymnasium]")
chdqn_test_group(chdqn_env_tests env.gymnasium "[gymnasium]~[cli]")
chdqn_test_group(chdqn_env_tests env.replay_cli "[gymnasium][cli]")

add_executable(chdqn_core_tests
  main.cpp
  test_nets.cpp)
target_link_libraries(chdqn_core_tests PRIVATE chdqn_core Catch2::Catch2 chdqn_options)
target_precompile_headers(chdqn_core_tests REUSE_FROM chdqn_core)
target_compile_definitions(chdqn_core_tests PRIVATE
  CHDQN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CHDQN_BINARY="$<TARGET_FILE:chdqn>")
add_dependencies(chdqn_core_tests chdqn)

chdqn_test_group(chdqn_core_tests nets "[nets]~[avx512]~[gemm_scalar]")
# Tests that cannot run on every machine (a CPU without AVX-512, another BLAS, no mount
# namespace) each have a group of their own, reported by ctest as skipped there (exit 77,
# test::skip_binary), never as passed.
chdqn_test_group(chdqn_core_tests nets.gemm_scalar "[gemm_scalar]")
chdqn_test_group(chdqn_core_tests nets.avx512 "[avx512]")

# The registered bases' shared tests (tests/test_bases.cpp), with docs/extending.md's worked
# examples registered too (tests/test_extending.cpp, tests/extending/): every basis the registry
# lists, the guide's included, gets them.
add_executable(chdqn_extending_tests
  test_extending.cpp
  test_bases.cpp
  extending/monomial.cpp
  extending/line_walk.cpp)
target_include_directories(chdqn_extending_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chdqn_extending_tests PRIVATE chdqn_core chdqn_config Catch2::Catch2
                                                    chdqn_options)
target_precompile_headers(chdqn_extending_tests REUSE_FROM chdqn_core)
target_compile_definitions(chdqn_extending_tests PRIVATE
  CHDQN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CHDQN_BINARY="$<TARGET_FILE:chdqn>")
chdqn_test_group(chdqn_extending_tests bases "[bases]~[train]")
chdqn_test_group(chdqn_extending_tests bases.train "[bases][train]")
chdqn_test_group(chdqn_extending_tests extending "[extending]")
target_sources(chdqn_core_tests PRIVATE test_attacks.cpp test_config.cpp test_dqn.cpp
                                        test_resume.cpp test_runs.cpp test_sweep.cpp)
target_link_libraries(chdqn_core_tests PRIVATE chdqn_config)
target_compile_definitions(chdqn_core_tests PRIVATE CHDQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

chdqn_test_group(chdqn_core_tests config "[config]~[attack]~[rerun]")
chdqn_test_group(chdqn_core_tests config.rerun "[config][rerun]")
chdqn_test_group(chdqn_core_tests attack "[attack]")
chdqn_test_group(chdqn_core_tests dqn "[dqn]")
chdqn_test_group(chdqn_core_tests resume "[resume]")
# Run folders that cannot be corrupted (tests/test_runs.cpp): one group per concern, so ctest -j
# spreads them over the cores.
chdqn_test_group(chdqn_core_tests runs.lock "[runs][lock]")
chdqn_test_group(chdqn_core_tests runs.checkpoint "[runs][checkpoint]")
chdqn_test_group(chdqn_core_tests runs.disk "[runs][disk]~[tmpfs]")
chdqn_test_group(chdqn_core_tests runs.tmpfs "[tmpfs]")
set_tests_properties(nets.gemm_scalar nets.avx512 runs.tmpfs config.rerun PROPERTIES SKIP_RETURN_CODE 77)
chdqn_test_group(chdqn_core_tests runs.signal "[runs][signal]")
chdqn_test_group(chdqn_core_tests runs.sizes "[runs][sizes]")
chdqn_test_group(chdqn_core_tests runs.phase "[runs][phase]")
chdqn_test_group(chdqn_core_tests runs.options "[runs][options]")
chdqn_test_group(chdqn_core_tests runs.state "[runs][huber],[runs][adam],[runs][state]")
set_tests_properties(runs.lock runs.checkpoint runs.disk runs.tmpfs runs.signal runs.sizes
                     runs.phase runs.options runs.state PROPERTIES TIMEOUT 600)

# The report scripts (Debian's python3 + numpy + matplotlib + pytest) and the sweep runner.
add_test(NAME scripts COMMAND /usr/bin/python3 -m pytest -q ${CMAKE_SOURCE_DIR}/scripts/tests
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# scripts/formats.json (what the scripts read: envs, bases, run-folder and plan formats) must be
# byte for byte what this build's `chdqn formats --json` prints; on a difference it says how to
# regenerate it (build/chdqn formats --json > scripts/formats.json).
add_test(NAME formats COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/formats.py
                              --check $<TARGET_FILE:chdqn>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(formats PROPERTIES LABELS quick)
add_test(NAME sweep.tiny COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh tiny)
add_test(NAME sweep.quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh quick)
add_test(NAME sweep.runner COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_runner_test.sh)
add_test(NAME sweep.v2_pipeline COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/v2_pipeline_test.sh)
# CHDQN_BIN: the sweep tests run the binary ctest was built with and never rebuild it (a
# rebuild would relink build/chdqn-torch while other test groups are running it).
set_tests_properties(scripts PROPERTIES LABELS scripts)
set_tests_properties(sweep.tiny sweep.quick sweep.runner sweep.v2_pipeline
                     PROPERTIES RESOURCE_LOCK sweep TIMEOUT 600 LABELS sweep
                                ENVIRONMENT "CHDQN_BIN=${CMAKE_BINARY_DIR}/chdqn")
add_test(NAME slurm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh)
set_tests_properties(slurm PROPERTIES RESOURCE_LOCK sweep TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS sweep
                                       ENVIRONMENT "CHDQN_BIN=${CMAKE_BINARY_DIR}/chdqn")
