#pragma once
// Argument parsing and output helpers shared by the cdpr subcommands.

#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::tools {

// A failure the tool reports as "cdpr: <message>" with a non-zero exit code (2 = bad usage).
class CommandFailure : public std::runtime_error {
 public:
  explicit CommandFailure(const std::string& message, int exit_code = 1)
      : std::runtime_error(message), exit_code_(exit_code) {}
  [[nodiscard]] int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

// Comma-separated numbers; throws CommandFailure (exit 2) naming `option` when the count differs
// from `count` or a number does not parse.
[[nodiscard]] std::vector<double> parse_numbers(std::string_view text, std::size_t count,
                                                std::string_view option);
// "x,y,z,roll,pitch,yaw" in metres and degrees.
[[nodiscard]] Pose parse_pose(std::string_view text, std::string_view option = "--pose");
[[nodiscard]] Vec6 parse_vec6(std::string_view text, std::string_view option);
[[nodiscard]] CableVector parse_cable_vector(std::string_view text, std::string_view option);
[[nodiscard]] KinematicModel parse_model(std::string_view text);

// Loads a cell file or a reference cell name ("romp", "rowc": deploy/cells/<name>.textproto
// next to the executable's install or source tree).
[[nodiscard]] CellModel load_cell_argument(const std::string& cell);

// JSON of Eigen values: vectors as lists, matrices as lists of rows.
[[nodiscard]] nlohmann::json to_json(const Eigen::Ref<const Eigen::MatrixXd>& matrix);
[[nodiscard]] nlohmann::json vector_json(const Eigen::Ref<const Eigen::VectorXd>& vector);
// Pose as [x, y, z, roll, pitch, yaw] in metres and degrees.
[[nodiscard]] nlohmann::json pose_json(const Pose& pose);

// Prints `value` indented to stdout.
void print_json(const nlohmann::json& value);

}  // namespace cdpr::tools
