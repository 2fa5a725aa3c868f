#include "cdpr/gateway/identity.hpp"

namespace cdpr::gateway {

std::string_view to_string(Role role) {
  switch (role) {
  case Role::viewer:
    return "viewer";
  case Role::operator_:
    return "operator";
  case Role::maintainer:
    return "maintainer";
  }
  return "unknown";
}

std::optional<Role> parse_role(std::string_view text) {
  if (text == "viewer") {
    return Role::viewer;
  }
  if (text == "operator") {
    return Role::operator_;
  }
  if (text == "maintainer") {
    return Role::maintainer;
  }
  return std::nullopt;
}

} // namespace cdpr::gateway
