#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/gateway/identity.hpp"

namespace cdpr::gateway {

// The access tokens the gateway accepts, loaded at start and again on SIGHUP.
//
// Format (file given by --tokens, or the CDPR_GATEWAY_TOKENS environment variable): one entry per
// line, `role name token`, separated by spaces or tabs; entries may also be separated by ';'
// (handy in the environment variable). Blank lines and lines starting with '#' are ignored (a
// comment runs to the end of its line, a ';' in it starts no entry).
//   role   viewer | operator | maintainer
//   name   [A-Za-z0-9._@-]{1,64}, shown to other operators (lease holder, logs)
//   token  at least 16 printable ASCII characters other than space and ';'; unique across entries
// Tokens never live in the repository: deployments generate them, tests write temporary files.
class TokenStore {
public:
  static constexpr std::size_t min_token_length = 16;
  static constexpr std::size_t max_name_length = 64;

  struct Entry {
    Role role = Role::viewer;
    std::string name;
    std::string token;
  };

  TokenStore() = default;

  // Parses entries; throws std::invalid_argument naming `source`, the line and the problem.
  [[nodiscard]] static TokenStore parse(std::string_view text, std::string_view source);
  // Reads and parses a token file; throws std::runtime_error when it cannot be read or when its
  // mode gives the group or others any access (it must be 0600 or 0400).
  [[nodiscard]] static TokenStore load_file(const std::filesystem::path& path);

  // Adds the entries of `other`; throws std::invalid_argument on a duplicate token.
  void merge(const TokenStore& other);

  // The identity a token grants, or nullopt. Compares against every entry in constant time per
  // entry, so the answer time does not reveal how much of a token matched.
  [[nodiscard]] std::optional<Identity> authenticate(std::string_view token) const;

  [[nodiscard]] std::size_t size() const { return entries_.size(); }
  [[nodiscard]] bool empty() const { return entries_.empty(); }

private:
  void add(Entry entry, std::string_view where);

  std::vector<Entry> entries_;
};

} // namespace cdpr::gateway
