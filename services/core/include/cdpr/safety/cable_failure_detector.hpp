#pragma once
// Cable-failure detection (docs/design/control.md "Stops", seed §5.1): a sudden tension loss, as opposed to a
// slack alarm (tension below the slack limit, whatever the history) and to a slow decrease.
//
// A cable fails at sample k when
//     t_ref = max of its valid samples within [stamp_k - window, stamp_k)  >= min_reference,
//     t_k < threshold  and  t_ref - t_k > drop_fraction * t_ref,
// i.e. it lost more than drop_fraction of its recent tension within `window` and ended below
// `threshold`. Defaults (from_cell): drop_fraction 0.5, window 20 ms (10 cycles at 500 Hz: a
// breaking cable unloads within a few ms, while a controlled motion changes a tension by a few
// percent in 20 ms), threshold = the cell's slack alarm (ROMP 25 N, ROWC 5 N; t_min where the
// cell has none): a failed cable ends slack, whereas a pick of an off-axis plate may move a cable
// from 150 N to 47 N within 20 ms and leave it taut; min_reference = 2 t_min (no detection on a
// cable that was barely loaded). A slow decrease to
// zero never trips it (it trips the slack alarm instead): a linear fall to zero over T trips
// only if t0 * window / T >= min_reference, i.e. the fall must be faster than
// min_reference / window (ROMP defaults: 5 kN/s; 513 N to zero within about 100 ms).
// After a detection the failure condition stays present until the tension is back above
// `threshold` (a repaired, re-tensioned cable), so a reset is refused meanwhile.
// Per-cable history in fixed ring buffers (kHistoryCapacity samples): update() is allocation-free.

#include <array>
#include <cstdint>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

struct CableFailureOptions {
  double drop_fraction = 0.5;  // [-] in (0, 1): fraction of the recent tension lost
  double window = 0.02;        // [s] within this time
  double threshold = 0.0;      // [N] ending below this tension
  double min_reference = 0.0;  // [N] recent tension at least this
  // Defaults above with threshold = cell.tension.slack_alarm (cell.tension.min without one) and
  // min_reference = 2 cell.tension.min.
  [[nodiscard]] static CableFailureOptions from_cell(const CellModel& cell);
};

struct CableFailureResult {
  std::array<bool, kCableCount> failed{};    // condition present (detected, not yet recovered)
  std::array<bool, kCableCount> detected{};  // detected at this sample
  CableVector reference = CableVector::Zero();  // [N] t_ref at the detection (valid if failed)
};

class CableFailureDetector {
 public:
  static constexpr int kHistoryCapacity = 64;  // samples per cable (window * max rate must fit)
  // Throws std::invalid_argument when the options are out of range or window * max_rate [Hz]
  // needs more than kHistoryCapacity - 1 samples.
  CableFailureDetector(const CableFailureOptions& options, double max_rate);
  void reset();
  // One sample [N] per cable at `stamp_ns` [ns]; usable[i] false: no valid value (skipped).
  void update(std::int64_t stamp_ns, const CableVector& t,
              const std::array<bool, kCableCount>& usable, CableFailureResult& out);
  [[nodiscard]] const CableFailureOptions& options() const { return options_; }

 private:
  struct Sample {
    std::int64_t stamp_ns = 0;
    double t = 0.0;
  };
  struct History {
    std::array<Sample, kHistoryCapacity> samples{};
    int next = 0;
    int size = 0;
  };
  CableFailureOptions options_;
  std::int64_t window_ns_ = 0;
  std::array<History, kCableCount> history_{};
  std::array<bool, kCableCount> failed_{};
  CableVector reference_ = CableVector::Zero();
};

}  // namespace cdpr
