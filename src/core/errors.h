// ConfigError: a bad value in a run or sweep configuration. The message names the file (when
// known), the line (when YAML gives it), the key path and the problem, e.g.
//   experiments/configs/cartpole.yaml:12: dqn.learning_rate: must be > 0 (got -0.001)
#pragma once

#include <stdexcept>
#include <string>

namespace chdqn {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& key, const std::string& problem, const std::string& file = "",
              int line = 0)
      : std::runtime_error(format(key, problem, file, line)),
        key_(key),
        problem_(problem),
        file_(file),
        line_(line) {}

  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 1-based; 0 when unknown

  // The same error, located in a file (and line, if not already known).
  ConfigError in_file(const std::string& file, int line = 0) const {
    return {key_, problem_, file_.empty() ? file : file_, line_ > 0 ? line_ : line};
  }

 private:
  static std::string format(const std::string& key, const std::string& problem,
                            const std::string& file, int line) {
    std::string s;
    if (!file.empty()) {
      s.append(file);
      if (line > 0) s.append(":").append(std::to_string(line));
      s.append(": ");
    }
    if (!key.empty()) s.append(key).append(": ");
    s.append(problem);
    return s;
  }
  std::string key_, problem_, file_;
  int line_;
};

}  // namespace chdqn
