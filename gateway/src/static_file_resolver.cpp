#include "cdpr/gateway/static_file_resolver.hpp"

#include <array>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace cdpr::gateway {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

// Decodes %XX escapes of a URL path ('+' stays '+' in paths); nullopt on a broken escape.
std::optional<std::string> decode_path(std::string_view path) {
  std::string out;
  out.reserve(path.size());
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] != '%') {
      out.push_back(path[i]);
      continue;
    }
    if (i + 2 >= path.size()) {
      return std::nullopt;
    }
    const int high = hex_value(path[i + 1]);
    const int low = hex_value(path[i + 2]);
    if (high < 0 || low < 0) {
      return std::nullopt;
    }
    out.push_back(static_cast<char>(high * 16 + low));
    i += 2;
  }
  return out;
}

bool is_within(const std::filesystem::path& root, const std::filesystem::path& candidate) {
  auto root_it = root.begin();
  auto candidate_it = candidate.begin();
  for (; root_it != root.end(); ++root_it, ++candidate_it) {
    if (candidate_it == candidate.end() || *root_it != *candidate_it) {
      return false;
    }
  }
  return true;
}

} // namespace

StaticFileResolver::StaticFileResolver(const std::filesystem::path& root) {
  std::error_code error;
  if (!std::filesystem::is_directory(root, error)) {
    throw std::invalid_argument("hmi directory " + root.string() + ": not an existing directory");
  }
  root_ = std::filesystem::canonical(root);
}

StaticFileResolver::Result StaticFileResolver::resolve(std::string_view target) const {
  std::string_view raw_path = target.substr(0, target.find_first_of("?#"));
  if (raw_path.empty() || raw_path.front() != '/') {
    return Forbidden{"request target must be an absolute path"};
  }
  const auto decoded = decode_path(raw_path);
  if (!decoded) {
    return Forbidden{"malformed percent-encoding"};
  }
  std::string_view path = *decoded;
  if (path.find('\0') != std::string_view::npos || path.find('\\') != std::string_view::npos) {
    return Forbidden{"forbidden character in path"};
  }

  // Build the relative path segment by segment; "." is skipped, ".." refused outright.
  std::filesystem::path relative;
  std::size_t begin = 1;
  while (begin <= path.size()) {
    std::size_t end = path.find('/', begin);
    if (end == std::string_view::npos) {
      end = path.size();
    }
    const std::string_view segment = path.substr(begin, end - begin);
    begin = end + 1;
    if (segment.empty() || segment == ".") {
      continue;
    }
    if (segment == "..") {
      return Forbidden{"'..' in path"};
    }
    relative /= std::filesystem::path(std::string(segment));
  }

  std::filesystem::path candidate = root_ / relative;
  std::error_code error;
  if (std::filesystem::is_directory(candidate, error)) {
    candidate /= "index.html";
  }
  if (!std::filesystem::is_regular_file(candidate, error)) {
    return NotFound{};
  }
  // Symbolic links may point anywhere: the resolved file must still be below the root.
  const std::filesystem::path resolved = std::filesystem::canonical(candidate, error);
  if (error || !is_within(root_, resolved)) {
    return Forbidden{"path resolves outside the HMI directory"};
  }
  return Found{resolved, mime_type_for(resolved)};
}

std::string_view mime_type_for(const std::filesystem::path& path) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 22> types{{
      {".html", "text/html; charset=utf-8"},
      {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".webmanifest", "application/manifest+json"},
      {".txt", "text/plain; charset=utf-8"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},
      {".ico", "image/x-icon"},
      {".webp", "image/webp"},
      {".woff", "font/woff"},
      {".woff2", "font/woff2"},
      {".wasm", "application/wasm"},
      {".glb", "model/gltf-binary"},
      {".gltf", "model/gltf+json"},
      {".proto", "text/plain; charset=utf-8"},
  }};
  std::string extension = path.extension().string();
  for (char& c : extension) {
    if (c >= 'A' && c <= 'Z') {
      c = static_cast<char>(c - 'A' + 'a');
    }
  }
  for (const auto& [known, type] : types) {
    if (extension == known) {
      return type;
    }
  }
  return "application/octet-stream";
}

} // namespace cdpr::gateway
