#include "cdpr/recorder/topic_conversion.hpp"

#include <cstddef>
#include <cstring>
#include <string_view>

namespace cdpr::recorder {
namespace {

template <class Field, class T, std::size_t N>
void copy(const T (&in)[N], Field* out) {
  out->Clear();
  out->Reserve(static_cast<int>(N));
  for (const T& v : in) out->Add(v);
}

template <class Field, class T, std::size_t N, class Convert>
void copy(const T (&in)[N], Field* out, Convert convert) {
  out->Clear();
  out->Reserve(static_cast<int>(N));
  for (const T& v : in) out->Add(convert(v));
}

const char* text(const char* s) { return s != nullptr ? s : ""; }

}  // namespace

void to_proto(const cdpr_DriveState& in, recording::DriveState& out) {
  out.set_cycle(in.cycle);
  out.set_stamp_ns(in.stamp_ns);
  out.set_period_ns(in.period_ns);
  copy(in.q, out.mutable_q());
  copy(in.qdot, out.mutable_qdot());
  copy(in.torque_measured, out.mutable_torque_measured());
  copy(in.brake_engaged, out.mutable_brake_engaged());
  copy(in.enabled, out.mutable_enabled());
  out.set_sto(in.sto);
  copy(in.drive_fault, out.mutable_drive_fault());
}

void to_proto(const cdpr_CableTension& in, recording::CableTension& out) {
  out.set_cycle(in.cycle);
  out.set_stamp_ns(in.stamp_ns);
  copy(in.t, out.mutable_t());
  copy(in.sensor_status, out.mutable_sensor_status(), [](cdpr_SensorStatus s) { return static_cast<int>(s); });
}

void to_proto(const cdpr_PlatformSetpoint& in, recording::PlatformSetpoint& out) {
  out.set_cycle(in.cycle);
  copy(in.position, out.mutable_position());
  copy(in.orientation, out.mutable_orientation());
  copy(in.twist, out.mutable_twist());
  copy(in.acceleration, out.mutable_acceleration());
  out.set_tool_axis(in.tool_axis);
  out.set_tool_axis_speed(in.tool_axis_speed);
  out.set_program_line(in.program_line);
  out.set_mode(static_cast<recording::MotionMode>(in.mode));
}

void to_proto(const cdpr_MotionStatus& in, recording::MotionStatus& out) {
  out.set_cycle(in.cycle);
  out.set_state(static_cast<recording::MotionState>(in.state));
  out.set_program_name(text(in.program_name));
  out.set_line(in.line);
  out.set_line_count(in.line_count);
  out.set_progress(in.progress);
  out.set_error_text(text(in.error_text));
  out.set_error_line(in.error_line);
  out.set_error_column(in.error_column);
  out.set_last_request_id(in.last_request_id);
  out.set_last_request_accepted(in.last_request_accepted);
  out.set_last_request_reason(text(in.last_request_reason));
  out.set_teleop_operator(text(in.teleop_operator));
  out.set_work_offset(in.work_offset);
  copy(in.work_origin, out.mutable_work_origin());
  out.set_work_piece(text(in.work_piece));
}

void to_proto(const cdpr_PayloadEstimate& in, recording::PayloadEstimate& out) {
  out.set_cycle(in.cycle);
  out.set_mass(in.mass);
  out.set_payload_mass(in.payload_mass);
  copy(in.center_of_mass, out.mutable_center_of_mass());
  out.set_model(static_cast<recording::PayloadModel>(in.model));
  out.set_source(static_cast<recording::TensionSource>(in.source));
  out.set_valid(in.valid);
}

void to_proto(const cdpr_PoseEstimate& in, recording::PoseEstimate& out) {
  out.set_cycle(in.cycle);
  copy(in.position, out.mutable_position());
  copy(in.orientation, out.mutable_orientation());
  out.set_residual(in.residual);
  out.set_iterations(in.iterations);
  out.set_valid(in.valid);
  out.set_failure(static_cast<recording::PoseFailure>(in.failure));
}

void to_proto(const cdpr_ControlStatus& in, recording::ControlStatus& out) {
  out.set_cycle(in.cycle);
  copy(in.e_q, out.mutable_e_q());
  copy(in.tau_c, out.mutable_tau_c());
  copy(in.tau_da, out.mutable_tau_da());
  copy(in.tau_fc, out.mutable_tau_fc());
  copy(in.tau, out.mutable_tau());
  copy(in.delta_q_e, out.mutable_delta_q_e());
  copy(in.alpha, out.mutable_alpha());
  copy(in.t_desired, out.mutable_t_desired());
  out.set_tda_feasible(in.tda_feasible);
  out.set_tda_polygon_area(in.tda_polygon_area);
  copy(in.lambda, out.mutable_lambda());
  out.set_compute_time_ns(in.compute_time_ns);
  out.set_mode(static_cast<std::uint32_t>(in.mode));
  out.set_calibration_session(in.calibration_session);
  out.set_calibration_refusal(static_cast<std::uint32_t>(in.calibration_refusal));
}

void to_proto(const cdpr_SafetyState& in, recording::SafetyState& out) {
  out.set_seq(in.seq);
  out.set_cycle(in.cycle);
  out.set_state(static_cast<recording::SafetyStateKind>(in.state));
  out.set_stop_category(static_cast<recording::StopCategory>(in.stop_category));
  out.clear_causes();
  for (std::uint32_t i = 0; i < in.causes._length; ++i) {
    const cdpr_SafetyCause& c = in.causes._buffer[i];
    recording::SafetyCause* cause = out.add_causes();
    cause->set_code(static_cast<recording::SafetyCauseCode>(c.code));
    cause->set_category(static_cast<recording::StopCategory>(c.category));
    cause->set_text(text(c.text));
    cause->set_cycle(c.cycle);
    cause->set_stamp_ns(c.stamp_ns);
    cause->set_active(c.active);
  }
  out.set_latched(in.latched);
  out.set_reset_allowed(in.reset_allowed);
}

void to_proto(const cdpr_SimTruth& in, recording::SimTruth& out) {
  out.set_cycle(in.cycle);
  copy(in.position, out.mutable_position());
  copy(in.orientation, out.mutable_orientation());
  copy(in.twist, out.mutable_twist());
  copy(in.tension, out.mutable_tension());
  copy(in.slack, out.mutable_slack());
  out.set_payload_mass(in.payload_mass);
  copy(in.payload_center_of_mass, out.mutable_payload_center_of_mass());
  out.set_attached_plate_id(in.attached_plate_id, strnlen(in.attached_plate_id, sizeof in.attached_plate_id));
}

void to_proto(const cdpr_AuditRecord& in, recording::AuditRecord& out) {
  out.set_stamp_ns(in.stamp_ns);
  out.set_time(text(in.time));
  out.set_command(text(in.command));
  out.set_answer(text(in.answer));
  out.set_reason(text(in.reason));
  out.set_detail(text(in.detail));
  out.set_role(text(in.role));
  out.set_name(text(in.name));
  out.set_address(text(in.address));
  out.set_session(in.session);
}

}  // namespace cdpr::recorder
