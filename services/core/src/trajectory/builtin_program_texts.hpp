#pragma once
// Embedded G-code of the built-in programs (generated, see builtin_program_texts.cpp).
#include <string_view>

namespace cdpr::detail {
extern const std::string_view kRompTestTrajectory;
extern const std::string_view kRowcTestLine;
extern const std::string_view kRowcCleaning;
extern const std::string_view kRompPickPlace;
}  // namespace cdpr::detail
