#include "text_format_reader.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <vector>

#include "cdpr/runtime/config/cell_file_error.hpp"

namespace cdpr::runtime::detail {
namespace {

constexpr std::uintmax_t kMaxFileSize = 16u << 20;  // [bytes] a cell file is a few kB

// Collects the parser's errors as "origin:line:column: message" (1-based line and column).
class LocatedErrorCollector final : public google::protobuf::io::ErrorCollector {
 public:
  LocatedErrorCollector(std::string_view origin, std::string_view text)
      : origin_(origin), text_(text) {}

  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    add(line, column, message);
  }
  void AddWarning(int line, google::protobuf::io::ColumnNumber column,
                  const std::string& message) override {
    add(line, column, "warning: " + message);
  }

  [[nodiscard]] const std::vector<std::string>& problems() const { return problems_; }

 private:
  // The parser reports a bad name (unknown field or enum value) at the token after it, possibly
  // on a later line; point at the name's first character instead, where an integrator looks.
  void locate_quoted_name(int& line, int& column, const std::string& message) const {
    std::size_t offset = 0;
    for (int k = 0; k < line; ++k) {
      offset = text_.find('\n', offset);
      if (offset == std::string_view::npos) return;
      ++offset;
    }
    offset = std::min(offset + static_cast<std::size_t>(column), text_.size());
    for (auto open = message.find('"'); open != std::string::npos;) {
      const auto close = message.find('"', open + 1);
      if (close == std::string::npos) return;
      const std::string_view name = std::string_view(message).substr(open + 1, close - open - 1);
      const auto at = name.empty() || offset < name.size()
                          ? std::string_view::npos
                          : text_.rfind(name, offset - name.size());
      if (at != std::string_view::npos && only_blanks_and_comments(at + name.size(), offset)) {
        line = static_cast<int>(
            std::count(text_.begin(), text_.begin() + static_cast<long>(at), '\n'));
        const auto line_start = text_.rfind('\n', at);
        column = static_cast<int>(line_start == std::string_view::npos ? at : at - line_start - 1);
        return;
      }
      open = message.find('"', close + 1);
    }
  }

  [[nodiscard]] bool only_blanks_and_comments(std::size_t from, std::size_t to) const {
    for (std::size_t k = from; k < to; ++k) {
      const char c = text_[k];
      if (c == '#') {
        while (k < to && text_[k] != '\n') ++k;
      } else if (c != ' ' && c != '\t' && c != '\n' && c != '\r') {
        return false;
      }
    }
    return true;
  }

  void add(int line, int column, const std::string& message) {
    if (line >= 0 && column >= 0) locate_quoted_name(line, column, message);
    std::string text = origin_;
    if (line >= 0) {
      text += ':' + std::to_string(line + 1) + ':' + std::to_string(column + 1);
    }
    text += ": " + message;
    problems_.push_back(std::move(text));
  }

  std::string origin_;
  std::string_view text_;
  std::vector<std::string> problems_;
};

}  // namespace

std::string read_text_file(const std::filesystem::path& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) {
    throw CellFileError(path.string() + ": cannot read: no such file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw CellFileError(path.string() + ": cannot read: not a regular file");
  }
  const auto size = std::filesystem::file_size(path, error);
  if (!error && size > kMaxFileSize) {
    throw CellFileError(path.string() + ": cannot read: " + std::to_string(size) +
                        " bytes, expected at most " + std::to_string(kMaxFileSize));
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    throw CellFileError(path.string() + ": cannot read: " + std::strerror(errno));
  }
  std::ostringstream text;
  text << stream.rdbuf();
  if (stream.bad()) {
    throw CellFileError(path.string() + ": cannot read: input error");
  }
  return text.str();
}

void parse_text_format(std::string_view text, std::string_view origin,
                       google::protobuf::Message& message) {
  message.Clear();
  LocatedErrorCollector errors(origin, text);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.AllowUnknownField(false);
  parser.AllowFieldNumber(false);
  const bool parsed = parser.ParseFromString(std::string(text), &message);
  // Warnings (e.g. deprecated fields) are not fatal; errors are.
  std::vector<std::string> fatal;
  for (const auto& problem : errors.problems()) {
    if (problem.find(": warning: ") == std::string::npos) fatal.push_back(problem);
  }
  if (!parsed || !fatal.empty()) {
    if (fatal.empty()) fatal.push_back(std::string(origin) + ": not a valid text-format file");
    throw CellFileError(fatal);
  }
}

std::string print_text_format(const google::protobuf::Message& message) {
  google::protobuf::TextFormat::Printer printer;
  printer.SetUseShortRepeatedPrimitives(true);
  std::string text;
  printer.PrintToString(message, &text);
  return text;
}

void write_text_file_atomically(const std::filesystem::path& path, std::string_view text) {
  std::filesystem::path temporary = path;
  temporary += ".tmp";
  {
    std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
    if (!stream) {
      throw CellFileError(path.string() + ": cannot write: " + std::strerror(errno));
    }
    stream.write(text.data(), static_cast<std::streamsize>(text.size()));
    stream.flush();
    if (!stream) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw CellFileError(path.string() + ": cannot write: output error");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw CellFileError(path.string() + ": cannot write: " + error.message());
  }
}

}  // namespace cdpr::runtime::detail
