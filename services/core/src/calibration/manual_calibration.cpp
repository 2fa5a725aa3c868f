#include "cdpr/calibration/manual_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr::calibration {

namespace {
void check_vector(const std::optional<CableVector>& v, const char* field, const char* unit,
                  bool strictly_positive) {
  if (!v) return;
  for (int i = 0; i < kCableCount; ++i) {
    const double x = (*v)(i);
    const bool ok = std::isfinite(x) && (strictly_positive ? x > 0.0 : x >= 0.0);
    if (!ok) {
      throw std::invalid_argument(std::string(field) + "[" + std::to_string(i) + "] = " +
                                  std::to_string(x) + " " + unit + ", expected " +
                                  (strictly_positive ? "> 0" : ">= 0"));
    }
  }
}
}  // namespace

void validate(const CalibrationRecord& record) {
  if (record.cell.empty()) throw std::invalid_argument("cell: empty, expected the cell name");
  check_vector(record.calibration_tensions, "calibration_tensions", "N", true);
  check_vector(record.coulomb_friction, "coulomb_friction", "N·m", false);
  check_vector(record.viscous_friction, "viscous_friction", "N·m·s/rad", false);
  if (record.home_motor_angles && !record.home_motor_angles->allFinite()) {
    throw std::invalid_argument("home_motor_angles: expected finite values");
  }
}

const char* to_string(ManualCalibrationStep step) {
  switch (step) {
    case ManualCalibrationStep::kWaitHome: return "wait_home";
    case ManualCalibrationStep::kRelease: return "release";
    case ManualCalibrationStep::kRamp: return "ramp";
    case ManualCalibrationStep::kSettle: return "settle";
    case ManualCalibrationStep::kRecord: return "record";
    case ManualCalibrationStep::kDone: return "done";
    case ManualCalibrationStep::kAborted: return "aborted";
  }
  return "?";
}

const char* to_string(ManualCalibrationFault fault) {
  switch (fault) {
    case ManualCalibrationFault::kNone: return "none";
    case ManualCalibrationFault::kOperatorAbort: return "aborted by the operator";
    case ManualCalibrationFault::kPlatformMoved: return "a motor moved while holding: the platform lifted or a cable slipped";
    case ManualCalibrationFault::kNotSettled: return "the tensions did not settle";
    case ManualCalibrationFault::kTensionOutOfRange: return "a recorded pre-tension is out of range";
    case ManualCalibrationFault::kInvalidInput: return "invalid measurement or time";
  }
  return "?";
}

ManualCalibrationProcedure::ManualCalibrationProcedure(std::string cell_name,
                                                       ManualCalibrationOptions options)
    : cell_(std::move(cell_name)), options_(options) {}

void ManualCalibrationProcedure::enter(ManualCalibrationStep step, double time) {
  step_ = step;
  step_start_ = time;
  window_start_ = time;
  samples_ = 0;
  tension_sum_.setZero();
  angle_sum_.setZero();
  window_sum_.setZero();
  window_samples_ = 0;
  has_previous_window_ = false;
}

void ManualCalibrationProcedure::abort(ManualCalibrationFault fault) {
  step_ = ManualCalibrationStep::kAborted;
  fault_ = fault;
}

ManualCalibrationStep ManualCalibrationProcedure::update(const ManualCalibrationInput& in,
                                                         ManualCalibrationOutput& out) {
  if (step_ != ManualCalibrationStep::kAborted && step_ != ManualCalibrationStep::kDone) {
    if (!std::isfinite(in.time) || in.time < last_time_ || !in.tensions.allFinite() ||
        !in.motor_angles.allFinite() || !in.motor_speeds.allFinite()) {
      abort(ManualCalibrationFault::kInvalidInput);
    } else if (in.abort) {
      abort(ManualCalibrationFault::kOperatorAbort);
    }
  }
  last_time_ = std::max(last_time_, in.time);
  const double t = in.time;
  const double hold = options_.pretension_torque;
  const bool moving = in.motor_speeds.cwiseAbs().maxCoeff() > options_.max_motor_speed;

  switch (step_) {
    case ManualCalibrationStep::kWaitHome:
      if (in.home_confirmed) {
        release_from_ = in.applied_torques.allFinite() ? CableVector(in.applied_torques.cwiseMax(0.0)) : CableVector::Zero();
        enter(release_from_.maxCoeff() > 1e-6 ? ManualCalibrationStep::kRelease : ManualCalibrationStep::kRamp, t);
      }
      break;
    case ManualCalibrationStep::kRelease:
      if (t - step_start_ >= options_.release_time + options_.release_settle_time) {
        enter(ManualCalibrationStep::kRamp, t);
      }
      break;
    case ManualCalibrationStep::kRamp:
      if (t - step_start_ >= options_.ramp_time) enter(ManualCalibrationStep::kSettle, t);
      break;
    case ManualCalibrationStep::kSettle: {
      if (moving && t - step_start_ > options_.settle_time) {
        // Motion right after the ramp is slack being taken up; after one window it is not.
        abort(ManualCalibrationFault::kPlatformMoved);
        break;
      }
      window_sum_ += in.tensions;
      ++window_samples_;
      if (t - window_start_ >= options_.settle_time) {
        const CableVector mean = window_sum_ / window_samples_;
        const bool stable = has_previous_window_ &&
                            (mean - previous_window_mean_).cwiseAbs().maxCoeff() <= options_.stability_tolerance;
        if (stable && !moving) {
          enter(ManualCalibrationStep::kRecord, t);
        } else {
          previous_window_mean_ = mean;
          has_previous_window_ = true;
          window_start_ = t;
          window_sum_.setZero();
          window_samples_ = 0;
        }
      }
      if (step_ == ManualCalibrationStep::kSettle && t - step_start_ > options_.settle_timeout) {
        abort(ManualCalibrationFault::kNotSettled);
      }
      break;
    }
    case ManualCalibrationStep::kRecord:
      if (moving) {
        abort(ManualCalibrationFault::kPlatformMoved);
        break;
      }
      tension_sum_ += in.tensions;
      angle_sum_ += in.motor_angles;
      ++samples_;
      if (t - step_start_ >= options_.record_time && samples_ > 0) {
        t_cal_ = tension_sum_ / samples_;
        q_home_ = angle_sum_ / samples_;
        if (t_cal_.minCoeff() < options_.min_tension || t_cal_.maxCoeff() > options_.max_tension) {
          abort(ManualCalibrationFault::kTensionOutOfRange);
        } else {
          enter(ManualCalibrationStep::kDone, t);
        }
      }
      break;
    case ManualCalibrationStep::kDone:
    case ManualCalibrationStep::kAborted:
      break;
  }

  out.step = step_;
  out.torque_enabled = step_ != ManualCalibrationStep::kWaitHome &&
                       step_ != ManualCalibrationStep::kAborted;
  double level = 0.0;
  out.torque_command.setZero();
  switch (step_) {
    case ManualCalibrationStep::kWaitHome:
      out.progress = 0.0;
      out.instruction = "Place the platform against the home stops, then confirm";
      break;
    case ManualCalibrationStep::kRelease: {
      const double share = std::clamp((t - step_start_) / options_.release_time, 0.0, 1.0);
      out.progress = std::clamp((t - step_start_) / (options_.release_time + options_.release_settle_time), 0.0, 1.0);
      out.torque_command = (1.0 - share) * release_from_;
      out.instruction = "Letting the platform down onto the home stops";
      out.step = step_;
      return step_;
    }
    case ManualCalibrationStep::kRamp:
      out.progress = std::clamp((t - step_start_) / options_.ramp_time, 0.0, 1.0);
      level = hold * out.progress;
      out.instruction = "Tensioning the cables: keep clear of the cell";
      break;
    case ManualCalibrationStep::kSettle:
      out.progress = std::clamp((t - window_start_) / options_.settle_time, 0.0, 1.0);
      level = hold;
      out.instruction = "Waiting for the tensions to settle";
      break;
    case ManualCalibrationStep::kRecord:
      out.progress = std::clamp((t - step_start_) / options_.record_time, 0.0, 1.0);
      level = hold;
      out.instruction = "Recording pre-tensions and home motor positions";
      break;
    case ManualCalibrationStep::kDone:
      out.progress = 1.0;
      level = hold;
      out.instruction = "Done: save the calibration file, then engage the brakes";
      break;
    case ManualCalibrationStep::kAborted:
      out.progress = 0.0;
      out.instruction = "Aborted: calibration torque withdrawn";
      break;
  }
  out.torque_command.setConstant(level);
  return step_;
}

std::optional<CalibrationRecord> ManualCalibrationProcedure::record() const {
  if (step_ != ManualCalibrationStep::kDone) return std::nullopt;
  CalibrationRecord r;
  r.cell = cell_;
  r.method = std::string("manual home-pose calibration (pre-tension ") + std::to_string(options_.pretension_torque) +
             " N·m)";
  r.calibration_tensions = t_cal_;
  r.home_motor_angles = q_home_;
  return r;
}

}  // namespace cdpr::calibration
