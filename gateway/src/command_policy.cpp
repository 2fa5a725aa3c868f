#include "cdpr/gateway/command_policy.hpp"

#include <cmath>
#include <type_traits>

namespace cdpr::gateway {
namespace {

bool at_least_operator(const Identity& identity) { return identity.role >= Role::operator_; }

std::optional<std::string> require_operator(const Identity& identity, std::string_view what) {
  if (at_least_operator(identity)) {
    return std::nullopt;
  }
  return std::string(what) + " needs the operator or maintainer role; '" + identity.name + "' is a " +
         std::string(to_string(identity.role));
}

std::optional<std::string> validate_pose(const hmi::Pose& pose) {
  const auto& p = pose.position();
  const auto& q = pose.orientation();
  for (const double value : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) {
    if (!std::isfinite(value)) {
      return "move-to target has a non-finite value";
    }
  }
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (std::abs(norm - 1.0) > 1e-3) {
    return "move-to target orientation is not a unit quaternion (norm " + std::to_string(norm) + ")";
  }
  return std::nullopt;
}

} // namespace

std::optional<std::string> authorization_refusal(const Identity& identity, const OperatorCommandPayload& payload) {
  return std::visit(
      [&](const auto& command) -> std::optional<std::string> {
        using T = std::decay_t<decltype(command)>;
        if constexpr (std::is_same_v<T, hmi::SafetyCommand>) {
          if (command.action() == hmi::SAFETY_ACTION_ESTOP) {
            if (identity.authenticated) {
              return std::nullopt;
            }
            return std::string("e-stop needs a client authenticated with a token; anonymous viewers may not");
          }
          if (command.action() == hmi::SAFETY_ACTION_RESET && identity.role != Role::maintainer) {
            return "safety reset needs the maintainer role; '" + identity.name + "' is a " +
                   std::string(to_string(identity.role));
          }
          return std::nullopt;
        } else if constexpr (std::is_same_v<T, hmi::TeleopInput>) {
          return require_operator(identity, "teleop");
        } else if constexpr (std::is_same_v<T, hmi::MagnetCommand>) {
          return require_operator(identity, "magnet command");
        } else if constexpr (std::is_same_v<T, hmi::ProgramCommand>) {
          return require_operator(identity, "program command");
        } else if constexpr (std::is_same_v<T, hmi::CalibrationCommand>) {
          if (identity.role != Role::maintainer || !identity.authenticated) {
            return "manual calibration needs the maintainer role; '" + identity.name + "' is a " +
                   std::string(to_string(identity.role));
          }
          return std::nullopt;
        } else {
          static_assert(std::is_same_v<T, hmi::IoCommand>);
          return require_operator(identity, "I/O command");
        }
      },
      payload);
}

std::optional<std::string> validation_refusal(const OperatorCommandPayload& payload, const CommandLimits& limits) {
  return std::visit(
      [&](const auto& command) -> std::optional<std::string> {
        using T = std::decay_t<decltype(command)>;
        if constexpr (std::is_same_v<T, hmi::TeleopInput>) {
          if (command.twist_size() != 6) {
            return "teleop twist must have 6 values, got " + std::to_string(command.twist_size());
          }
          for (const double value : command.twist()) {
            if (!std::isfinite(value) || value < -1.0 || value > 1.0) {
              return std::string("teleop twist values must be finite and within [-1, 1]");
            }
          }
          return std::nullopt;
        } else if constexpr (std::is_same_v<T, hmi::MagnetCommand>) {
          if (command.index() >= limits.magnet_index_limit) {
            return "magnet index " + std::to_string(command.index()) + " out of range";
          }
          return std::nullopt;
        } else if constexpr (std::is_same_v<T, hmi::ProgramCommand>) {
          if (command.program_name().size() > limits.max_program_name_bytes) {
            return "program name longer than " + std::to_string(limits.max_program_name_bytes) + " bytes";
          }
          if (command.program_text().size() > limits.max_program_text_bytes) {
            return "program text longer than " + std::to_string(limits.max_program_text_bytes) + " bytes";
          }
          switch (command.action()) {
          case hmi::PROGRAM_ACTION_LOAD_TEXT:
            if (command.program_text().empty()) {
              return std::string("load text needs program_text");
            }
            return std::nullopt;
          case hmi::PROGRAM_ACTION_LOAD_BUILTIN:
            if (command.program_name().empty()) {
              return std::string("load builtin needs program_name");
            }
            return std::nullopt;
          case hmi::PROGRAM_ACTION_MOVE_TO:
            if (!command.has_target()) {
              return std::string("move-to needs a target pose");
            }
            return validate_pose(command.target());
          case hmi::PROGRAM_ACTION_START:
          case hmi::PROGRAM_ACTION_PAUSE:
          case hmi::PROGRAM_ACTION_RESUME:
          case hmi::PROGRAM_ACTION_ABORT:
          case hmi::PROGRAM_ACTION_HOME:
            return std::nullopt;
          default:
            return "program action " + std::to_string(command.action()) + " is not valid";
          }
        } else if constexpr (std::is_same_v<T, hmi::SafetyCommand>) {
          if (command.action() != hmi::SAFETY_ACTION_ESTOP && command.action() != hmi::SAFETY_ACTION_RESET) {
            return "safety action " + std::to_string(command.action()) + " is not valid";
          }
          return std::nullopt;
        } else if constexpr (std::is_same_v<T, hmi::CalibrationCommand>) {
          switch (command.action()) {
          case hmi::CALIBRATION_ACTION_START:
            if (!command.home_confirmed()) {
              return std::string("manual calibration start needs home_confirmed: the platform must rest on the "
                                 "home stops");
            }
            if (!std::isfinite(command.torque()) || command.torque() < 0.0 || command.torque() > 10.0) {
              return "manual calibration torque " + std::to_string(command.torque()) +
                     " N*m: expected 0 (1 N*m) .. 10 N*m";
            }
            return std::nullopt;
          case hmi::CALIBRATION_ACTION_ABORT:
            return std::nullopt;
          default:
            return "calibration action " + std::to_string(command.action()) + " is not valid";
          }
        } else {
          static_assert(std::is_same_v<T, hmi::IoCommand>);
          if (command.action() != hmi::IO_ACTION_WATER_JET && command.action() != hmi::IO_ACTION_TOOL_AXIS) {
            return "I/O action " + std::to_string(command.action()) + " is not valid";
          }
          return std::nullopt;
        }
      },
      payload);
}

} // namespace cdpr::gateway
