# chdqn_options: the compile settings every chdqn target shares (linked PRIVATE-ly).
add_library(chdqn_options INTERFACE)
target_compile_features(chdqn_options INTERFACE cxx_std_20)
target_compile_options(chdqn_options INTERFACE
  -Wall -Wextra -Wpedantic -Wno-unused-parameter
  -Wno-missing-field-initializers  # designated initialisers leave the rest at their defaults
  # A switch over an enum (a basis, a status, an env) that misses a case is an error, not a
  # warning the build scrolls past: a forgotten basis once computed no features at all.
  -Werror=switch
  # Bit-exactness with Gymnasium (tests/data/gymnasium/README.md): no fused multiply-adds the
  # source does not ask for, and never -ffast-math.
  -ffp-contract=off -fno-fast-math)
