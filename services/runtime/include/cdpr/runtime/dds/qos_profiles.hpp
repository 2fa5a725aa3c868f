#pragma once
// QoS profiles of the product's topics (docs/design/architecture.md "Topics and QoS"), with deadlines expressed
// in drive cycles of the cell rate.
//
// | topic                         | reliability | durability      | history       | deadline        | liveliness lease |
// |-------------------------------|-------------|-----------------|---------------|-----------------|------------------|
// | DriveState, CableTension      | reliable    | volatile        | keep-last 1   | 5 cycles        | -                |
// | DriveCommand                  | reliable    | volatile        | keep-last 1   | 5 cycles        | -                |
// | PlatformSetpoint              | reliable    | volatile        | keep-last 1   | 5 cycles        | -                |
// | PayloadEstimate               | reliable    | volatile        | keep-last 1   | 25 cycles       | -                |
// | PoseEstimate, ControlStatus,  | reliable    | volatile        | keep-last 1   | -               | -                |
// |   SimTruth                    |             |                 |               |                 |                  |
// | TeleopCommand                 | reliable    | volatile        | keep-last 1   | 200 ms          | -                |
// | CalibrationTorque             | reliable    | volatile        | keep-last 1   | 200 ms          | -                |
// | MotionRequest, IoCommand,     | reliable    | volatile        | keep-last 32  | -               | -                |
// |   SafetyRequest, SimCommand   |             |                 |               |                 |                  |
// | MotionStatus, IoState         | reliable    | transient-local | keep-last 1   | -               | -                |
// | PartEvent (keyed by id)       | reliable    | transient-local | keep-last 1   | -               | -                |
// | SafetyState                   | reliable    | transient-local | keep-last 1   | 100 ms          | -                |
// | ServiceStatus (keyed by name) | reliable    | transient-local | keep-last 1   | 500 ms          | automatic 250 ms |
// | AuditRecord                   | reliable    | volatile        | keep-last 64  | -               | -                |
// | LogLine                       | reliable    | volatile        | keep-last 64  | -               | -                |
//
// Why: periodic data are reliable keep-last 1 (only the newest sample is ever repaired, a writer
// never blocks on a slow reader, and lockstep does not lose cycles to a dropped datagram); requests
// keep a short queue so a burst is not collapsed; states a late joiner must see are
// transient-local; the gateway's audit records keep a deeper queue (a burst of refusals is not
// collapsed before the recorder takes it). A writer offers and a reader requests the same profile, so they always match.
// Liveliness leases are never below kMinLivelinessLease (100 ms): shorter ones give false losses.
// ServiceStatus is published every kServiceStatusPeriod; a killed process is seen as a liveliness
// loss after the lease. LogLine keeps a queue for a burst of lines; a reader that joins late
// misses the lines before it (the services' log files and stderr keep them).

#include <chrono>
#include <cstdint>
#include <optional>

#include "cdpr/runtime/dds/qos.hpp"
#include "cdpr/runtime/dds/topic_kind.hpp"

namespace cdpr::runtime::dds {

inline constexpr std::chrono::nanoseconds kMinLivelinessLease = std::chrono::milliseconds(100);
inline constexpr std::chrono::nanoseconds kServiceStatusLease = std::chrono::milliseconds(250);
inline constexpr std::chrono::nanoseconds kServiceStatusPeriod = std::chrono::milliseconds(100);
inline constexpr std::chrono::nanoseconds kServiceStatusDeadline = std::chrono::milliseconds(500);
inline constexpr std::chrono::nanoseconds kTeleopDeadline = std::chrono::milliseconds(200);
inline constexpr std::chrono::nanoseconds kCalibrationTorqueDeadline = std::chrono::milliseconds(200);  // CALIBRATION_TORQUE_TIMEOUT_MS
inline constexpr std::chrono::nanoseconds kSafetyStateDeadline = std::chrono::milliseconds(100);
inline constexpr std::int64_t kDriveDeadlineCycles = 5;       // DriveState, CableTension, DriveCommand
inline constexpr std::int64_t kSetpointDeadlineCycles = 5;    // PlatformSetpoint
inline constexpr std::int64_t kPayloadDeadlineCycles = 25;    // PayloadEstimate (estimation may decimate)
inline constexpr std::int32_t kRequestQueueDepth = 32;
inline constexpr std::int32_t kAuditQueueDepth = 64;     // AuditRecord
inline constexpr std::int32_t kLogQueueDepth = 64;      // LogLine

// Plain values of one topic's QoS, for inspection and tests.
struct QosProfile {
  Reliability reliability{Reliability::reliable};
  Durability durability{Durability::volatile_};
  History history{};
  std::chrono::nanoseconds deadline{kInfinite};
  Liveliness liveliness{};
  std::chrono::nanoseconds lifespan{kInfinite};
  friend bool operator==(const QosProfile&, const QosProfile&) = default;
};

// Duration of `cycles` periods at `rate_hz`, rounded to the nanosecond. Throws
// std::invalid_argument unless rate_hz is finite and > 0.
[[nodiscard]] std::chrono::nanoseconds cycles_to_duration(std::int64_t cycles, double rate_hz);

// The profile of `kind` for a cell running its drive cycle at `rate_hz` [Hz].
[[nodiscard]] QosProfile profile_for(TopicKind kind, double rate_hz);

// The same as a Qos usable for readers and writers.
[[nodiscard]] Qos to_qos(const QosProfile& profile);
[[nodiscard]] Qos qos_for(TopicKind kind, double rate_hz);

}  // namespace cdpr::runtime::dds
