#pragma once
// Error policy of the DDS layer: creating entities and configuring them throws DdsError (a
// configuration problem the service cannot run without); the hot path (write / take / wait)
// never throws and returns [[nodiscard]] results instead.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cdpr::runtime::dds {

class DdsError : public std::runtime_error {
 public:
  // `what` names the operation and its subject, e.g. "create reader for topic DriveState".
  DdsError(std::string_view what, std::int32_t return_code);

  // The Cyclone DDS return code (DDS_RETCODE_*, negative).
  [[nodiscard]] std::int32_t return_code() const noexcept { return return_code_; }

 private:
  std::int32_t return_code_;
};

// Text of a Cyclone DDS return code ("Timeout", "Precondition not met", ...).
[[nodiscard]] std::string return_code_text(std::int32_t return_code);

// Throws DdsError(what, value) if `value` is negative (a DDS return code); returns it otherwise.
std::int32_t check(std::int32_t value, std::string_view what);

}  // namespace cdpr::runtime::dds
