#pragma once
// Deterministic, fully populated samples of every topic type (no field left at zero) and their
// comparison, for the round-trip tests.

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/topic_traits.hpp"

namespace cdpr::runtime::test {

template <std::size_t N>
void fill(double (&values)[N], double base) {
  for (std::size_t i = 0; i < N; ++i) values[i] = base + 0.125 * static_cast<double>(i + 1);
}
template <std::size_t N>
void fill(bool (&values)[N], bool first) {
  for (std::size_t i = 0; i < N; ++i) values[i] = ((i % 2) == 0) == first;
}

// Heap-free types: filled in place, compared bytewise (both sides start zeroed, padding stays 0).
template <class T>
struct HeapFreeSample;

template <>
struct HeapFreeSample<cdpr_DriveState> {
  static void fill(cdpr_DriveState& s) {
    s.cycle = 123456789012ULL;
    s.stamp_ns = 987654321;
    s.period_ns = 2'000'000;
    test::fill(s.q, 1.0);
    test::fill(s.qdot, -2.0);
    test::fill(s.torque_measured, 3.5);
    test::fill(s.brake_engaged, true);
    test::fill(s.enabled, false);
    s.sto = true;
    for (uint32_t i = 0; i < 8; ++i) s.drive_fault[i] = 1U << i;
  }
};
template <>
struct HeapFreeSample<cdpr_CableTension> {
  static void fill(cdpr_CableTension& s) {
    s.cycle = 42;
    s.stamp_ns = 84;
    test::fill(s.t, 500.0);
    for (int i = 0; i < 8; ++i) s.sensor_status[i] = static_cast<cdpr_SensorStatus>(i % 4);
  }
};
template <>
struct HeapFreeSample<cdpr_DriveCommand> {
  static void fill(cdpr_DriveCommand& s) {
    s.cycle = 7;
    test::fill(s.torque, -0.5);
    s.enable = true;
  }
};
template <>
struct HeapFreeSample<cdpr_PlatformSetpoint> {
  static void fill(cdpr_PlatformSetpoint& s) {
    s.cycle = 9;
    test::fill(s.position, 0.1);
    test::fill(s.orientation, 0.5);
    test::fill(s.twist, 0.01);
    test::fill(s.acceleration, 0.02);
    s.tool_axis = 0.45;
    s.tool_axis_speed = 0.05;
    s.program_line = 17;
    s.mode = cdpr_MOTION_MODE_TELEOP;
  }
};
template <>
struct HeapFreeSample<cdpr_TeleopCommand> {
  static void fill(cdpr_TeleopCommand& s) {
    s.seq = 31;
    test::fill(s.twist, -0.75);
    s.dead_man = true;
    std::strncpy(s.operator_id, "operator-7", sizeof s.operator_id - 1);
  }
};
template <>
struct HeapFreeSample<cdpr_IoCommand> {
  static void fill(cdpr_IoCommand& s) {
    s.request_id = 3;
    s.cycle = 1000;
    s.apply_mask = cdpr_IO_APPLY_MAGNETS | cdpr_IO_APPLY_TOOL_AXIS;
    s.magnet_count = 5;
    test::fill(s.magnet_on, true);
    s.water_jet_on = true;
    s.tool_axis_target = 0.3;
  }
};
template <>
struct HeapFreeSample<cdpr_IoState> {
  static void fill(cdpr_IoState& s) {
    s.unit = 2;
    s.cycle = 55;
    s.magnet_count = 5;
    test::fill(s.magnet_on, true);
    test::fill(s.magnet_holding, false);
    s.water_jet_on = true;
    s.water_jet_pressure = 3e5;
    s.tool_axis_position = 0.2;
    s.tool_axis_target = 0.25;
    s.tool_axis_moving = true;
  }
};
template <>
struct HeapFreeSample<cdpr_PayloadEstimate> {
  static void fill(cdpr_PayloadEstimate& s) {
    s.cycle = 11;
    s.mass = 615.0;
    s.payload_mass = 249.0;
    test::fill(s.center_of_mass, 0.09);
    s.model = cdpr_PAYLOAD_MODEL_PULLEYS;
    s.source = cdpr_TENSION_SOURCE_RAW_TORQUES;
    s.valid = true;
  }
};
template <>
struct HeapFreeSample<cdpr_PoseEstimate> {
  static void fill(cdpr_PoseEstimate& s) {
    s.cycle = 12;
    test::fill(s.position, -0.3);
    test::fill(s.orientation, 0.25);
    s.residual = 1e-6;
    s.iterations = 4;
    s.valid = true;
    s.failure = cdpr_POSE_FAILURE_RESIDUAL_TOO_LARGE;
  }
};
template <>
struct HeapFreeSample<cdpr_ControlStatus> {
  static void fill(cdpr_ControlStatus& s) {
    s.cycle = 13;
    test::fill(s.e_q, 0.001);
    test::fill(s.tau_c, 1.0);
    test::fill(s.tau_da, 2.0);
    test::fill(s.tau_fc, 0.3);
    test::fill(s.tau, 3.3);
    test::fill(s.delta_q_e, 0.002);
    test::fill(s.alpha, 0.4);
    test::fill(s.t_desired, 600.0);
    s.tda_feasible = true;
    s.tda_polygon_area = 1234.5;
    test::fill(s.lambda, -10.0);
    s.compute_time_ns = 45000;
  }
};
template <>
struct HeapFreeSample<cdpr_SimTruth> {
  static void fill(cdpr_SimTruth& s) {
    s.cycle = 14;
    test::fill(s.position, 1.5);
    test::fill(s.orientation, 0.7);
    test::fill(s.twist, 0.2);
    test::fill(s.tension, 450.0);
    test::fill(s.slack, false);
    s.payload_mass = 122.0;
    test::fill(s.payload_center_of_mass, 0.01);
    std::strncpy(s.attached_plate_id, "M2", sizeof s.attached_plate_id - 1);
  }
};
template <>
struct HeapFreeSample<cdpr_SimCommand> {
  static void fill(cdpr_SimCommand& s) {
    s.request_id = 15;
    s.fault = cdpr_SIM_FAULT_PUSH_WRENCH_RAMP;
    s.index = -1;
    test::fill(s.wrench, -30.0);
    s.ramp_rate = 0.5;
    s.duration = 2.0;
    s.noise_stddev = 5.0;
  }
};

// Types with strings / sequences: filled through OwnedSample, compared field by field.
template <class T>
struct OwnedSampleFactory;

inline void expect_string(const char* expected, const char* actual) {
  EXPECT_EQ(dds::view(expected), dds::view(actual));
}

template <>
struct OwnedSampleFactory<cdpr_MotionRequest> {
  static void fill(dds::OwnedSample<cdpr_MotionRequest>& s) {
    s->request_id = 101;
    s->kind = cdpr_MOTION_REQUEST_LOAD_PROGRAM;
    dds::assign_string(s->program_name, "raster");
    dds::assign_string(s->program_text, std::string(20000, 'G') + "\nG1 X100 Y0 F600\nM2\n");  // large, unbounded
    test::fill(s->target_pose, 0.3);
    s->speed_fraction = 0.5;
    dds::assign_string(s->operator_id, "alice");
  }
  static void expect_equal(const cdpr_MotionRequest& a, const cdpr_MotionRequest& b) {
    EXPECT_EQ(a.request_id, b.request_id);
    EXPECT_EQ(a.kind, b.kind);
    expect_string(a.program_name, b.program_name);
    expect_string(a.program_text, b.program_text);
    EXPECT_EQ(0, std::memcmp(a.target_pose, b.target_pose, sizeof a.target_pose));
    EXPECT_EQ(a.speed_fraction, b.speed_fraction);
    expect_string(a.operator_id, b.operator_id);
  }
};
template <>
struct OwnedSampleFactory<cdpr_MotionStatus> {
  static void fill(dds::OwnedSample<cdpr_MotionStatus>& s) {
    s->cycle = 102;
    s->state = cdpr_MOTION_STATE_ERROR;
    dds::assign_string(s->program_name, "raster");
    s->line = 12;
    s->line_count = 40;
    s->progress = 0.3;
    dds::assign_string(s->error_text, "line 12:5: F = -1: expected > 0");
    s->error_line = 12;
    s->error_column = 5;
    s->last_request_id = 101;
    s->last_request_accepted = false;
    dds::assign_string(s->last_request_reason, "program rejected");
    dds::assign_string(s->teleop_operator, "bob");
  }
  static void expect_equal(const cdpr_MotionStatus& a, const cdpr_MotionStatus& b) {
    EXPECT_EQ(a.cycle, b.cycle);
    EXPECT_EQ(a.state, b.state);
    expect_string(a.program_name, b.program_name);
    EXPECT_EQ(a.line, b.line);
    EXPECT_EQ(a.line_count, b.line_count);
    EXPECT_EQ(a.progress, b.progress);
    expect_string(a.error_text, b.error_text);
    EXPECT_EQ(a.error_line, b.error_line);
    EXPECT_EQ(a.error_column, b.error_column);
    EXPECT_EQ(a.last_request_id, b.last_request_id);
    EXPECT_EQ(a.last_request_accepted, b.last_request_accepted);
    expect_string(a.last_request_reason, b.last_request_reason);
    expect_string(a.teleop_operator, b.teleop_operator);
  }
};
template <>
struct OwnedSampleFactory<cdpr_PartEvent> {
  static void fill(dds::OwnedSample<cdpr_PartEvent>& s) {
    s->id = 103;
    s->kind = cdpr_PART_EVENT_PLACED;
    s->cycle = 5000;
    s->stamp_ns = 10'000'000'000;
    dds::assign_string(s->plate_id, "M1");
    dds::assign_string(s->category, "steel-10mm");
    s->mass = 122.0;
    test::fill(s->center_of_mass, 0.02);
    test::fill(s->pick_pose, -0.3);
    test::fill(s->place_pose, 0.3);
    s->program_line = 22;
  }
  static void expect_equal(const cdpr_PartEvent& a, const cdpr_PartEvent& b) {
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.cycle, b.cycle);
    EXPECT_EQ(a.stamp_ns, b.stamp_ns);
    expect_string(a.plate_id, b.plate_id);
    expect_string(a.category, b.category);
    EXPECT_EQ(a.mass, b.mass);
    EXPECT_EQ(0, std::memcmp(a.center_of_mass, b.center_of_mass, sizeof a.center_of_mass));
    EXPECT_EQ(0, std::memcmp(a.pick_pose, b.pick_pose, sizeof a.pick_pose));
    EXPECT_EQ(0, std::memcmp(a.place_pose, b.place_pose, sizeof a.place_pose));
    EXPECT_EQ(a.program_line, b.program_line);
  }
};
template <>
struct OwnedSampleFactory<cdpr_SafetyState> {
  static void fill(dds::OwnedSample<cdpr_SafetyState>& s) {
    s->seq = 104;
    s->cycle = 6000;
    s->state = cdpr_SAFETY_STOPPED;
    s->stop_category = cdpr_STOP_CATEGORY_SS1;
    auto& causes = dds::allocate_sequence(s->causes, 3);
    for (uint32_t i = 0; i < causes._length; ++i) {
      causes._buffer[i].code = static_cast<cdpr_SafetyCauseCode>(i + 1);
      causes._buffer[i].category = cdpr_STOP_CATEGORY_STO;
      dds::assign_string(causes._buffer[i].text, "cable " + std::to_string(i + 1) + ": t = 20 N, expected >= 50 N");
      causes._buffer[i].cycle = 5990 + i;
      causes._buffer[i].stamp_ns = 1000 + i;
      causes._buffer[i].active = (i % 2) == 0;
    }
    s->latched = true;
    s->reset_allowed = false;
  }
  static void expect_equal(const cdpr_SafetyState& a, const cdpr_SafetyState& b) {
    EXPECT_EQ(a.seq, b.seq);
    EXPECT_EQ(a.cycle, b.cycle);
    EXPECT_EQ(a.state, b.state);
    EXPECT_EQ(a.stop_category, b.stop_category);
    ASSERT_EQ(a.causes._length, b.causes._length);
    for (uint32_t i = 0; i < a.causes._length; ++i) {
      EXPECT_EQ(a.causes._buffer[i].code, b.causes._buffer[i].code);
      EXPECT_EQ(a.causes._buffer[i].category, b.causes._buffer[i].category);
      expect_string(a.causes._buffer[i].text, b.causes._buffer[i].text);
      EXPECT_EQ(a.causes._buffer[i].cycle, b.causes._buffer[i].cycle);
      EXPECT_EQ(a.causes._buffer[i].stamp_ns, b.causes._buffer[i].stamp_ns);
      EXPECT_EQ(a.causes._buffer[i].active, b.causes._buffer[i].active);
    }
    EXPECT_EQ(a.latched, b.latched);
    EXPECT_EQ(a.reset_allowed, b.reset_allowed);
  }
};
template <>
struct OwnedSampleFactory<cdpr_SafetyRequest> {
  static void fill(dds::OwnedSample<cdpr_SafetyRequest>& s) {
    s->request_id = 105;
    s->kind = cdpr_SAFETY_REQUEST_RESET;
    dds::assign_string(s->operator_id, "carol");
    s->category = cdpr_STOP_CATEGORY_STO;
    dds::assign_string(s->reason, "causes cleared");
  }
  static void expect_equal(const cdpr_SafetyRequest& a, const cdpr_SafetyRequest& b) {
    EXPECT_EQ(a.request_id, b.request_id);
    EXPECT_EQ(a.kind, b.kind);
    expect_string(a.operator_id, b.operator_id);
    EXPECT_EQ(a.category, b.category);
    expect_string(a.reason, b.reason);
  }
};
template <>
struct OwnedSampleFactory<cdpr_ServiceStatus> {
  static void fill(dds::OwnedSample<cdpr_ServiceStatus>& s) {
    dds::assign_string(s->name, "control");
    s->state = cdpr_LIFECYCLE_ACTIVE;
    dds::assign_string(s->message, "");
    dds::assign_string(s->version, "0.1.0");
    s->pid = 4242;
    s->uptime_ns = 1'000'000'000;
    s->last_cycle = 777;
    s->cycles = 776;
    s->missed_deadlines = 2;
    s->compute_p50_ns = 30000;
    s->compute_p99_ns = 60000;
    s->compute_max_ns = 90000;
  }
  static void expect_equal(const cdpr_ServiceStatus& a, const cdpr_ServiceStatus& b) {
    expect_string(a.name, b.name);
    EXPECT_EQ(a.state, b.state);
    expect_string(a.message, b.message);
    expect_string(a.version, b.version);
    EXPECT_EQ(a.pid, b.pid);
    EXPECT_EQ(a.uptime_ns, b.uptime_ns);
    EXPECT_EQ(a.last_cycle, b.last_cycle);
    EXPECT_EQ(a.cycles, b.cycles);
    EXPECT_EQ(a.missed_deadlines, b.missed_deadlines);
    EXPECT_EQ(a.compute_p50_ns, b.compute_p50_ns);
    EXPECT_EQ(a.compute_p99_ns, b.compute_p99_ns);
    EXPECT_EQ(a.compute_max_ns, b.compute_max_ns);
  }
};

}  // namespace cdpr::runtime::test
