#pragma once
// ROMP as described in docs/design/cells.md, filled in code so that the calibration tests do not
// depend on the cell file loader (and keep the exact spec values). The workspace box is not in
// docs/design/cells.md "ROMP": it is chosen to contain the seed's 30 calibration poses with a margin.

#include "cdpr/model/cell_model.hpp"

namespace cdpr::calibration::test {

inline CellModel romp_cell() {
  CellModel cell;
  cell.name = "romp";
  cell.kinematic_model = KinematicModel::kPulleys;
  cell.exit_points << 1.659, 1.350, -1.350, -1.659, -1.659, -1.350, 1.350, 1.659,
                      -2.850, -3.159, -3.159, -2.850, 2.850, 3.159, 3.159, 2.850,
                      3.221, 3.221, 3.221, 3.221, 3.221, 3.221, 3.221, 3.221;
  cell.anchors_platform << 0.760, -0.725, 0.725, -0.760, -0.760, 0.725, -0.725, 0.760,
                           0.725, -0.760, -0.760, 0.725, -0.725, 0.760, 0.760, -0.725,
                           0.450, -0.450, 0.450, -0.450, 0.450, -0.450, 0.450, -0.450;
  const double fc[8] = {0.27, 0.26, 0.29, 0.29, 0.29, 0.26, 0.35, 0.29};
  const double fv[8] = {0.0022, 0.0020, 0.0020, 0.0027, 0.0022, 0.0023, 0.0018, 0.0018};
  for (std::size_t i = 0; i < kCableCount; ++i) {
    cell.pulleys[i].swivel_axis = Vec3::UnitZ();
    cell.pulleys[i].reference_axis = Vec3::UnitX();
    cell.pulleys[i].radius = 0.075;
    cell.cables[i].young_modulus = 102.2e9;
    cell.cables[i].cross_section = 7.1675e-6;
    cell.cables[i].dead_length = 3.3;
    cell.drives[i].winch_radius = 0.060;
    cell.drives[i].gear_ratio = 40.0;
    cell.drives[i].torque_limit = 30.0;
    cell.drives[i].nominal_torque = 15.34;
    cell.drives[i].inertia = 0.01;
    cell.drives[i].coulomb_friction = fc[i];
    cell.drives[i].viscous_friction = fv[i];
  }
  cell.platform.mass = 366.0;
  cell.platform.center_of_mass = Vec3::Zero();
  cell.platform_size = Vec3(1.5, 1.5, 1.0);
  cell.tension.min = 50.0;
  cell.tension.max = 2667.0;
  cell.tension.slack_alarm = 50.0;
  cell.tension.trip = 5000.0;
  cell.workspace.min = Vec3(-1.2, -2.2, 0.3);
  cell.workspace.max = Vec3(1.2, 2.2, 2.6);
  cell.home.position = Vec3(0.0, -0.120, 1.5175);
  cell.calibration_tensions << 474, 538, 513, 483, 516, 501, 438, 522;
  cell.force_sensors.present = true;
  cell.force_sensors.noise_sigma = 5.0;
  return cell;
}

}  // namespace cdpr::calibration::test
