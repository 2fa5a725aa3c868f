// Tests of cdpr/runtime/config/cell_loader.hpp: the two reference cells load with the values of
// docs/design/cells.md (units converted), and every class of bad input is rejected with a message that
// names the file, the field and the value.

#include "cdpr/runtime/config/cell_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <string>

namespace cdpr::runtime {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::filesystem::path source_dir() { return std::filesystem::path(CDPR_SOURCE_DIR); }
std::filesystem::path cell_file(const std::string& name) {
  return source_dir() / "deploy" / "cells" / (name + ".textproto");
}
std::filesystem::path data_file(const std::string& name) {
  return source_dir() / "tests" / "data" / "cells" / name;
}

std::string read(const std::filesystem::path& path) {
  std::ifstream stream(path, std::ios::binary);
  EXPECT_TRUE(stream.good()) << path;
  std::ostringstream text;
  text << stream.rdbuf();
  return text.str();
}

const std::string& romp_text() {
  static const std::string text = read(cell_file("romp"));
  return text;
}
const std::string& rowc_text() {
  static const std::string text = read(cell_file("rowc"));
  return text;
}

// Replaces the only occurrence of `from` by `to`; fails the test if `from` is not there once.
std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "text to edit not found: " << from;
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "text to edit not unique: " << from;
  std::string result = text;
  result.replace(at, from.size(), to);
  return result;
}

// Removes the block that starts at `start` (e.g. `cables {\n  name: "C8"`) up to its matching
// closing brace and the end of that line.
std::string remove_block(const std::string& text, const std::string& start) {
  const auto at = text.find(start);
  EXPECT_NE(at, std::string::npos) << "block not found: " << start;
  if (at == std::string::npos) return text;
  int depth = 0;
  std::size_t k = text.find('{', at);
  for (; k < text.size(); ++k) {
    if (text[k] == '{') ++depth;
    if (text[k] == '}' && --depth == 0) break;
  }
  const auto end = text.find('\n', k);
  std::string result = text;
  result.erase(at, end - at + 1);
  return result;
}

// Parses `text`, expects a CellFileError whose message contains every one of `parts`.
void expect_rejected(const std::string& text, std::string_view origin,
                     std::initializer_list<std::string> parts) {
  try {
    (void)parse_cell_text(text, origin);
    ADD_FAILURE() << "accepted, expected an error containing: " << *parts.begin();
  } catch (const CellFileError& error) {
    const std::string message = error.what();
    for (const auto& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "message:\n"
                                                       << message << "\ndoes not contain:\n"
                                                       << part;
    }
  }
}

void expect_romp_rejected(const std::string& text, std::initializer_list<std::string> parts) {
  expect_rejected(text, "romp.textproto", parts);
}
void expect_rowc_rejected(const std::string& text, std::initializer_list<std::string> parts) {
  expect_rejected(text, "rowc.textproto", parts);
}

// ---------------------------------------------------------------------------------------------
// The reference cells
// ---------------------------------------------------------------------------------------------

TEST(CellLoader, RompLoadsWithTheSeedValues) {
  const CellModel cell = load_cell(cell_file("romp"));
  EXPECT_EQ(cell.name, "romp");
  EXPECT_EQ(cell.kinematic_model, KinematicModel::kPulleys);

  EXPECT_TRUE(cell.exit_points.col(2).isApprox(Vec3(-1.350, -3.159, 3.221)));
  EXPECT_TRUE(cell.exit_points.col(7).isApprox(Vec3(1.659, 2.850, 3.221)));
  EXPECT_TRUE(cell.anchors_platform.col(1).isApprox(Vec3(-0.725, -0.760, -0.450)));
  EXPECT_TRUE(cell.anchors_platform.col(6).isApprox(Vec3(-0.725, 0.760, 0.450)));

  for (int i = 0; i < kCableCount; ++i) {
    const auto& pulley = cell.pulleys[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(pulley.radius, 0.075);
    EXPECT_TRUE(pulley.swivel_axis.isApprox(Vec3::UnitZ()));
    // Reference axis: horizontal, unit, from A_i towards the frame's centre line x = y = 0.
    EXPECT_NEAR(pulley.reference_axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(pulley.reference_axis.dot(pulley.swivel_axis), 0.0, 1e-12);
    const Vec3 towards_centre(-cell.exit_points(0, i), -cell.exit_points(1, i), 0.0);
    EXPECT_TRUE(pulley.reference_axis.isApprox(towards_centre.normalized(), 1e-12)) << i;

    const auto& cable = cell.cables[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(cable.young_modulus, 102.2e9);
    EXPECT_DOUBLE_EQ(cable.cross_section, 7.1675e-6);
    EXPECT_DOUBLE_EQ(cable.dead_length, 10.0);
    EXPECT_DOUBLE_EQ(cable.damping, 250.0);

    const auto& drive = cell.drives[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(drive.winch_radius, 0.060);
    EXPECT_DOUBLE_EQ(drive.gear_ratio, 40.0);
    EXPECT_DOUBLE_EQ(drive.torque_limit, 30.0);
    EXPECT_DOUBLE_EQ(drive.nominal_torque, 15.34);
    EXPECT_NEAR(drive.nominal_speed, 2200.0 * 2.0 * std::numbers::pi / 60.0, 1e-9);  // 230.4 rad/s
    EXPECT_DOUBLE_EQ(drive.inertia, 0.01);
  }
  // Per-motor friction, seed table B.1.
  EXPECT_DOUBLE_EQ(cell.drives[0].coulomb_friction, 0.27);
  EXPECT_DOUBLE_EQ(cell.drives[6].coulomb_friction, 0.35);
  EXPECT_DOUBLE_EQ(cell.drives[3].viscous_friction, 0.0027);
  EXPECT_DOUBLE_EQ(cell.drives[7].viscous_friction, 0.0018);

  // Platform: 366 kg, inertia of the 1.5 x 1.5 x 1 m box.
  EXPECT_DOUBLE_EQ(cell.platform.mass, 366.0);
  EXPECT_TRUE(cell.platform.center_of_mass.isZero());
  EXPECT_NEAR(cell.platform.inertia_at_com(0, 0), 366.0 / 12.0 * (1.5 * 1.5 + 1.0), 1e-9);
  EXPECT_NEAR(cell.platform.inertia_at_com(1, 1), 366.0 / 12.0 * (1.5 * 1.5 + 1.0), 1e-9);
  EXPECT_NEAR(cell.platform.inertia_at_com(2, 2), 366.0 / 12.0 * (2 * 1.5 * 1.5), 1e-9);
  EXPECT_DOUBLE_EQ(cell.platform.inertia_at_com(0, 1), 0.0);
  EXPECT_TRUE(cell.platform_size.isApprox(Vec3(1.5, 1.5, 1.0)));

  ASSERT_EQ(cell.named_loads.size(), 4u);
  EXPECT_EQ(cell.named_loads[0].first, "MPNC");
  EXPECT_DOUBLE_EQ(cell.named_loads[0].second, 266.0);
  EXPECT_EQ(cell.named_loads[3].first, "MPM2");
  EXPECT_DOUBLE_EQ(cell.named_loads[3].second, 615.0);
  EXPECT_DOUBLE_EQ(cell.payload_limit, 800.0);

  EXPECT_DOUBLE_EQ(cell.tension.min, 50.0);
  EXPECT_DOUBLE_EQ(cell.tension.max, 2667.0);
  EXPECT_DOUBLE_EQ(cell.tension.trip, 5000.0);
  EXPECT_LE(cell.tension.slack_alarm, cell.tension.min);

  EXPECT_DOUBLE_EQ(cell.motion.linear_speed, 1.0);
  EXPECT_DOUBLE_EQ(cell.motion.linear_acceleration, 0.5);
  EXPECT_DOUBLE_EQ(cell.motion.linear_jerk, 1.0);
  EXPECT_NEAR(cell.motion.angular_speed, 30.0 * kDeg, 1e-12);
  EXPECT_EQ(cell.cleaning_motion.linear_speed, 0.0);  // unused on ROMP

  // Control: PC3-PD at 500 Hz, gains converted per degree -> per radian.
  EXPECT_DOUBLE_EQ(cell.control.rate, 500.0);
  EXPECT_EQ(cell.control.architecture, Architecture::kPC3);
  EXPECT_EQ(cell.control.controller, ControllerKind::kPD);
  EXPECT_NEAR(cell.control.pd.kp, 17.19, 0.005);
  EXPECT_NEAR(cell.control.pd.kp, 0.3 * 180.0 / std::numbers::pi, 1e-12);
  EXPECT_NEAR(cell.control.pd.kd, 0.03 * 180.0 / std::numbers::pi, 1e-12);
  EXPECT_DOUBLE_EQ(cell.control.sml.lambda, 0.15);
  EXPECT_DOUBLE_EQ(cell.control.sml.beta, 1.01);
  EXPECT_DOUBLE_EQ(cell.control.sml.eps_sigma, 4.0);
  EXPECT_DOUBLE_EQ(cell.control.sml.eps_sigma_dot, 80.0);
  EXPECT_DOUBLE_EQ(cell.control.sml.k1, 4.0);
  EXPECT_DOUBLE_EQ(cell.control.sml.k2, 2.0);
  EXPECT_GT(cell.control.sml.sigma_dot_filter_hz, 0.0);
  EXPECT_EQ(cell.control.tda.method, TdaMethod::kBarycenter);
  EXPECT_GT(cell.control.friction_sign_speed, 0.0);

  EXPECT_EQ(cell.estimation.model, KinematicModel::kPulleys);
  EXPECT_EQ(cell.estimation.source, TensionSource::kForceSensors);
  EXPECT_TRUE(cell.force_sensors.present);
  EXPECT_DOUBLE_EQ(cell.force_sensors.range, 25000.0);
  EXPECT_DOUBLE_EQ(cell.force_sensors.noise_sigma, 5.0);

  // Home and calibration.
  EXPECT_TRUE(cell.home.position.isApprox(Vec3(0.0, -0.120, 1.5175)));
  EXPECT_TRUE(cell.home.rotation.isApprox(Mat3::Identity()));
  CableVector pretension;
  pretension << 474, 538, 513, 483, 516, 501, 438, 522;
  EXPECT_EQ(cell.calibration_tensions, pretension);
  EXPECT_TRUE(cell.home_motor_angles.isZero());

  // Magnets, outputs, plates.
  ASSERT_EQ(cell.magnets.size(), 5u);
  for (const auto& magnet : cell.magnets) {
    EXPECT_DOUBLE_EQ(magnet.capacity, 147.0);
    EXPECT_DOUBLE_EQ(magnet.position_platform.z(), -0.5);  // bottom face
  }
  EXPECT_EQ(cell.magnet_outputs, (std::vector<int>{0, 1, 2, 3, 4}));
  ASSERT_EQ(cell.plates.size(), 2u);
  EXPECT_EQ(cell.plates[0].id, "M1");
  EXPECT_DOUBLE_EQ(cell.plates[0].mass, 122.0);
  EXPECT_EQ(cell.plates[1].id, "M2");
  EXPECT_DOUBLE_EQ(cell.plates[1].mass, 249.0);
  // MP + M2 picked centred under P: centre of mass about (0.09, 0.01) m in F_p.
  const Vec3 total_com = (cell.platform.mass * cell.platform.center_of_mass +
                          cell.plates[1].mass * cell.plates[1].center_of_mass_offset) /
                         (cell.platform.mass + cell.plates[1].mass);
  EXPECT_NEAR(cell.platform.mass + cell.plates[1].mass, 615.0, 1e-9);
  EXPECT_NEAR(total_com.x(), 0.09, 1e-4);
  EXPECT_NEAR(total_com.y(), 0.01, 1e-4);
  EXPECT_FALSE(cell.water_jet.present);
  EXPECT_EQ(cell.water_jet.output, -1);
  EXPECT_FALSE(cell.tool_axis.present);

  // Stops: 500 ms constant-jerk window, 10 m/s^3, 10 m/s^2.
  EXPECT_EQ(cell.stop.profile, StopProfileKind::kFixedWindow);
  EXPECT_DOUBLE_EQ(cell.stop.window, 0.5);
  EXPECT_DOUBLE_EQ(cell.stop.jerk_limit, 10.0);
  EXPECT_DOUBLE_EQ(cell.stop.deceleration_limit, 10.0);
  EXPECT_EQ(cell.stop.operator_stop, StopCategory::kSs1);
  EXPECT_EQ(cell.stop.default_category, StopCategory::kSto);
  ASSERT_FALSE(cell.stop.categories.empty());
  EXPECT_EQ(cell.stop.categories[0].first, "over_tension");
  EXPECT_EQ(cell.stop.categories[0].second, StopCategory::kSto);
  EXPECT_GE(cell.stop.safely_limited_speed, cell.motion.linear_speed);

  EXPECT_EQ(cell.simulation.substeps, 10);
  EXPECT_NEAR(cell.simulation.encoder_resolution, 2.0 * std::numbers::pi / 131072.0, 1e-15);
  EXPECT_EQ(cell.simulation.seed, 1u);

  // Camera under the platform looking down: camera z (forward) = -z_p.
  EXPECT_TRUE(cell.hmi.camera.rotation_platform.col(2).isApprox(-Vec3::UnitZ(), 1e-12));
  EXPECT_NEAR(cell.hmi.camera.vertical_fov, 60.0 * kDeg, 1e-12);
  EXPECT_FALSE(cell.hmi.allow_anonymous_viewers);
}

TEST(CellLoader, RowcLoadsWithTheSeedValues) {
  const CellModel cell = load_cell(cell_file("rowc"));
  EXPECT_EQ(cell.name, "rowc");
  EXPECT_EQ(cell.kinematic_model, KinematicModel::kPoints);
  EXPECT_TRUE(cell.exit_points.col(1).isApprox(Vec3(-0.08, 0.13, 0.44)));
  EXPECT_TRUE(cell.exit_points.col(4).isApprox(Vec3(3.41, 0.68, 2.71)));
  EXPECT_TRUE(cell.anchors_platform.col(2).isApprox(Vec3(-0.21, -0.19, 0.24)));
  for (std::size_t i = 0; i < kCableCount; ++i) {
    EXPECT_EQ(cell.pulleys[i].radius, 0.0);
    EXPECT_TRUE(cell.pulleys[i].reference_axis.isApprox(Vec3::UnitX()));  // default
    EXPECT_DOUBLE_EQ(cell.cables[i].young_modulus, 100e9);
    EXPECT_DOUBLE_EQ(cell.cables[i].cross_section, 0.81e-6);
    EXPECT_DOUBLE_EQ(cell.cables[i].dead_length, 2.0);
    EXPECT_DOUBLE_EQ(cell.drives[i].winch_radius, 0.040);
    EXPECT_DOUBLE_EQ(cell.drives[i].gear_ratio, 5.0);
    EXPECT_DOUBLE_EQ(cell.drives[i].nominal_torque, 2.6);
    EXPECT_DOUBLE_EQ(cell.drives[i].inertia, 5e-4);
    EXPECT_DOUBLE_EQ(cell.drives[i].coulomb_friction, 0.05);    // drive_type default
    EXPECT_DOUBLE_EQ(cell.drives[i].viscous_friction, 0.0005);  // drive_type default
  }
  EXPECT_DOUBLE_EQ(cell.platform.mass, 14.0);
  EXPECT_NEAR(cell.platform.inertia_at_com(0, 0), 14.0 / 12.0 * (0.38 * 0.38 + 0.48 * 0.48), 1e-12);

  EXPECT_DOUBLE_EQ(cell.tension.min, 10.0);
  EXPECT_DOUBLE_EQ(cell.tension.max, 150.0);
  EXPECT_DOUBLE_EQ(cell.tension.stop_reserve, 7.0);
  EXPECT_DOUBLE_EQ(cell.tension.distribution_min(), 17.0);
  EXPECT_DOUBLE_EQ(cell.tension.distribution_max(), 143.0);
  EXPECT_DOUBLE_EQ(cell.motion.linear_speed, 0.9);
  EXPECT_DOUBLE_EQ(cell.cleaning_motion.linear_speed, 0.1);
  EXPECT_DOUBLE_EQ(cell.cleaning_motion.linear_acceleration, 0.2);

  // TC2-PD with SOTDA, nu = 0.9, stiffness along y, probe wrench = water-jet reaction.
  EXPECT_EQ(cell.control.architecture, Architecture::kTC2);
  EXPECT_EQ(cell.control.controller, ControllerKind::kPD);
  EXPECT_NEAR(cell.control.pd.kp, 0.008 / kDeg, 1e-12);  // 0.4584 N·m/rad
  EXPECT_NEAR(cell.control.pd.kd, 0.0012 / kDeg, 1e-12);
  EXPECT_EQ(cell.control.tda.method, TdaMethod::kStiffnessOriented);
  EXPECT_EQ(cell.control.tda.selection, SotdaSelection::kCorners);
  EXPECT_EQ(cell.control.tda.grid_resolution, 100);
  EXPECT_DOUBLE_EQ(cell.control.tda.nu, 0.9);
  EXPECT_TRUE(cell.control.tda.disturbance_direction.isApprox(Vec3::UnitY()));
  Wrench jet;
  jet << 0, 30, 0, 0, 0, 0;
  EXPECT_EQ(cell.control.tda.probe_wrench, jet);

  EXPECT_EQ(cell.estimation.source, TensionSource::kMotorTorques);
  EXPECT_FALSE(cell.force_sensors.present);

  EXPECT_TRUE(cell.home.position.isApprox(Vec3(1.5, 0.35, 0.59)));
  EXPECT_TRUE(cell.home.rotation.isApprox(Mat3::Identity()));
  EXPECT_TRUE((cell.calibration_tensions.array() >= cell.tension.min).all());
  EXPECT_TRUE((cell.calibration_tensions.array() <= cell.tension.max).all());

  EXPECT_TRUE(cell.water_jet.present);
  EXPECT_DOUBLE_EQ(cell.water_jet.pressure, 3e5);
  EXPECT_EQ(cell.water_jet.reaction, jet);
  EXPECT_EQ(cell.water_jet.output, 0);
  EXPECT_TRUE(cell.magnets.empty());
  EXPECT_TRUE(cell.magnet_outputs.empty());
  EXPECT_TRUE(cell.tool_axis.present);
  EXPECT_TRUE(cell.tool_axis.direction_platform.isApprox(-Vec3::UnitY()));
  EXPECT_DOUBLE_EQ(cell.tool_axis.stroke, 0.9);

  EXPECT_EQ(cell.stop.profile, StopProfileKind::kTimeOptimal);
  // Camera looks along the tool axis (-y_p), image up = +z_p (camera y is down).
  EXPECT_TRUE(cell.hmi.camera.rotation_platform.col(2).isApprox(-Vec3::UnitY(), 1e-12));
  EXPECT_TRUE(cell.hmi.camera.rotation_platform.col(1).isApprox(-Vec3::UnitZ(), 1e-12));
}

TEST(CellLoader, BothCellsHaveTheirHomeInsideTheWorkspace) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel cell = load_cell(cell_file(name));
    EXPECT_TRUE((cell.home.position.array() > cell.workspace.min.array()).all()) << name;
    EXPECT_TRUE((cell.home.position.array() < cell.workspace.max.array()).all()) << name;
  }
}

TEST(CellLoader, DirectionsAreNormalised) {
  const CellModel cell =
      parse_cell_text(edit(rowc_text(), "disturbance_direction { x: 0 y: 1 z: 0 }",
                           "disturbance_direction { x: 0 y: 2.5 z: 0 }"),
                      "rowc.textproto");
  EXPECT_TRUE(cell.control.tda.disturbance_direction.isApprox(Vec3::UnitY(), 1e-15));
}

TEST(CellLoader, AnExplicitInertiaTensorIsUsed) {
  const CellModel cell =
      parse_cell_text(edit(romp_text(), "inertia_box_m { x: 1.5 y: 1.5 z: 1.0 }",
                           "inertia_kg_m2 { ixx: 100 iyy: 110 izz: 140 ixy: 1 ixz: 0 iyz: -2 }"),
                      "romp.textproto");
  EXPECT_DOUBLE_EQ(cell.platform.inertia_at_com(1, 1), 110.0);
  EXPECT_DOUBLE_EQ(cell.platform.inertia_at_com(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(cell.platform.inertia_at_com(2, 1), -2.0);
}

// ---------------------------------------------------------------------------------------------
// Bad input: structure and syntax
// ---------------------------------------------------------------------------------------------

TEST(CellLoaderRejects, SevenCables) {
  expect_romp_rejected(remove_block(romp_text(), "cables {\n  name: \"C8\""),
                       {"romp.textproto: cables: 7 entries given, 8 required"});
}

TEST(CellLoaderRejects, NineCables) {
  const std::string extra =
      "cables { name: \"C9\" exit_point_m { x: 0 y: 0 z: 3 } anchor_platform_m { x: 0 y: 0 z: 0 } "
      "coulomb_friction_nm: 0.3 viscous_friction_nm_s_per_rad: 0.002 }\n";
  expect_romp_rejected(romp_text() + extra,
                       {"romp.textproto: cables: 9 entries given, 8 required"});
}

TEST(CellLoaderRejects, SyntaxErrorWithLineAndColumn) {
  const std::string text =
      edit(romp_text(), "young_modulus_pa: 102.2e9", "young_modulus_pa 102.2e9");
  // Expected location: the line of the edit, the column of the value (both 1-based).
  const auto at = text.find("young_modulus_pa 102.2e9");
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
  const auto line_start = text.rfind('\n', at) + 1;
  const auto column = at - line_start + std::string("young_modulus_pa ").size() + 1;
  expect_romp_rejected(
      text, {"romp.textproto:" + std::to_string(line) + ":" + std::to_string(column) + ":"});
}

TEST(CellLoaderRejects, UnbalancedBraceFromAFile) {
  try {
    (void)load_cell(data_file("syntax_error.textproto"));
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("syntax_error.textproto:9:1:"), std::string::npos) << message;
  }
}

TEST(CellLoaderRejects, UnknownFieldWithLineAndColumn) {
  try {
    (void)load_cell(data_file("unknown_field.textproto"));
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("unknown_field.textproto:5:3:"), std::string::npos) << message;
    EXPECT_NE(message.find("young_modulus_gpa"), std::string::npos) << message;
  }
}

TEST(CellLoaderRejects, AnEmptyFileListsEveryMissingBlock) {
  try {
    (void)load_cell(data_file("empty.textproto"));
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    const std::string message = error.what();
    for (const char* field : {"format_version",
                              "name",
                              "kinematic_model",
                              "cable_type",
                              "pulley_type",
                              "drive_type",
                              "platform",
                              "payload_limit_kg",
                              "tension",
                              "motion",
                              "workspace",
                              "control",
                              "estimation",
                              "force_sensors",
                              "home",
                              "water_jet",
                              "tool_axis",
                              "stops",
                              "simulation",
                              "hmi"}) {
      EXPECT_NE(message.find(std::string("empty.textproto: ") + field + ": missing (required)"),
                std::string::npos)
          << field << "\n"
          << message;
    }
    EXPECT_NE(message.find("cables: 0 entries given, 8 required"), std::string::npos);
    EXPECT_GT(error.problems().size(), 20u);
  }
}

TEST(CellLoaderRejects, AMissingFileNamesThePath) {
  try {
    (void)load_cell(data_file("does_not_exist.textproto"));
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    EXPECT_NE(std::string(error.what()).find("does_not_exist.textproto: cannot read"),
              std::string::npos)
        << error.what();
  }
}

TEST(CellLoaderRejects, UnknownEnumNameAtItsLineAndColumn) {
  const std::string text = edit(romp_text(), "ARCHITECTURE_PC3", "ARCHITECTURE_PC9");
  const auto at = text.find("ARCHITECTURE_PC9");
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
  const auto column = at - (text.rfind('\n', at) + 1) + 1;
  expect_romp_rejected(text,
                       {"romp.textproto:" + std::to_string(line) + ":" + std::to_string(column) +
                        ": Unknown enumeration value of "
                        "\"ARCHITECTURE_PC9\" for field \"architecture\""});
}

TEST(CellLoaderRejects, UnknownEnumNumber) {
  expect_romp_rejected(
      edit(romp_text(), "architecture: ARCHITECTURE_PC3", "architecture: 42"),
      {"romp.textproto: control.architecture = 42, expected one of ARCHITECTURE_PC1, "
       "ARCHITECTURE_PC2, ARCHITECTURE_PC2_PLUS, ARCHITECTURE_PC3"});
}

TEST(CellLoaderRejects, AnUnphysicalInertiaTensor) {
  expect_romp_rejected(
      edit(romp_text(), "inertia_box_m { x: 1.5 y: 1.5 z: 1.0 }",
           "inertia_kg_m2 { ixx: 10 iyy: 10 izz: 40 ixy: 0 ixz: 0 iyz: 0 }"),
      {"romp.textproto: platform.inertia_kg_m2 has principal moments (10, 10, 40) kg·m^2, "
       "expected a physical inertia"});
}

TEST(CellLoaderRejects, WrongFormatVersion) {
  expect_romp_rejected(edit(romp_text(), "format_version: 1", "format_version: 2"),
                       {"romp.textproto: format_version = 2, expected 1"});
}

// ---------------------------------------------------------------------------------------------
// Bad input: missing fields
// ---------------------------------------------------------------------------------------------

TEST(CellLoaderRejects, MissingScalar) {
  expect_romp_rejected(
      edit(romp_text(), "  cross_section_m2: 7.1675e-6      # seed, table 1.2\n", ""),
      {"romp.textproto: cable_type.cross_section_m2: missing (required)"});
}

TEST(CellLoaderRejects, MissingBlock) {
  expect_romp_rejected(remove_block(romp_text(), "stops {"),
                       {"romp.textproto: stops: missing (required)"});
}

TEST(CellLoaderRejects, MissingEnum) {
  expect_romp_rejected(
      edit(romp_text(), "  architecture: ARCHITECTURE_PC3 ", "  # no architecture "),
      {"romp.textproto: control.architecture: missing (required), expected one of "
       "ARCHITECTURE_PC1"});
}

TEST(CellLoaderRejects, MissingVectorComponent) {
  expect_romp_rejected(edit(romp_text(), "exit_point_m { x: -1.659 y: 2.850 z: 3.221 }",
                            "exit_point_m { x: -1.659 z: 3.221 }"),
                       {"romp.textproto: cables[4].exit_point_m.y: missing (required)"});
}

TEST(CellLoaderRejects, MissingFrictionWithoutADefault) {
  expect_romp_rejected(edit(romp_text(), "  coulomb_friction_nm: 0.35\n", ""),
                       {"romp.textproto: cables[6].coulomb_friction_nm: missing (required), and "
                        "drive_type.coulomb_friction_nm is not given"});
}

TEST(CellLoaderRejects, MissingSotdaParameters) {
  expect_rowc_rejected(
      edit(rowc_text(), "    nu: 0.9                                 # seed\n", ""),
      {"rowc.textproto: control.tda.nu: missing (required), control.tda.method is "
       "TDA_METHOD_STIFFNESS_ORIENTED"});
}

TEST(CellLoaderRejects, MissingPdGainsForAPdController) {
  expect_rowc_rejected(remove_block(rowc_text(), "  pd {"),
                       {"rowc.textproto: control.pd: missing (required)"});
}

TEST(CellLoaderRejects, MissingOutputsForMagnets) {
  expect_romp_rejected(remove_block(romp_text(), "outputs {"),
                       {"romp.textproto: outputs: missing (required)"});
}

TEST(CellLoaderRejects, WrongNumberOfPretensions) {
  expect_romp_rejected(edit(romp_text(), "[474, 538, 513, 483, 516, 501, 438, 522]",
                            "[474, 538, 513, 483, 516, 501, 438]"),
                       {"romp.textproto: home.calibration_tensions_n: 7 values given, 8 required"});
}

// ---------------------------------------------------------------------------------------------
// Bad input: ranges
// ---------------------------------------------------------------------------------------------

TEST(CellLoaderRejects, NegativeYoungModulus) {
  expect_romp_rejected(edit(romp_text(), "young_modulus_pa: 102.2e9", "young_modulus_pa: -1e9"),
                       {"romp.textproto: cable_type.young_modulus_pa = -1e+09, expected > 0"});
}

TEST(CellLoaderRejects, NotANumber) {
  expect_romp_rejected(edit(romp_text(), "young_modulus_pa: 102.2e9", "young_modulus_pa: nan"),
                       {"romp.textproto: cable_type.young_modulus_pa = nan, expected > 0"});
}

TEST(CellLoaderRejects, NegativeMass) {
  expect_romp_rejected(edit(romp_text(), "\n  mass_kg: 366", "\n  mass_kg: -366"),
                       {"romp.textproto: platform.mass_kg = -366, expected > 0"});
}

TEST(CellLoaderRejects, ZeroGearRatio) {
  expect_romp_rejected(edit(romp_text(), "gear_ratio: 40", "gear_ratio: 0"),
                       {"romp.textproto: drive_type.gear_ratio = 0, expected > 0"});
}

TEST(CellLoaderRejects, NuOutOfRange) {
  expect_rowc_rejected(edit(rowc_text(), "nu: 0.9", "nu: 1.0"),
                       {"rowc.textproto: control.tda.nu = 1, expected in [0, 1)"});
  expect_rowc_rejected(edit(rowc_text(), "nu: 0.9", "nu: -0.1"),
                       {"rowc.textproto: control.tda.nu = -0.1, expected in [0, 1)"});
}

TEST(CellLoaderRejects, RateOutOfRange) {
  expect_romp_rejected(edit(romp_text(), "rate_hz: 500", "rate_hz: 5000"),
                       {"romp.textproto: control.rate_hz = 5000, expected in (0, 2000]"});
  expect_romp_rejected(edit(romp_text(), "rate_hz: 500", "rate_hz: 0"),
                       {"romp.textproto: control.rate_hz = 0, expected in (0, 2000]"});
}

TEST(CellLoaderRejects, FilterAboveNyquist) {
  expect_romp_rejected(edit(romp_text(), "filter_cutoff_hz: 1.0", "filter_cutoff_hz: 300"),
                       {"romp.textproto: estimation.filter_cutoff_hz = 300, expected in (0, 250)"});
}

TEST(CellLoaderRejects, MinTensionNotBelowMax) {
  expect_romp_rejected(
      edit(romp_text(), "min_n: 50 ", "min_n: 3000 "),
      {"romp.textproto: tension.min_n = 3000 is not below tension.max_n = 2667, expected min_n < "
       "max_n"});
  expect_romp_rejected(edit(romp_text(), "min_n: 50 ", "min_n: 2667 "),
                       {"tension.min_n = 2667 is not below tension.max_n = 2667"});
}

TEST(CellLoaderRejects, MaxTensionNotBelowTrip) {
  expect_romp_rejected(edit(romp_text(), "trip_n: 5000", "trip_n: 2000"),
                       {"romp.textproto: tension.max_n = 2667 is not below tension.trip_n = 2000"});
}

TEST(CellLoader, TheStopReserveIsOptional) {
  const CellModel romp = load_cell(cell_file("romp"));
  EXPECT_DOUBLE_EQ(romp.tension.stop_reserve, 0.0);
  EXPECT_DOUBLE_EQ(romp.tension.distribution_min(), romp.tension.min);
  EXPECT_DOUBLE_EQ(romp.tension.distribution_max(), romp.tension.max);
}

TEST(CellLoaderRejects, AStopReserveThatLeavesNoTensionRange) {
  expect_rowc_rejected(edit(rowc_text(), "stop_reserve_n: 7 ", "stop_reserve_n: 70 "),
                       {"rowc.textproto: tension.stop_reserve_n = 70 leaves no tension range: expected "
                        "stop_reserve_n < (max_n - min_n) / 2 = 70"});
  expect_rowc_rejected(edit(rowc_text(), "stop_reserve_n: 7 ", "stop_reserve_n: -1 "),
                       {"rowc.textproto: tension.stop_reserve_n = -1"});
}

TEST(CellLoaderRejects, SlackAlarmAboveMinimum) {
  expect_romp_rejected(edit(romp_text(), "slack_alarm_n: 25", "slack_alarm_n: 60"),
                       {"romp.textproto: tension.slack_alarm_n = 60 is above tension.min_n = 50"});
}

TEST(CellLoaderRejects, WaterJetRampOutOfRange) {
  expect_rowc_rejected(edit(rowc_text(), "ramp_s: 0.5", "ramp_s: -0.1"),
                       {"rowc.textproto: water_jet.ramp_s = -0.1", "expected"});
}

TEST(CellLoader, WaterJetRampOfRowc) {
  EXPECT_DOUBLE_EQ(load_cell(cell_file("rowc")).water_jet.ramp, 0.5);  // [s]
}

TEST(CellLoaderRejects, SmlGainsOutOfOrder) {
  expect_romp_rejected(edit(romp_text(), "k2: 2 ", "k2: 5 "),
                       {"romp.textproto: control.sml.k1 = 4 is not above control.sml.k2 = 5, "
                        "expected K1 > K2 > 0"});
}

TEST(CellLoaderRejects, OutputOutOfRange) {
  expect_romp_rejected(edit(romp_text(), "magnet: [0, 1, 2, 3, 4]", "magnet: [0, 1, 2, 3, 64]"),
                       {"romp.textproto: outputs.magnet[4] = 64, expected in [0, 63]"});
}

// ---------------------------------------------------------------------------------------------
// Bad input: vectors and geometry
// ---------------------------------------------------------------------------------------------

TEST(CellLoaderRejects, ZeroSwivelAxis) {
  expect_romp_rejected(
      edit(romp_text(), "swivel_axis { x: 0 y: 0 z: 1 }", "swivel_axis { x: 0 y: 0 z: 0 }"),
      {"romp.textproto: pulley_type.swivel_axis = (0, 0, 0) is a zero vector, expected a "
       "direction"});
}

TEST(CellLoaderRejects, ReferenceAxisNotPerpendicularToTheSwivelAxis) {
  expect_romp_rejected(edit(romp_text(), "reference_axis { x: -1.659 y: 2.850 z: 0 }",
                            "reference_axis { x: -1.659 y: 2.850 z: 1 }"),
                       {"romp.textproto: cables[0].pulley.reference_axis = (",
                        "is not perpendicular to the swivel "
                        "axis (0, 0, 1) of cable C1"});
}

TEST(CellLoaderRejects, PulleyRadiusLargerThanTheDistanceToTheAnchorAtHome) {
  const std::string text = edit(romp_text(), "pulley { reference_axis { x: 1.659 y: 2.850 z: 0 } }",
                                "pulley { radius_m: 5 reference_axis { x: 1.659 y: 2.850 z: 0 } }");
  // Cable C4 (cables[3]) at home: A4 = (-1.659, -2.85, 3.221), B4 = (-0.76, 0.605, 1.0675).
  const double distance =
      (Vec3(-0.760, -0.120 + 0.725, 1.5175 - 0.450) - Vec3(-1.659, -2.850, 3.221)).norm();
  std::ostringstream expected;
  expected << "romp.textproto: cables[3].pulley.radius_m = 5 is larger than the distance "
           << distance;
  expect_romp_rejected(text,
                       {expected.str().substr(0, 80), "cable C4 (cables[3]) at the home pose"});
}

TEST(CellLoaderRejects, SharedPulleyRadiusLargerThanTheDistanceNamesEveryCable) {
  try {
    (void)parse_cell_text(edit(romp_text(), "radius_m: 0.075", "radius_m: 4"), "romp.textproto");
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    EXPECT_EQ(error.problems().size(), 8u) << error.what();
    EXPECT_NE(std::string(error.what())
                  .find("romp.textproto: pulley_type.radius_m = 4 is larger "
                        "than the distance"),
              std::string::npos)
        << error.what();
  }
}

TEST(CellLoaderRejects, AnchorInsideTheSheave) {
  // A radius just below the straight distance leaves the anchor inside the sheave circle.
  const std::string text =
      edit(romp_text(), "pulley { reference_axis { x: 1.659 y: 2.850 z: 0 } }",
           "pulley { radius_m: 3.5 reference_axis { x: 1.659 y: 2.850 z: 0 } }");
  expect_romp_rejected(text, {"romp.textproto: cables[3].pulley.radius_m = 3.5 puts the anchor of "
                              "cable C4 (cables[3]) inside the sheave at the home pose"});
}

TEST(CellLoaderRejects, CoincidentExitPoints) {
  expect_romp_rejected(
      edit(romp_text(), "exit_point_m { x: 1.350 y: -3.159 z: 3.221 }",
           "exit_point_m { x: 1.659 y: -2.850 z: 3.221 }"),
      {"romp.textproto: cables[1].exit_point_m = (1.659, -2.85, 3.221) coincides with the exit "
       "point of cable C1 (cables[0]), expected distinct exit points"});
}

TEST(CellLoaderRejects, DuplicateCableNames) {
  expect_romp_rejected(edit(romp_text(), "name: \"C2\"", "name: \"C1\""),
                       {"romp.textproto: cables[1].name = \"C1\" is used by another cable"});
}

TEST(CellLoaderRejects, HomeOutsideTheWorkspace) {
  expect_rowc_rejected(
      edit(rowc_text(), "z_m: 0.59", "z_m: 2.5"),
      {"rowc.textproto: home.pose: position (1.5, 0.35, 2.5) m is outside the workspace box "
       "(0.6, 0.25, 0.55) .. (2.4, 0.45, 1.8) m, expected inside"});
}

TEST(CellLoaderRejects, WorkspaceOutsideTheFrame) {
  expect_romp_rejected(
      edit(romp_text(), "max_m { x: 1.0 y: 2.0 z: 2.4 }", "max_m { x: 1.0 y: 3.5 z: 4 }"),
      {"romp.textproto: workspace.max_m.y = 3.5 is outside the frame, the exit points span y in "
       "[-3.159, 3.159] m",
       "romp.textproto: workspace.max_m.z = 4 is above the highest exit point z = 3.221 m"});
}

TEST(CellLoaderRejects, EmptyWorkspaceBox) {
  expect_romp_rejected(
      edit(romp_text(), "min_m { x: -1.0 y: -2.0 z: 0.5 }", "min_m { x: -1.0 y: -2.0 z: 2.4 }"),
      {"romp.textproto: workspace.min_m.z = 2.4 is not below workspace.max_m.z = 2.4, expected "
       "min < max"});
}

TEST(CellLoaderRejects, MaximumTensionAboveTheMotorTorque) {
  expect_romp_rejected(edit(romp_text(), "torque_limit_nm: 30", "torque_limit_nm: 3"),
                       {"romp.textproto: tension.max_n = 2667 needs 4.0005 N·m per motor",
                        "above drive_type.torque_limit_nm = 3"});
}

// ---------------------------------------------------------------------------------------------
// Bad input: consistency of peripherals and architecture
// ---------------------------------------------------------------------------------------------

TEST(CellLoaderRejects, DuplicateMagnetOutputs) {
  expect_romp_rejected(edit(romp_text(), "magnet: [0, 1, 2, 3, 4]", "magnet: [0, 1, 2, 3, 3]"),
                       {"romp.textproto: outputs.magnet[4] = 3 is already used by "
                        "outputs.magnet[3], expected distinct outputs"});
}

TEST(CellLoaderRejects, MagnetOutputCountMismatch) {
  expect_romp_rejected(edit(romp_text(), "magnet: [0, 1, 2, 3, 4]", "magnet: [0, 1, 2, 3]"),
                       {"romp.textproto: outputs.magnet: 4 entries given, 5 required"});
}

TEST(CellLoaderRejects, DuplicatePlateIds) {
  expect_romp_rejected(edit(romp_text(), "id: \"M2\"", "id: \"M1\""),
                       {"romp.textproto: plates[1].id = \"M1\" is used by another plate"});
}

TEST(CellLoaderRejects, LoadAbovePayloadLimit) {
  expect_romp_rejected(
      edit(romp_text(), "loads { name: \"MPM2\" total_mass_kg: 615 }",
           "loads { name: \"MPM2\" total_mass_kg: 915 }"),
      {"romp.textproto: loads[3].total_mass_kg = 915 (MPM2) is above payload_limit_kg = 800"});
}

TEST(CellLoaderRejects, NegativeLoadMass) {
  expect_romp_rejected(edit(romp_text(), "total_mass_kg: 266", "total_mass_kg: -1"),
                       {"romp.textproto: loads[0].total_mass_kg = -1, expected > 0"});
}

TEST(CellLoaderRejects, ForceSensorSourceWithoutSensors) {
  expect_rowc_rejected(
      edit(rowc_text(), "TENSION_SOURCE_MOTOR_TORQUES", "TENSION_SOURCE_FORCE_SENSORS"),
      {"rowc.textproto: estimation.tension_source = TENSION_SOURCE_FORCE_SENSORS, but "
       "force_sensors.present is false"});
}

TEST(CellLoaderRejects, ElongationCompensationWithoutSensors) {
  expect_rowc_rejected(edit(rowc_text(), "ARCHITECTURE_TC2", "ARCHITECTURE_PCE"),
                       {"rowc.textproto: control.architecture = ARCHITECTURE_PCE needs measured "
                        "tensions"});
}

TEST(CellLoaderRejects, UnboundedDistributionInATensionLoop) {
  expect_rowc_rejected(edit(rowc_text(), "method: TDA_METHOD_STIFFNESS_ORIENTED",
                            "method: TDA_METHOD_PSEUDO_INVERSE"),
                       {"rowc.textproto: control.tda.method = TDA_METHOD_PSEUDO_INVERSE ignores "
                        "the tension bounds"});
}

TEST(CellLoaderRejects, SafelyLimitedSpeedBelowTheSpeedLimit) {
  expect_romp_rejected(
      edit(romp_text(), "safely_limited_speed_m_s: 1.2", "safely_limited_speed_m_s: 0.8"),
      {"romp.textproto: stops.safely_limited_speed_m_s = 0.8 is below motion.linear_speed_m_s = "
       "1"});
}

TEST(CellLoaderRejects, CleaningFasterThanTheMachine) {
  expect_rowc_rejected(edit(rowc_text(), "linear_speed_m_s: 0.1 ", "linear_speed_m_s: 1.5 "),
                       {"rowc.textproto: cleaning_motion.linear_speed_m_s = 1.5 is above "
                        "motion.linear_speed_m_s = 0.9"});
}

TEST(CellLoaderRejects, EveryProblemIsReportedAtOnce) {
  std::string text = edit(romp_text(), "young_modulus_pa: 102.2e9", "young_modulus_pa: -1e9");
  text = edit(text, "gear_ratio: 40", "gear_ratio: -40");
  try {
    (void)parse_cell_text(text, "romp.textproto");
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    ASSERT_EQ(error.problems().size(), 2u) << error.what();
    EXPECT_EQ(error.problems()[0],
              "romp.textproto: cable_type.young_modulus_pa = -1e+09, expected > 0");
    EXPECT_EQ(error.problems()[1], "romp.textproto: drive_type.gear_ratio = -40, expected > 0");
  }
}


// ---------------------------------------------------------------------------------------------
// Work offsets (G-code G55 .. per work piece)
// ---------------------------------------------------------------------------------------------

TEST(CellLoader, WorkOffsetsOnePerPaneAndPerStand) {
  const CellModel rowc = load_cell(cell_file("rowc"));
  ASSERT_EQ(rowc.work_offsets.size(), 3u);
  EXPECT_EQ(rowc.work_offsets[0].system, 2);  // G55
  EXPECT_EQ(rowc.work_offsets[0].work_piece, "pane 1");
  EXPECT_EQ(rowc.work_offsets[2].system, 4);  // G57
  EXPECT_NEAR(rowc.work_offsets[1].origin.x(), 1.3, 1e-12);
  EXPECT_NEAR(rowc.work_offsets[1].origin.z(), 0.7, 1e-12);
  const CellModel romp = load_cell(cell_file("romp"));
  ASSERT_EQ(romp.work_offsets.size(), 2u);
  EXPECT_EQ(romp.work_offsets[1].work_piece, "stand 2");
  EXPECT_EQ(romp.work_offsets[1].system, 3);  // G56
  EXPECT_NEAR(romp.work_offsets[1].origin.y(), 1.4, 1e-12);
  EXPECT_DOUBLE_EQ(romp.work_offsets[1].rotation, 0.0);
  // The rotation is read in degrees.
  const std::string rotated = edit(romp_text(), "work_piece: \"stand 2\" origin_m { x: 0.3 y: 1.4 z: 0.5 } rotation_deg: 0",
                                   "work_piece: \"stand 2\" origin_m { x: 0.3 y: 1.4 z: 0.5 } rotation_deg: 30");
  EXPECT_NEAR(parse_cell_text(rotated, "romp.textproto").work_offsets[1].rotation, 30.0 * kDeg, 1e-12);
}

TEST(CellLoaderRejects, WorkOffsetUnknownSystem) {
  expect_rowc_rejected(edit(rowc_text(), "system: \"G57\"", "system: \"G60\""),
                       {"rowc.textproto: work_offsets[2].system = \"G60\", expected one of G54 G55 G56 "
                        "G57 G58 G59 G59.1 G59.2 G59.3"});
}

TEST(CellLoaderRejects, WorkOffsetSystemTwice) {
  expect_rowc_rejected(edit(rowc_text(), "system: \"G57\"", "system: \"G55\""),
                       {"rowc.textproto: work_offsets[2].system = \"G55\" is used by another work offset"});
}

TEST(CellLoaderRejects, WorkOffsetWorkPieceTwice) {
  expect_romp_rejected(edit(romp_text(), "work_piece: \"stand 2\"", "work_piece: \"stand 1\""),
                       {"romp.textproto: work_offsets[1].work_piece = \"stand 1\" is used by another work offset"});
}

TEST(CellLoaderRejects, WorkOffsetRotationOutOfRange) {
  expect_romp_rejected(edit(romp_text(), "z: 0.5 } rotation_deg: 0 }\nwork_offsets { system: \"G56\"",
                            "z: 0.5 } rotation_deg: 400 }\nwork_offsets { system: \"G56\""),
                       {"romp.textproto: work_offsets[0].rotation_deg = 400, expected in [-360, 360]"});
}

TEST(CellLoaderRejects, WorkOffsetOriginOutsideTheWorkspace) {
  expect_rowc_rejected(edit(rowc_text(), "origin_m { x: 1.8 y: 0.35 z: 0.7 }", "origin_m { x: 2.8 y: 0.35 z: 0.7 }"),
                       {"rowc.textproto: work_offsets[2].origin_m = (2.8, 0.35, 0.7) (pane 3) is outside the "
                        "workspace box (0.6, 0.25, 0.55) .. (2.4, 0.45, 1.8) m, expected inside"});
}

TEST(CellLoaderRejects, WorkOffsetWithoutOrigin) {
  expect_romp_rejected(edit(romp_text(), "work_piece: \"stand 1\" origin_m { x: -0.3 y: -1.4 z: 0.5 } ",
                            "work_piece: \"stand 1\" "),
                       {"romp.textproto: work_offsets[0].origin_m: missing"});
}

}  // namespace
}  // namespace cdpr::runtime
