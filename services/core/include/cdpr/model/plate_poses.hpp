#pragma once
// PlatePoses: where the cell's plates are, for the displays (the gateway's scene and snapshot,
// the recorder's scene). Input: which plate the magnets hold (SimTruth.attached_plate_id, the
// part tracker's picks) and the platform pose; no DDS, no clock.
//   - at rest: the plate lies at its rest position of the cell file (Plate::position is the
//     centre of its top face; the pose here is the plate centre);
//   - held: picked up, it hangs under the platform's bottom face, centred under P, and moves with
//     the platform;
//   - let go: it stays where it was released.
// The stand a plate rests on (plate_stand) is the plate's footprint from the floor to the plate's
// bottom face at rest; a plate resting on the floor has none.

#include <optional>
#include <vector>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/pose.hpp"

namespace cdpr {

struct PlatePose {
  Pose pose;              // plate centre and axes in F_b
  bool attached = false;  // held by the magnets
};

struct PlateStand {
  Vec3 centre = Vec3::Zero();  // [m] box centre in F_b, axes of F_b
  Vec3 size = Vec3::Zero();    // [m] x, y, z extent
};

// The stand under `plate` at rest; nullopt when the plate rests on the floor (z <= its thickness).
[[nodiscard]] std::optional<PlateStand> plate_stand(const Plate& plate);

class PlatePoses {
 public:
  // Every plate of `cell` at rest. Keeps a reference to `cell`.
  explicit PlatePoses(const CellModel& cell);

  // attached: index into cell.plates of the plate the magnets hold, -1 for none (or unknown
  // names); platform: the platform pose, absent when unknown (then no plate is held).
  void update(int attached, const std::optional<Pose>& platform);

  // One entry per cell.plates, in its order.
  [[nodiscard]] const std::vector<PlatePose>& plates() const noexcept { return plates_; }

 private:
  const CellModel* cell_;
  std::vector<PlatePose> plates_;
  std::vector<Pose> offsets_;  // plate centre in F_p while held
};

}  // namespace cdpr
