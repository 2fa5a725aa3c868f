#pragma once
// TopicTraits<T>: compile-time description of each idlc-generated topic type `cdpr_<Type>`:
// its TopicKind, default topic name, type descriptor, and whether the C struct is heap-free.
//
// heap_free = the C struct holds no pointer (no unbounded string, no sequence): it is copied
// with memcpy, taken from a loan into caller storage, and writing/taking it allocates nothing in
// this layer. Other types are held in OwnedSample<T>, which frees their strings and sequences.
// tests/runtime checks `heap_free` against each descriptor's serialization program.

#include <string_view>

#include "cdpr/runtime/dds/topic_kind.hpp"
#include "idl/dds/audit.h"
#include "idl/dds/control.h"
#include "idl/dds/drive.h"
#include "idl/dds/estimation.h"
#include "idl/dds/io.h"
#include "idl/dds/log.h"
#include "idl/dds/motion.h"
#include "idl/dds/safety.h"
#include "idl/dds/service.h"
#include "idl/dds/sim.h"

namespace cdpr::runtime::dds {

template <class T>
struct TopicTraits;  // specialized below for every topic type only

template <class T>
concept TopicType = requires {
  { TopicTraits<T>::kind } -> std::convertible_to<TopicKind>;
  { TopicTraits<T>::descriptor() } -> std::same_as<const dds_topic_descriptor_t*>;
};

template <class T>
concept HeapFreeTopicType = TopicType<T> && TopicTraits<T>::heap_free;

// True if the descriptor's serialization program contains a string, a sequence or an external
// member, i.e. the C struct owns heap memory. Used to cross-check TopicTraits::heap_free.
[[nodiscard]] bool descriptor_has_heap_members(const dds_topic_descriptor_t& descriptor) noexcept;

#define CDPR_DDS_TOPIC_TRAITS(c_type, topic_kind, is_heap_free)                           \
  template <>                                                                             \
  struct TopicTraits<c_type> {                                                            \
    static constexpr TopicKind kind = TopicKind::topic_kind;                              \
    static constexpr std::string_view default_name = topic_name(TopicKind::topic_kind);   \
    static constexpr bool heap_free = is_heap_free;                                       \
    static const dds_topic_descriptor_t* descriptor() noexcept { return &c_type##_desc; } \
  }

CDPR_DDS_TOPIC_TRAITS(cdpr_DriveState, drive_state, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_CableTension, cable_tension, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_DriveCommand, drive_command, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_PlatformSetpoint, platform_setpoint, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_MotionRequest, motion_request, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_MotionStatus, motion_status, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_TeleopCommand, teleop_command, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_IoCommand, io_command, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_IoState, io_state, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_PartEvent, part_event, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_PayloadEstimate, payload_estimate, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_PoseEstimate, pose_estimate, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_ControlStatus, control_status, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_SafetyState, safety_state, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_SafetyRequest, safety_request, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_ServiceStatus, service_status, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_SimTruth, sim_truth, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_SimCommand, sim_command, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_CalibrationTorque, calibration_torque, true);
CDPR_DDS_TOPIC_TRAITS(cdpr_AuditRecord, audit_record, false);
CDPR_DDS_TOPIC_TRAITS(cdpr_LogLine, log_line, true);

#undef CDPR_DDS_TOPIC_TRAITS

}  // namespace cdpr::runtime::dds
