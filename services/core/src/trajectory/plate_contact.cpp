#include "cdpr/trajectory/plate_contact.hpp"

#include <cmath>

#include "cdpr/model/platform_dynamics.hpp"

namespace cdpr {

int plate_in_contact(const CellModel& cell, const Pose& pose, std::uint32_t magnets, double tolerance) {
  for (std::size_t p = 0; p < cell.plates.size(); ++p) {
    const Plate& plate = cell.plates[p];
    const Vec3 half = 0.5 * plate.size;
    for (std::size_t k = 0; k < cell.magnets.size() && k < 32; ++k) {
      if (((magnets >> k) & 1u) == 0u) continue;
      const Vec3 face = pose.position + pose.rotation * cell.magnets[k].position_platform;  // [m] F_b
      const Vec3 local = face - plate.position;  // plate top-face centre, axes of F_b
      if (std::abs(local.x()) <= half.x() && std::abs(local.y()) <= half.y() && std::abs(local.z()) <= tolerance) {
        return static_cast<int>(p);
      }
    }
  }
  return -1;
}

MassProperties carried_plate(const Plate& plate, const Pose& pose) {
  // Centre of mass at rest in F_b: below the top-face centre by half the thickness, plus the
  // plate's own offset (plate axes = F_b axes at rest).
  const Vec3 com_base = plate.position - Vec3(0.0, 0.0, 0.5 * plate.size.z()) + plate.center_of_mass_offset;
  MassProperties body;
  body.mass = plate.mass;
  body.center_of_mass = pose.rotation.transpose() * (com_base - pose.position);
  const Mat3 inertia_base = box_inertia(plate.mass, plate.size);
  body.inertia_at_com = pose.rotation.transpose() * inertia_base * pose.rotation;
  return body;
}

}  // namespace cdpr
