#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <variant>

namespace cdpr::gateway {

// Maps request targets to files below one root directory (the built HMI), refusing anything that
// would leave it: ".." segments, encoded separators, NUL bytes, and symbolic links pointing out.
class StaticFileResolver {
public:
  struct Found {
    std::filesystem::path path;
    std::string_view mime_type;
  };
  struct NotFound {};
  struct Forbidden {
    std::string reason;
  };
  using Result = std::variant<Found, NotFound, Forbidden>;

  // Throws std::invalid_argument if `root` is not an existing directory.
  explicit StaticFileResolver(const std::filesystem::path& root);

  // `target` is the raw request target ("/assets/app.js?v=3"); "/" and directories map to their
  // index.html.
  [[nodiscard]] Result resolve(std::string_view target) const;

  [[nodiscard]] const std::filesystem::path& root() const { return root_; }

private:
  std::filesystem::path root_; // canonical
};

// MIME type from the file extension; "application/octet-stream" when unknown.
[[nodiscard]] std::string_view mime_type_for(const std::filesystem::path& path);

} // namespace cdpr::gateway
