#pragma once
// The water jet's reaction while it builds up and decays (docs/design/cells.md "ROWC"; cell file
// water_jet.ramp_s): after the jet is switched on the reaction grows linearly from zero to
// cell.water_jet.reaction within `ramp` [s] (valve opening, pump pressure), and after it is switched
// off it falls linearly back to zero within the same time. ramp = 0: a step. The plant (cdpr-sim)
// and the controller's feedforward (cdpr-control) use the same model from the same cell file, so the
// feedforward follows the reaction instead of stepping 30 N onto ROWC's elastic cables at once.
// A safe torque off cuts the jet at once (reset(): the safety chain de-energises the valve), so a
// braked platform is not pushed while the reaction would decay. Allocation-free.

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

class WaterJetRamp {
 public:
  WaterJetRamp() = default;
  explicit WaterJetRamp(const WaterJet& jet) : jet_(jet) {}

  // Advances by dt [s] with the jet commanded `on`; returns the reaction [N, N·m] at P in F_b.
  // Zero when the cell has no jet.
  const Wrench& update(bool on, double dt);
  // Fraction of the full reaction in [0, 1].
  [[nodiscard]] double fraction() const { return fraction_; }
  [[nodiscard]] const Wrench& reaction() const { return reaction_; }
  // Jet off at once.
  void reset();

 private:
  WaterJet jet_;  // a copy: the ramp stays valid whatever owns the cell
  double fraction_ = 0.0;
  Wrench reaction_ = Wrench::Zero();
};

}  // namespace cdpr
