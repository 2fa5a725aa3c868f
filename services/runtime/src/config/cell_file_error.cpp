#include "cdpr/runtime/config/cell_file_error.hpp"

#include <utility>

namespace cdpr::runtime {
namespace {

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) {
    if (!text.empty()) text += '\n';
    text += line;
  }
  return text;
}

}  // namespace

CellFileError::CellFileError(std::vector<std::string> problems)
    : std::runtime_error(join_lines(problems)), problems_(std::move(problems)) {}

CellFileError::CellFileError(const std::string& problem)
    : std::runtime_error(problem), problems_{problem} {}

}  // namespace cdpr::runtime
