#pragma once
// cdpr-recorder: records chosen DDS topics of a cell at full rate into MCAP files (Protobuf
// messages of idl/proto/recording.proto, one channel per topic), with rotation by size or drive
// time and a bounded disk budget (recording_files.hpp).
//
// Behaviour:
//  - Every selected topic is read with the product QoS of its topic (so it matches every writer)
//    but a reader history of kReaderDepth samples, and drained every time DriveState or any other
//    topic has data: no sample is lost while the recorder keeps up on average.
//  - Message log_time = the DDS source time stamp of the sample (writer's wall clock, [ns] since
//    the Unix epoch); publish_time = the drive stamp of the sample's cycle (DriveState.stamp_ns,
//    CableTension.stamp_ns; for the other topics extrapolated from the latest DriveState:
//    stamp + (cycle - drive_cycle) * period).
//  - Channel topics are the DDS topic names with a leading '/' ("/DriveState"), as Foxglove and
//    the MCAP tools name topics.
//  - AuditRecord (the gateway's audit trail, one message per line of its JSON-lines file): log_time
//    = the record's wall-clock stamp (its source time stamp), publish_time = the drive stamp of the
//    newest DriveState when it was taken (0 before the first), like the other channels' drive time.
//  - Channel metadata: cell name, partition, cell rate and tension limits (used by `cdpr report`).
//  - When PoseEstimate is recorded, the Foxglove channels /tf, /cell/scene, /cell/pose_estimate and
//    /cell/pose_setpoint (foxglove.* well-known schemas, foxglove_track.hpp) at --foxglove-hz.
//  - With --log-lines (the default), /log: every service's log lines (LogLine) as foxglove.Log,
//    log_time and publish_time = the time of the log call.
//  - Every file attaches the cell file (media type text/plain) and carries a Metadata record
//    "cdpr.run" with the run's parameters (cell, partition, domain, rate, limits, topics, version,
//    compression, chunk and rotation sizes).
//  - Lifecycle on ServiceStatus: READY until the first sample, ACTIVE while recording, STOPPING on
//    SIGINT/SIGTERM (the readers are drained and the file is closed), FINISHED. An I/O error
//    (disk full...) is a FAULT: the file is closed as far as possible, exit code 1.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cdpr/recorder/recording_files.hpp"
#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::recorder {

inline constexpr const char* kDefaultTopics =
    "DriveState,CableTension,PlatformSetpoint,ControlStatus,PayloadEstimate,PoseEstimate,SafetyState,"
    "MotionStatus,SimTruth,AuditRecord";
inline constexpr int kReaderDepth = 1024;  // samples kept per topic reader (2 s at 500 Hz)

struct RecorderOptions {
  runtime::ServiceOptions service;
  std::string topics{kDefaultTopics};  // comma separated DDS topic names
  std::string out_dir{"recordings"};   // --out
  double max_file_mb{256.0};           // [MiB] rotate before a file exceeds this; 0 = no limit
  double max_file_s{0.0};              // [s] of drive time per file; 0 = no limit
  double max_total_mb{0.0};            // [MiB] budget of the folder; 0 = no limit
  double chunk_kb{1024.0};             // [KiB] MCAP chunk size; 0 = no chunks
  std::string compression{"zstd"};     // chunk compression: zstd, lz4 or none
  double foxglove_hz{50.0};            // [Hz] Foxglove channels from PoseEstimate; 0 = off
  bool log_lines{true};                // --log-lines / --no-log-lines: /log (foxglove.Log)
  std::string prefix{};                // file prefix; default cdpr-<partition>
};

// The topics the recorder can record, in the order of kDefaultTopics.
[[nodiscard]] const std::vector<std::string>& supported_topics();

// The MCAP channel topic of a DDS topic: "/" + name.
[[nodiscard]] std::string channel_topic(const std::string& dds_topic);

// Adds the service options (--cell --domain --partition --log-level --log-file) and
// --topics --out --max-file-mb --max-file-s --max-total-mb --chunk-kb --compression --foxglove-hz
// --log-lines --prefix.
void add_recorder_options(CLI::App& app, RecorderOptions& options);

// The topic list of --topics, checked; throws std::invalid_argument naming the option and value.
[[nodiscard]] std::vector<std::string> parse_topics(const std::string& text);

// The RotationOptions of the flags (prefix from `partition` unless --prefix); throws
// std::invalid_argument naming the option and value.
[[nodiscard]] RotationOptions rotation_options(const RecorderOptions& options, const std::string& partition);

// Checks every flag without DDS or a cell (usage errors before anything starts).
void validate_options(const RecorderOptions& options);

class RecorderService {
 public:
  explicit RecorderService(RecorderOptions options);
  ~RecorderService();
  RecorderService(const RecorderService&) = delete;
  RecorderService& operator=(const RecorderService&) = delete;

  // Runs until SIGINT/SIGTERM; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::recorder
