#include "cdpr/runtime/dds/dds_error.hpp"

#include <dds/dds.h>

#include <string>

namespace cdpr::runtime::dds {

std::string return_code_text(std::int32_t return_code) {
  const char* text = dds_strretcode(return_code);
  return text != nullptr ? std::string(text) : std::string("unknown DDS return code");
}

DdsError::DdsError(std::string_view what, std::int32_t return_code)
    : std::runtime_error(std::string(what) + ": " + return_code_text(return_code) + " (" +
                         std::to_string(return_code) + ")"),
      return_code_(return_code) {}

std::int32_t check(std::int32_t value, std::string_view what) {
  if (value < 0) throw DdsError(what, value);
  return value;
}

}  // namespace cdpr::runtime::dds
