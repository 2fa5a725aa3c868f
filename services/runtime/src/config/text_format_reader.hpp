#pragma once
// Internal to the configuration layer: files and Protobuf text format with located errors.

#include <google/protobuf/message.h>

#include <filesystem>
#include <string>
#include <string_view>

namespace cdpr::runtime::detail {

// The whole file as text. Throws CellFileError ("path: cannot read: reason").
[[nodiscard]] std::string read_text_file(const std::filesystem::path& path);

// Parses `text` into `message` (cleared first). Unknown fields, unknown enum names, repeated
// non-repeated fields and syntax errors throw CellFileError "origin:line:column: message".
void parse_text_format(std::string_view text, std::string_view origin,
                       google::protobuf::Message& message);

// Text of `message` in the multi-line text format, repeated numbers on one line.
[[nodiscard]] std::string print_text_format(const google::protobuf::Message& message);

// Writes `text` to `path` atomically: a temporary file beside it, flushed, then renamed.
// Throws CellFileError ("path: cannot write: reason").
void write_text_file_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace cdpr::runtime::detail
