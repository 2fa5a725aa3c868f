#pragma once
// Runs the real cdpr executable and captures its exit code, standard output and standard error.

#include <string>

#include <nlohmann/json.hpp>

namespace cdpr::test {

struct CliResult {
  int exit_code = -1;
  std::string out;  // standard output
  std::string err;  // standard error
  [[nodiscard]] nlohmann::json json() const { return nlohmann::json::parse(out); }
};

// `arguments` is appended to the tool path as is (shell words; quote as needed).
[[nodiscard]] CliResult run_cdpr(const std::string& arguments);

}  // namespace cdpr::test
