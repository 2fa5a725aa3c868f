// Plate pick detection for the workspace check: which plate the magnets touch, the carried body
// against the plant's own rule for a centred plate, and a program that is feasible with the
// platform alone but not once it has picked plate M2 (615 kg) and climbs to z = 2.25 m.

#include <gtest/gtest.h>

#include <string>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"
#include "cdpr/trajectory/plate_contact.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

constexpr std::uint32_t kAllMagnets = 0x1F;

const Plate& plate_named(const CellModel& cell, const std::string& id) {
  for (const Plate& plate : cell.plates) {
    if (plate.id == id) return plate;
  }
  throw std::runtime_error("no plate " + id);
}

TEST(PlateContact, MagnetsOnThePlateTopFacePickIt) {
  const CellModel& cell = test::cell("romp");
  const Plate& m1 = plate_named(cell, "M1");
  // Magnet faces at z_p = -0.5 m: P at 0.5 m above the top face puts them on it.
  Pose pose{Vec3(m1.position.x(), m1.position.y(), m1.position.z() + 0.5), Mat3::Identity()};
  EXPECT_EQ(plate_in_contact(cell, pose, kAllMagnets, 0.005), 0);
  EXPECT_EQ(plate_in_contact(cell, pose, 0u, 0.005), -1) << "no magnet on: nothing picked";
  EXPECT_EQ(plate_in_contact(cell, pose, 0x1u, 0.005), 0) << "the centre magnet alone touches it";
  pose.position.z() += 0.2;
  EXPECT_EQ(plate_in_contact(cell, pose, kAllMagnets, 0.005), -1) << "20 cm above the plate";
  pose.position = Vec3(0.0, 0.0, m1.position.z() + 0.5);
  EXPECT_EQ(plate_in_contact(cell, pose, kAllMagnets, 0.005), -1) << "no plate at the centre";
}

TEST(PlateContact, CarriedBodyMatchesTheCentredPlateOfThePlant) {
  const CellModel& cell = test::cell("romp");
  const Plate& m2 = plate_named(cell, "M2");
  const Pose pose{Vec3(m2.position.x(), m2.position.y(), m2.position.z() + 0.5), Mat3::Identity()};
  const MassProperties body = carried_plate(m2, pose);
  // The plant's plate under the magnets (services/sim): top face on the magnet faces, centred.
  const double face_z = cell.magnets.front().position_platform.z();  // [m] F_p
  const Vec3 expected = Vec3(0.0, 0.0, face_z - 0.5 * m2.size.z()) + m2.center_of_mass_offset;
  EXPECT_DOUBLE_EQ(body.mass, m2.mass);
  EXPECT_NEAR((body.center_of_mass - expected).norm(), 0.0, 1e-12);
  // Inertia of the box about its centre (a, b, t its sides): I_xx + I_yy - I_zz = m t^2 / 6.
  const double t = m2.size.z();
  EXPECT_NEAR(body.inertia_at_com(0, 0) + body.inertia_at_com(1, 1) - body.inertia_at_com(2, 2), m2.mass * t * t / 6.0, 1e-9);
  // A rotated platform sees the same body in its own axes: the centre of mass rotates back.
  Pose turned = pose;
  turned.rotation = rotation_from_rpy(Vec3(0.0, 0.0, 0.5));
  const MassProperties seen = carried_plate(m2, turned);
  EXPECT_NEAR((turned.rotation * seen.center_of_mass - pose.rotation * body.center_of_mass).norm(), 0.0, 1e-12);
  EXPECT_NEAR((turned.rotation * seen.inertia_at_com * turned.rotation.transpose() - body.inertia_at_com).norm(), 0.0, 1e-9);
}

std::string pick_and_climb(bool with_magnets) {
  std::string text = "G21 G90 G61\nG1 X300 Y1400 Z1200 F15000\nG1 Z1000 F3000\n";
  if (with_magnets) text += "M64 P0\nM64 P1\nM64 P2\nM64 P3\nM64 P4\n";
  text += "G4 P1\nG1 Z1200 F3000\nG1 X0 Y-1000 Z2250 F6000\nM2\n";
  return text;
}

TEST(PlateContact, WorkspaceCheckCarriesThePickedPlate) {
  const CellModel& cell = test::cell("romp");
  const LoadedProgram empty = load_gcode_program(pick_and_climb(false), "climb.ngc", cell);
  EXPECT_TRUE(empty.ok()) << (empty.errors.empty() ? "" : empty.errors.front().to_string());
  const LoadedProgram loaded = load_gcode_program(pick_and_climb(true), "climb.ngc", cell);
  ASSERT_FALSE(loaded.ok()) << "366 kg + plate M2 (249 kg) cannot reach z = 2.25 m at x = 0, y = -1 m";
  ASSERT_FALSE(loaded.errors.empty());
  const std::string error = loaded.errors.front().to_string();
  EXPECT_EQ(error.rfind("climb.ngc:11:1: G1: pose (", 0), 0u) << error;
  EXPECT_NE(error.find("no feasible tension distribution"), std::string::npos) << error;
  EXPECT_NE(error.find("for 615 kg"), std::string::npos) << error;
}

TEST(PlateContact, BuiltinPickAndPlaceStaysFeasibleWithThePlates) {
  const CellModel& cell = test::cell("romp");
  const LoadedProgram program = load_builtin_program("romp-pick-place", cell);
  EXPECT_TRUE(program.ok()) << (program.errors.empty() ? "" : program.errors.front().to_string());
}

}  // namespace
}  // namespace cdpr
