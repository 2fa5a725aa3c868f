#pragma once

#include "cdpr/gateway/audit_record.hpp"
#include "cdpr/gateway/operator_command.hpp"
#include "cdpr/proto/hmi.pb.h"
#include "foxglove/Log.pb.h"

namespace cdpr::gateway {

// Where a CellBridge pushes cell data. Implemented by the gateway (CellDataHub).
//
// Every call is thread-safe, never blocks on the gateway's network threads and returns after a short
// critical section (a pointer swap into a latest-value slot, or a push into a bounded event queue).
// It may be called at any rate: the gateway decimates snapshots to its configured fan-out rate.
class CellDataSink {
public:
  virtual ~CellDataSink() = default;

  // Latest cell state. The gateway fills `teleop` itself; the bridge leaves it empty.
  virtual void publish_snapshot(hmi::CellSnapshot snapshot) = 0;
  // Cell geometry; sent to subscribers when published and to every new subscriber.
  virtual void publish_geometry(hmi::CellGeometry geometry) = 0;
  // Loaded program; sent to subscribers when published and to every new subscriber.
  virtual void publish_program(hmi::ProgramText program) = 0;
  // One part-traceability event; queued (bounded, the oldest is dropped when full).
  virtual void publish_part_event(hmi::PartEvent event) = 0;
  // One log line of a service of the cell (/log); queued (bounded, the oldest is dropped when full).
  virtual void publish_log(::foxglove::Log line) = 0;
};

// The gateway's connection to a cell (the DDS bridge in production).
//
// Lifecycle: the gateway calls start() once before it accepts clients and stop() once when it
// shuts down; after stop() returns the bridge must not touch the sink any more.
class CellBridge {
public:
  virtual ~CellBridge() = default;

  // Begin delivering data into `sink`. The sink outlives the bridge's use of it (until stop()).
  virtual void start(CellDataSink& sink) = 0;
  // Stop delivering data; joins the bridge's own threads.
  virtual void stop() = 0;

  // Forward one operator command to the cell. Called from the gateway's network threads, possibly
  // concurrently: must be thread-safe and must not block (write the DDS sample, or queue it).
  // While the gateway tears down it may still be called after stop(): answer
  // CommandStatus::unavailable then.
  [[nodiscard]] virtual CommandResult submit(const OperatorCommand& command) = 0;

  // Publish one record of the audit trail to the cell (the DDS bridge: an AuditRecord sample, so
  // cdpr-recorder records it). Called from any gateway thread, possibly concurrently, also before
  // start() and after stop(): thread-safe, never blocking; a record that cannot be sent is lost
  // for the cell (the audit file still has it). The default sends nothing.
  virtual void publish_audit(const AuditRecord& /*record*/) {}
};

} // namespace cdpr::gateway
