#include "cdpr/safety/cable_failure_detector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cdpr {

CableFailureOptions CableFailureOptions::from_cell(const CellModel& cell) {
  CableFailureOptions o;
  // A failed cable ends slack: below the slack alarm (t_min where the cell sets none). A
  // redistribution that leaves a cable between the slack alarm and t_min (a pick with an off-axis
  // centre of mass) is not a failure.
  o.threshold = cell.tension.slack_alarm > 0.0 ? cell.tension.slack_alarm : cell.tension.min;
  o.min_reference = 2.0 * cell.tension.min;
  return o;
}

CableFailureDetector::CableFailureDetector(const CableFailureOptions& options, double max_rate)
    : options_(options) {
  const auto fail = [](const std::string& field, double value, const char* range) {
    throw std::invalid_argument("cable failure detector: " + field + " = " +
                                std::to_string(value) + ", expected " + range);
  };
  if (!(options.drop_fraction > 0.0 && options.drop_fraction < 1.0)) {
    fail("drop_fraction", options.drop_fraction, "in (0, 1)");
  }
  if (!(options.window > 0.0)) {
    fail("window", options.window, "> 0 s");
  }
  if (!(options.threshold >= 0.0)) {
    fail("threshold", options.threshold, ">= 0 N");
  }
  if (!(options.min_reference >= 0.0)) {
    fail("min_reference", options.min_reference, ">= 0 N");
  }
  if (!(max_rate > 0.0) || options.window * max_rate > kHistoryCapacity - 1) {
    fail("window * max_rate", options.window * max_rate,
         "<= 63 samples (shorter window or lower rate)");
  }
  window_ns_ = static_cast<std::int64_t>(std::llround(options.window * 1e9));
}

void CableFailureDetector::reset() {
  history_ = {};
  failed_ = {};
  reference_.setZero();
}

void CableFailureDetector::update(std::int64_t stamp_ns, const CableVector& t,
                                  const std::array<bool, kCableCount>& usable,
                                  CableFailureResult& out) {
  out.detected = {};
  for (int i = 0; i < kCableCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!usable[k]) {
      out.failed[k] = failed_[k];
      continue;
    }
    History& h = history_[k];
    // Recent maximum over [stamp - window, stamp).
    double t_ref = 0.0;
    for (int j = 0; j < h.size; ++j) {
      const Sample& s = h.samples[static_cast<std::size_t>(j)];
      if (s.stamp_ns < stamp_ns && s.stamp_ns >= stamp_ns - window_ns_) {
        t_ref = std::max(t_ref, s.t);
      }
    }
    const double ti = t(i);
    if (failed_[k]) {
      if (ti >= options_.threshold) {
        failed_[k] = false;  // re-tensioned
      }
    } else if (t_ref >= options_.min_reference && ti < options_.threshold &&
               t_ref - ti > options_.drop_fraction * t_ref) {
      failed_[k] = true;
      out.detected[k] = true;
      reference_(i) = t_ref;
    }
    // Store the sample (a repeated stamp replaces nothing: the window excludes equal stamps).
    h.samples[static_cast<std::size_t>(h.next)] = Sample{stamp_ns, ti};
    h.next = (h.next + 1) % kHistoryCapacity;
    h.size = std::min(h.size + 1, kHistoryCapacity);
    out.failed[k] = failed_[k];
  }
  out.reference = reference_;
}

}  // namespace cdpr
