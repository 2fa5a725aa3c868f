// report_sample_writer OUT.mcap: a synthetic 10 s ROMP-like recording at 500 Hz with every topic
// `cdpr report` plots (DriveState, ControlStatus, SimTruth, PlatformSetpoint, PayloadEstimate,
// SafetyState), written through the recorder's own path (to_proto + RecordingFiles), for the
// browser test of the report. A stop (SS1 then STO) happens at t = 8 s.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>

#include "cdpr/proto/recording.pb.h"
#include "cdpr/recorder/recording_files.hpp"
#include "cdpr/recorder/topic_conversion.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: report_sample_writer OUT.mcap\n");
    return 2;
  }
  try {
    namespace fs = std::filesystem;
    namespace rec = cdpr::recording;
    const fs::path out = fs::absolute(argv[1]);
    cdpr::recorder::RotationOptions options;
    options.directory = out.parent_path();
    options.prefix = "report-sample";
    options.max_file_bytes = 0;
    const cdpr::mcap::Metadata meta{{"cell", "romp"}, {"tension_min", "50"}, {"tension_max", "1500"}, {"tension_trip", "1800"}};
    std::vector<fs::path> written;
    {
      cdpr::recorder::RecordingFiles files(options, {{"/DriveState", rec::DriveState::descriptor(), meta},
                                                     {"/ControlStatus", rec::ControlStatus::descriptor(), meta},
                                                     {"/SimTruth", rec::SimTruth::descriptor(), meta},
                                                     {"/PlatformSetpoint", rec::PlatformSetpoint::descriptor(), meta},
                                                     {"/PayloadEstimate", rec::PayloadEstimate::descriptor(), meta},
                                                     {"/SafetyState", rec::SafetyState::descriptor(), meta}});
      rec::DriveState drive;
      rec::ControlStatus control;
      rec::SimTruth truth;
      rec::PlatformSetpoint setpoint;
      rec::PayloadEstimate estimate;
      rec::SafetyState safety;
      for (std::uint64_t k = 0; k < 5000; ++k) {
        const double t = 0.002 * static_cast<double>(k);
        const std::uint64_t stamp = k * 2'000'000;
        const std::uint64_t log = 1'700'000'000'000'000'000ULL + stamp;
        cdpr_DriveState d{};
        d.cycle = k;
        d.stamp_ns = static_cast<std::int64_t>(stamp);
        d.period_ns = 2'000'000;
        cdpr::recorder::to_proto(d, drive);
        files.write(0, drive, log, stamp);
        cdpr_ControlStatus c{};
        c.cycle = k;
        for (int i = 0; i < 8; ++i) {
          c.e_q[i] = 1e-3 * std::sin(2 * M_PI * 0.5 * t + i);
          c.alpha[i] = 0.5 + 0.4 * std::sin(0.3 * t + i);
        }
        c.tda_feasible = true;
        c.tda_polygon_area = 5e4 + 1e4 * std::cos(t);
        c.lambda[0] = 100 * std::sin(t);
        c.lambda[1] = 80 * std::cos(t);
        cdpr::recorder::to_proto(c, control);
        files.write(1, control, log + 1000, stamp);
        cdpr_PlatformSetpoint s{};
        s.cycle = k;
        s.position[0] = 0.1 * std::sin(0.5 * t);
        s.position[1] = 0.05 * std::cos(0.5 * t);
        s.position[2] = 1.0;
        s.orientation[0] = 1.0;
        cdpr::recorder::to_proto(s, setpoint);
        files.write(3, setpoint, log + 500, stamp);
        cdpr_SimTruth x{};
        x.cycle = k;
        for (int i = 0; i < 3; ++i) x.position[i] = s.position[i] + 0.001 * std::sin(3 * t + i);
        x.orientation[0] = 1.0;
        for (int i = 0; i < 8; ++i) x.tension[i] = 600 + 200 * std::sin(0.7 * t + i);
        x.payload_mass = t < 4.0 ? 0.0 : 12.0;
        cdpr::recorder::to_proto(x, truth);
        files.write(2, truth, log + 1500, stamp);
        if (k % 10 == 0) {
          cdpr_PayloadEstimate p{};
          p.cycle = k;
          p.payload_mass = x.payload_mass + 0.3 * std::sin(5 * t);
          p.mass = 40 + p.payload_mass;
          p.valid = true;
          cdpr::recorder::to_proto(p, estimate);
          files.write(4, estimate, log + 1800, stamp);
        }
        if (k == 0 || k == 4000 || k == 4400) {
          char text[] = "tension 1820.0 N above the trip limit 1800.0 N (cable 3)";
          cdpr_SafetyCause cause{};
          cause.code = cdpr_SAFETY_CAUSE_TENSION_HIGH;
          cause.category = cdpr_STOP_CATEGORY_SS1;
          cause.text = text;
          cause.cycle = 4000;
          cause.active = true;
          cdpr_SafetyState st{};
          st.seq = k / 4000 + 1;
          st.cycle = k;
          st.state = k == 0 ? cdpr_SAFETY_NORMAL : (k == 4000 ? cdpr_SAFETY_STOPPING : cdpr_SAFETY_STOPPED);
          st.stop_category = k == 0 ? cdpr_STOP_CATEGORY_NONE : cdpr_STOP_CATEGORY_SS1;
          if (k > 0) {
            st.causes._buffer = &cause;
            st.causes._length = 1;
            st.latched = true;
          }
          cdpr::recorder::to_proto(st, safety);
          files.write(5, safety, log + 1900, stamp);
        }
      }
      files.close();
      written = files.files_written();
    }
    fs::rename(written.at(0), out);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "report_sample_writer: %s\n", error.what());
    return 1;
  }
}
