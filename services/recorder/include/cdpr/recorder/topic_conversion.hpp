#pragma once
// DDS sample (idl/dds C struct) -> Protobuf message of idl/proto/recording.proto, field by field.
// The proto messages are reused by the caller (repeated fields keep their capacity), so after the
// first sample a conversion does not allocate except for strings longer than any before.
#include "cdpr/proto/recording.pb.h"
#include "idl/dds/audit.h"
#include "idl/dds/control.h"
#include "idl/dds/drive.h"
#include "idl/dds/estimation.h"
#include "idl/dds/motion.h"
#include "idl/dds/safety.h"
#include "idl/dds/sim.h"

namespace cdpr::recorder {

void to_proto(const cdpr_DriveState& in, recording::DriveState& out);
void to_proto(const cdpr_CableTension& in, recording::CableTension& out);
void to_proto(const cdpr_PlatformSetpoint& in, recording::PlatformSetpoint& out);
void to_proto(const cdpr_MotionStatus& in, recording::MotionStatus& out);
void to_proto(const cdpr_PayloadEstimate& in, recording::PayloadEstimate& out);
void to_proto(const cdpr_PoseEstimate& in, recording::PoseEstimate& out);
void to_proto(const cdpr_ControlStatus& in, recording::ControlStatus& out);
void to_proto(const cdpr_SafetyState& in, recording::SafetyState& out);
void to_proto(const cdpr_SimTruth& in, recording::SimTruth& out);
void to_proto(const cdpr_AuditRecord& in, recording::AuditRecord& out);

}  // namespace cdpr::recorder
