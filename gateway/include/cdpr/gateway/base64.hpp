#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace cdpr::gateway {

// Standard base64 (RFC 4648, with padding), as the Foxglove protocol uses for schemas.
[[nodiscard]] std::string base64_encode(std::string_view bytes);
// nullopt when `text` is not canonical padded base64.
[[nodiscard]] std::optional<std::string> base64_decode(std::string_view text);

} // namespace cdpr::gateway
