#pragma once
// DdsCellBridge: the gateway's connection to a cell over DDS (cdpr::gateway::CellBridge).
//
// Cell -> HMI (one bridge thread, woken by DriveState or every 20 ms; it never waits on the gateway:
// every sink call is a latest-value swap or a bounded queue push):
//   /cell/snapshot  assembled from DriveState, CableTension, PlatformSetpoint, PoseEstimate,
//                   PayloadEstimate, ControlStatus, SafetyState, MotionStatus, IoState, SimTruth
//                   (snapshot_assembler.hpp) at `snapshot_rate`
//   /cell/geometry  from the cell file, once at start
//   /cell/program   when a program load is forwarded (text, then again with the planned path from
//                   a planner thread) and when MotionStatus reports a program loaded by someone else
//   /cell/parts     every PartEvent sample
//   /log            every LogLine sample (the log lines of every service, this one's too) as foxglove.Log
// HMI -> cell (submit(), any gateway thread, non-blocking: one DDS write of a keep-last writer):
//   TeleopInput    TeleopCommand (MotionRequest TELEOP_ON before the first input of a lease,
//                  TELEOP_OFF after the dead-man is released); while the dead-man is held the
//                  bridge thread writes the newest input again at every tick (`teleop_repeat_period`)
//                  for at most `teleop_hold` after it arrived, so a stall of the browser shorter
//                  than that keeps the 200 ms TeleopCommand deadline of the cell
//   MagnetCommand  IoCommand (IO_APPLY_MAGNETS, the other magnets as last reported by IoState)
//   ProgramCommand MotionRequest (LOAD_PROGRAM with the text, or the built-in's text; START, PAUSE,
//                  RESUME, ABORT, HOME, MOVE_TO with [x y z roll pitch yaw])
//   SafetyCommand  SafetyRequest (EMERGENCY_STOP / RESET with the authenticated operator name)
//   IoCommand      IoCommand (IO_APPLY_WATER_JET / IO_APPLY_TOOL_AXIS)
//   CalibrationCommand (maintainer) START runs the guided manual calibration on the bridge thread
//                  (runtime/calibration/manual_calibration_client.hpp): CalibrationTorque at the
//                  snapshot rate, applied by cdpr-control; progress and result in
//                  CellSnapshot.calibration; a successful run writes `calibration_file`. ABORT
//                  stops it (control returns to position control).
// Answers: `unavailable` (nothing written) when the bridge is not running, when no DriveState
// arrived for `cell_timeout` (the cell is not alive; the e-stop is exempt), or when no reader of
// the request topic is matched (the service that would act on it is not running); `rejected`
// (nothing written) for content the cell cannot take (magnet index, unknown built-in, no water
// jet / tool axis on this cell); else `accepted`.
// ServiceStatus "gateway" (ServiceHost): READY after start(), ACTIVE while DriveState arrives,
// READY again when it stops arriving, STOPPING/FINISHED at stop().

#include <chrono>
#include <memory>
#include <string>

#include "cdpr/gateway/cell_bridge.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::gateway_dds {

struct DdsBridgeOptions {
  runtime::ServiceOptions service;                // cell file, --domain, --partition
  double snapshot_rate = 50.0;                    // [Hz] snapshots assembled (the gateway's fan-out rate)
  std::chrono::milliseconds cell_timeout{1000};   // no DriveState for longer: cell unavailable
  std::chrono::milliseconds teleop_hold{250};     // dead-man input repeated for at most this long
                                                  // (the gateway passes its teleop lease timeout)
  std::chrono::milliseconds teleop_repeat_period{15};  // repeated at the next tick this long after
                                                       // the last write (ticks at snapshot_rate)
  bool plan_programs = true;                      // plan loaded programs for the path preview
  std::string service_name = "gateway";           // ServiceStatus name
  std::string calibration_file;                   // written by a successful HMI manual calibration
                                                  // (empty: the result is only shown)
};

class DdsCellBridge final : public gateway::CellBridge {
 public:
  // Loads the cell file and creates the DDS entities (ServiceStatus CONFIGURING). Throws
  // runtime::CellFileError or std::runtime_error / std::invalid_argument on configuration errors.
  explicit DdsCellBridge(DdsBridgeOptions options);
  ~DdsCellBridge() override;
  DdsCellBridge(const DdsCellBridge&) = delete;
  DdsCellBridge& operator=(const DdsCellBridge&) = delete;

  void start(gateway::CellDataSink& sink) override;
  void stop() override;
  [[nodiscard]] gateway::CommandResult submit(const gateway::OperatorCommand& command) override;
  // One AuditRecord sample on DDS (recorded by cdpr-recorder); a failed write is logged once.
  void publish_audit(const gateway::AuditRecord& record) override;

  [[nodiscard]] const CellModel& cell() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::gateway_dds
