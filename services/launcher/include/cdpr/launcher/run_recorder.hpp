#pragma once
// RunRecorder: the launcher's view of a running cell. A background thread takes every sample of
// the topics a run report needs (SimTruth, PlatformSetpoint, ControlStatus, PayloadEstimate,
// DriveState) and the state topics (SafetyState, MotionStatus, PartEvent, ServiceStatus) and keeps
// the newest 180 s of drive time in memory (90 000 samples per topic at 500 Hz, some 30 MB: an
// interactive run of hours stays bounded; the report of a longer run covers its last 180 s). The
// launcher sends its requests (MotionRequest, SafetyRequest) through it.
//
// Report (make_report): per-motor joint errors in degrees (ControlStatus e_q, motor side) and the
// Cartesian error (SimTruth position minus PlatformSetpoint position of the same drive cycle, F_b)
// over the second half of the recorded window; tension min/max over the whole window (SimTruth);
// the payload estimate (total mass and centre of mass, F_p) against the truth; safety events;
// control compute time percentiles; the realtime factor (drive time / wall time); every service's
// newest ServiceStatus figures (cycles, missed deadlines, compute-time percentiles, starts).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/runtime/service/service_host.hpp"

namespace cdpr::launcher {

// Latest MotionStatus, decoded.
struct MotionView {
  bool seen{false};
  int state{0};                 // cdpr_MotionState
  std::string program_name;
  int line{0};
  double progress{0.0};
  std::string error_text;
  int error_line{0};
  int error_column{0};
  std::uint64_t last_request_id{0};
  bool last_request_accepted{false};
  std::string last_request_reason;
};

struct SafetyView {
  bool seen{false};
  int state{0};                 // cdpr_SafetyStateKind
  bool reset_allowed{false};
  std::vector<std::string> cause_texts;
};

struct RecordedEvent {
  std::uint64_t cycle{0};
  std::string kind;             // "safety", "motion", "part"
  std::string text;
};

class RunRecorder {
 public:
  // Creates the readers and writers on `host` and starts the recording thread.
  RunRecorder(runtime::ServiceHost& host, const CellModel& cell);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  [[nodiscard]] MotionView motion() const;
  [[nodiscard]] SafetyView safety() const;
  [[nodiscard]] std::uint64_t last_cycle() const;    // newest DriveState cycle, 0 if none
  [[nodiscard]] bool drive_seen() const;

  // Requests. Return the request id written (0 when the write failed).
  std::uint64_t load_program(const std::string& name, const std::string& text);
  std::uint64_t start_program();
  std::uint64_t abort_motion();
  std::uint64_t reset_safety(const std::string& operator_id);

  // Adds an event of the launcher itself to the report (kind "launcher").
  void note_event(const std::string& kind, const std::string& text);

  // Restarts the statistics window at the current cycle (the report covers [start mark, end mark]).
  void mark_window_start();
  // Ends the statistics window at the current cycle: what follows (the services being stopped,
  // their STO) is not part of the run's figures. Without it the window ends with the recording.
  void mark_window_end();
  // Stops recording (joins the thread). Idempotent.
  void stop();

  // The report of the recorded window. `completed` and `wall_seconds` come from the launcher.
  [[nodiscard]] nlohmann::json make_report(bool completed, double wall_seconds) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::launcher
