#include "cdpr/gateway/token_store.hpp"

#include "cdpr/gateway/login_sessions.hpp"

#include <sys/stat.h>

#include <fstream>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace cdpr::gateway {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) {
      ++i;
    }
    const std::size_t begin = i;
    while (i < line.size() && !is_space(line[i])) {
      ++i;
    }
    if (i > begin) {
      fields.push_back(line.substr(begin, i - begin));
    }
  }
  return fields;
}

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > TokenStore::max_name_length) {
    return false;
  }
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '@' || c == '-';
    if (!ok) {
      return false;
    }
  }
  return true;
}

bool valid_token_characters(std::string_view token) {
  for (const char c : token) {
    if (c <= ' ' || c > '~' || c == ';') {
      return false;
    }
  }
  return true;
}

} // namespace

TokenStore TokenStore::parse(std::string_view text, std::string_view source) {
  TokenStore store;
  std::size_t line_number = 0;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find_first_of("\n;", begin);
    if (end == std::string_view::npos) {
      end = text.size();
    }
    // A comment runs to the end of its line: a ';' inside it does not start an entry (the token
    // file deploy/run generates has one in its header comment).
    const std::size_t first = text.find_first_not_of(" \t\r", begin);
    if (first != std::string_view::npos && first < end && text[first] == '#') {
      end = text.find('\n', begin);
      if (end == std::string_view::npos) {
        end = text.size();
      }
    }
    ++line_number;
    const std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;

    const auto fields = split_fields(line);
    if (fields.empty() || fields.front().starts_with('#')) {
      continue;
    }
    const std::string where = std::string(source) + ": entry " + std::to_string(line_number);
    if (fields.size() != 3) {
      throw std::invalid_argument(where + ": expected 'role name token', got " + std::to_string(fields.size()) +
                                  " fields");
    }
    const auto role = parse_role(fields[0]);
    if (!role) {
      throw std::invalid_argument(where + ": role = '" + std::string(fields[0]) +
                                  "', expected viewer, operator or maintainer");
    }
    if (!valid_name(fields[1])) {
      throw std::invalid_argument(where + ": name = '" + std::string(fields[1]) +
                                  "', expected 1 to 64 characters of [A-Za-z0-9._@-]");
    }
    if (fields[2].size() < min_token_length || !valid_token_characters(fields[2])) {
      // Never echo the token itself.
      throw std::invalid_argument(where + ": token of '" + std::string(fields[1]) + "' has " +
                                  std::to_string(fields[2].size()) +
                                  " characters, expected at least 16 printable ASCII characters other than space and ';'");
    }
    store.add(Entry{*role, std::string(fields[1]), std::string(fields[2])}, where);
  }
  return store;
}

TokenStore TokenStore::load_file(const std::filesystem::path& path) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) {
    throw std::runtime_error("token file " + path.string() + ": cannot be opened");
  }
  if ((status.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(status.st_mode & 07777));
    throw std::runtime_error("token file " + path.string() + ": mode " + mode +
                             " lets the group or others read or change it; refused (chmod 600 " + path.string() +
                             ")");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    throw std::runtime_error("token file " + path.string() + ": cannot be opened");
  }
  std::ostringstream content;
  content << file.rdbuf();
  return parse(content.str(), "token file " + path.string());
}

void TokenStore::merge(const TokenStore& other) {
  for (const auto& entry : other.entries_) {
    add(entry, "merging tokens of '" + entry.name + "'");
  }
}

void TokenStore::add(Entry entry, std::string_view where) {
  for (const auto& existing : entries_) {
    if (existing.token == entry.token) {
      throw std::invalid_argument(std::string(where) + ": the token of '" + entry.name +
                                  "' is already used by '" + existing.name + "'");
    }
  }
  entries_.push_back(std::move(entry));
}

std::optional<Identity> TokenStore::authenticate(std::string_view token) const {
  std::optional<Identity> found;
  for (const auto& entry : entries_) {
    if (constant_time_equal(entry.token, token) && !found) {
      found = Identity{entry.role, entry.name, true};
    }
  }
  return found;
}

} // namespace cdpr::gateway
