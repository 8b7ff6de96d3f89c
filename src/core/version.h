// What this binary is: the project version and the git commit it was built from.
#pragma once

namespace chdqn {

struct BuildInfo {
  const char* version;     // project version (CMakeLists.txt)
  const char* git_commit;  // `git rev-parse HEAD` at build time, "-dirty" if modified
};

const BuildInfo& build_info();

}  // namespace chdqn
