#include "cdpr/model/plate_poses.hpp"

namespace cdpr {

std::optional<PlateStand> plate_stand(const Plate& plate) {
  const double top = plate.position.z() - plate.size.z();  // [m] the stand's top: the plate's bottom face
  if (top <= 0.0) return std::nullopt;
  return PlateStand{Vec3(plate.position.x(), plate.position.y(), 0.5 * top), Vec3(plate.size.x(), plate.size.y(), top)};
}

PlatePoses::PlatePoses(const CellModel& cell) : cell_(&cell), plates_(cell.plates.size()), offsets_(cell.plates.size()) {
  for (std::size_t i = 0; i < cell.plates.size(); ++i) {
    const Plate& plate = cell.plates[i];
    plates_[i].pose.position = plate.position - Vec3(0.0, 0.0, plate.size.z() / 2.0);
  }
}

void PlatePoses::update(int attached, const std::optional<Pose>& platform) {
  for (std::size_t i = 0; i < plates_.size(); ++i) {
    PlatePose& plate = plates_[i];
    const bool held = static_cast<int>(i) == attached && platform.has_value();
    if (held && !plate.attached) {
      // Picked: just under the platform's bottom face, centred under P.
      offsets_[i] = Pose{};
      offsets_[i].position = Vec3(0.0, 0.0, -cell_->platform_size.z() / 2.0 - cell_->plates[i].size.z() / 2.0);
    }
    if (held) {
      plate.pose.position = platform->position + platform->rotation * offsets_[i].position;
      plate.pose.rotation = platform->rotation;
    }
    plate.attached = held;
  }
}

}  // namespace cdpr
