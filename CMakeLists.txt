cmake_minimum_required(VERSION 3.22)
project(chdqn VERSION 0.1.0 LANGUAGES CXX)

# Release by default: every speed figure in docs/ is for a Release build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

include(ChdqnOptions)   # chdqn_options: C++20, warnings, float flags
include(ChdqnVersion)   # CHDQN_GIT_COMMIT for summary.json

# Every dependency is a Debian 12 package (third_party/README.md; scripts/setup.sh installs them).
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)

add_subdirectory(src)

option(CHDQN_BUILD_TESTS "Build the Catch2 test binary" ON)
if(CHDQN_BUILD_TESTS)
  find_package(Catch2 REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
