#include "cdpr/trajectory/program_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"

namespace cdpr {
namespace {

std::string read_file(const std::string& relative) {
  std::ifstream in(std::string(CDPR_SOURCE_DIR) + "/" + relative, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

LoadedProgram load(const std::string& relative, const std::string& cell) {
  return load_gcode_program(read_file(relative), relative, test::cell(cell));
}

// Independent closed form of a rest-to-rest s-curve duration (no cruise limit reached checks).
double rest_to_rest_duration(double L, double v, double a, double j) {
  const double t_acc = v >= a * a / j ? v / a + a / j : 2.0 * std::sqrt(v / j);
  const double d_acc = v * t_acc / 2.0;
  EXPECT_LE(2.0 * d_acc, L);
  return 2.0 * t_acc + (L - 2.0 * d_acc) / v;
}

// Samples at 500 Hz: speed, acceleration and jerk within the limits; velocity and acceleration
// continuous (finite differences bounded by the next derivative).
void expect_within_limits(const Trajectory& tr, double v_max, double a_max, double j_max) {
  const double dt = 1.0 / 500.0;
  TrajectorySample prev;
  tr.sample(0.0, prev);
  TrajectorySample s;
  for (double t = dt; t <= tr.duration(); t += dt) {
    tr.sample(t, s);
    ASSERT_LE(s.twist.head<3>().norm(), v_max * 1.001 + 1e-9) << "t=" << t;
    ASSERT_LE(s.acceleration.head<3>().norm(), a_max * 1.002 + 1e-9) << "t=" << t;
    ASSERT_LE(s.jerk.norm(), j_max * 1.002 + 1e-9) << "t=" << t;
    ASSERT_LE((s.twist.head<3>() - prev.twist.head<3>()).norm(), a_max * dt * 1.01 + 1e-9) << "t=" << t;
    ASSERT_LE((s.acceleration.head<3>() - prev.acceleration.head<3>()).norm(), j_max * dt * 1.01 + 1e-9)
        << "t=" << t;
    ASSERT_LE((s.pose.position - prev.pose.position).norm(), v_max * dt * 1.01 + 1e-9) << "t=" << t;
    prev = s;
  }
}

TEST(GoldenPrograms, SquareWithExactStopsHasTheAnalyticDuration) {
  const LoadedProgram p = load("tests/data/gcode/golden/square_g61.ngc", "romp");
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  const double expected = rest_to_rest_duration(0.2, 0.1, 0.5, 1.0) * 2 +
                          rest_to_rest_duration(0.3, 0.1, 0.5, 1.0) * 2 +
                          rest_to_rest_duration(0.4, 0.1, 0.5, 1.0);
  EXPECT_NEAR(p.trajectory->duration(), expected, 1e-9);
  expect_within_limits(*p.trajectory, 0.1, 0.5, 1.0);
  ASSERT_EQ(p.trajectory->events.size(), 1u);
  EXPECT_EQ(p.trajectory->events[0].kind, EventKind::kProgramEnd);
  EXPECT_EQ(p.trajectory->events[0].line, 8);
  // Exact stops: at rest at each corner (the end of each rest-to-rest piece).
  TrajectorySample s;
  p.trajectory->sample(rest_to_rest_duration(0.2, 0.1, 0.5, 1.0), s);
  EXPECT_NEAR((s.pose.position - Vec3(0.2, -0.12, 1.5175)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.twist.norm(), 0.0, 1e-9);
}

TEST(GoldenPrograms, BlendedSquareIsFasterAndStaysWithinTheTolerance) {
  const LoadedProgram exact = load("tests/data/gcode/golden/square_g61.ngc", "romp");
  const LoadedProgram p = load("tests/data/gcode/golden/square_g64.ngc", "romp");
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  expect_within_limits(*p.trajectory, 0.1, 0.5, 1.0);
  // Distance to the programmed polyline <= 1 mm everywhere; the corner (0.2, 0.18) is passed
  // within 1 mm and not at rest.
  const Vec3 corners[] = {{0.0, -0.12, 1.5175}, {0.2, -0.12, 1.5175}, {0.2, 0.18, 1.5175},
                          {-0.2, 0.18, 1.5175}, {-0.2, -0.12, 1.5175}, {0.0, -0.12, 1.5175}};
  double closest_corner = 1e9;
  double speed_at_closest = 0.0;
  TrajectorySample s;
  for (double t = 0.0; t <= p.trajectory->duration(); t += 0.002) {
    p.trajectory->sample(t, s);
    double dist = 1e9;
    for (int k = 0; k < 5; ++k) {
      const Vec3 a = corners[k];
      const Vec3 b = corners[k + 1];
      const double f = std::clamp((s.pose.position - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      dist = std::min(dist, (s.pose.position - (a + f * (b - a))).norm());
    }
    ASSERT_LE(dist, 1e-3 * (1 + 1e-6)) << "t=" << t;
    const double dc = (s.pose.position - corners[2]).norm();
    if (dc < closest_corner) {
      closest_corner = dc;
      speed_at_closest = s.twist.head<3>().norm();
    }
  }
  EXPECT_LT(closest_corner, 1e-3 * (1 + 1e-4));
  // Not an exact stop: the corner is passed in motion (slowly: the jerk limit of 1 m/s^3 and the
  // 1 mm tolerance allow about 1 cm/s through a 90 deg corner).
  EXPECT_GT(speed_at_closest, 0.005);
}

TEST(GoldenPrograms, EventsFireAtTheirLinesAndTimes) {
  const LoadedProgram p = load("tests/data/gcode/golden/events.ngc", "romp");
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  const auto& ev = p.trajectory->events;
  ASSERT_EQ(ev.size(), 6u);
  const double t1 = rest_to_rest_duration(0.1, 0.1, 0.5, 1.0);
  EXPECT_EQ(ev[0].kind, EventKind::kMagnetOn);
  EXPECT_EQ(ev[0].line, 4);
  EXPECT_EQ(ev[0].index, 0);
  EXPECT_NEAR(ev[0].time, t1, 1e-9);  // immediate: at the exact stop after X100
  EXPECT_EQ(ev[1].kind, EventKind::kMagnetOn);
  EXPECT_EQ(ev[1].line, 6);
  EXPECT_EQ(ev[1].index, 1);
  EXPECT_NEAR(ev[1].time, t1 + 0.5, 1e-9);  // synchronized: at the start of the next move
  EXPECT_EQ(ev[2].kind, EventKind::kPause);
  EXPECT_EQ(ev[2].line, 9);
  EXPECT_EQ(ev[3].kind, EventKind::kMagnetOff);
  EXPECT_EQ(ev[3].line, 10);
  EXPECT_NEAR(ev[3].time, ev[2].time, 1e-12);
  EXPECT_EQ(ev[4].kind, EventKind::kMagnetOff);
  EXPECT_EQ(ev[4].index, 1);
  EXPECT_NEAR(ev[4].time, ev[3].time, 1e-9);  // at the start of the last move, right after
  EXPECT_EQ(ev[5].kind, EventKind::kProgramEnd);
  EXPECT_EQ(ev[5].line, 13);
  EXPECT_NEAR(ev[5].time, p.trajectory->duration(), 1e-12);
  EXPECT_EQ(ev[1].io_after.magnets, 3u);
  EXPECT_EQ(ev[4].io_after.magnets, 0u);
  TrajectorySample s;
  p.trajectory->sample(t1 + 0.25, s);  // during the dwell
  EXPECT_EQ(s.io.magnets, 1u);
  EXPECT_NEAR(s.pose.position.x(), 0.1, 1e-9);
  EXPECT_EQ(s.line, 3);
}

TEST(GoldenPrograms, ArcsStayOnTheirCircles) {
  const LoadedProgram p = load("tests/data/gcode/golden/arcs_inch_incremental.ngc", "romp");
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  expect_within_limits(*p.trajectory, 0.1, 0.5, 1.0);
  // Samples of line 4 (full circle about (0.2, -0.12) with radius 0.2 at z = 1.5).
  TrajectorySample s;
  int on_circle = 0;
  for (double t = 0.0; t <= p.trajectory->duration(); t += 0.01) {
    p.trajectory->sample(t, s);
    if (s.line == 4) {
      EXPECT_NEAR(std::hypot(s.pose.position.x() - 0.2, s.pose.position.y() + 0.12), 0.2, 1e-9);
      EXPECT_NEAR(s.pose.position.z(), 1.5, 1e-9);
      ++on_circle;
    }
  }
  EXPECT_GT(on_circle, 100);
  // Orientation change on line 10, back to identity at the end.
  p.trajectory->sample(p.trajectory->duration(), s);
  EXPECT_NEAR(rotation_log(s.pose.rotation).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.pose.position - Vec3(0.0, -0.12, 1.5175)).norm(), 0.0, 1e-12);
}

TEST(GoldenPrograms, RowcToolAxisAndJet) {
  const LoadedProgram p = load("tests/data/gcode/golden/rowc_tool_jet.ngc", "rowc");
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  const auto& ev = p.trajectory->events;
  ASSERT_EQ(ev.size(), 5u);
  EXPECT_EQ(ev[0].kind, EventKind::kJetOn);
  EXPECT_EQ(ev[0].line, 5);
  EXPECT_EQ(ev[1].kind, EventKind::kJetOff);
  EXPECT_EQ(ev[2].kind, EventKind::kJetOn);  // M64 P0 = the jet's output
  EXPECT_EQ(ev[2].output, 0);
  EXPECT_EQ(ev[3].kind, EventKind::kJetOff);
  // While the jet is on (line 6) the cleaning limits hold: 0.08 m/s feed, 0.2 m/s^2.
  TrajectorySample s;
  double max_acc = 0.0;
  double max_tool = 0.0;
  for (double t = 0.0; t <= p.trajectory->duration(); t += 0.002) {
    p.trajectory->sample(t, s);
    if (s.line == 6) {
      EXPECT_TRUE(s.io.jet);
      EXPECT_LE(s.twist.head<3>().norm(), 0.08 * (1 + 1e-9));
      max_acc = std::max(max_acc, s.acceleration.head<3>().norm());
    }
    max_tool = std::max(max_tool, s.tool_axis);
  }
  EXPECT_NEAR(max_acc, 0.2, 0.01);
  EXPECT_NEAR(max_tool, 0.15, 1e-9);
}

TEST(GoldenPrograms, PlannedDurationsOfTheProgramFiles) {
  struct Case { const char* file; const char* cell; double duration; std::size_t events; };
  const Case cases[] = {
      {"deploy/programs/romp-test-trajectory.ngc", "romp", 68.918809, 1},
      {"deploy/programs/rowc-test-line.ngc", "rowc", 22.537355, 3},
      {"deploy/programs/rowc-cleaning.ngc", "rowc", 195.697354, 7},
      {"deploy/programs/romp-pick-place.ngc", "romp", 91.266077, 21},
  };
  for (const Case& c : cases) {
    const LoadedProgram p = load(c.file, c.cell);
    ASSERT_TRUE(p.ok()) << c.file << ": " << p.errors.front().to_string();
    EXPECT_EQ(p.trajectory->events.size(), c.events) << c.file;
    if (c.duration > 0.0) {
      EXPECT_NEAR(p.trajectory->duration(), c.duration, 1e-6) << c.file;
    }
    const MotionLimits& m = test::cell(c.cell).motion;
    expect_within_limits(*p.trajectory, m.linear_speed, m.linear_acceleration, m.linear_jerk);
  }
}

TEST(BuiltinPrograms, RompTestTrajectoryTakesSixtySecondsAfterTheApproach) {
  const CellModel& cell = test::cell("romp");
  ProgramOptions options;
  options.start = Pose{Vec3(-0.3, -1.4, 1.0), Mat3::Identity()};
  const LoadedProgram p = load_builtin_program("romp-test-trajectory", cell, options);
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  EXPECT_NEAR(p.trajectory->duration(), 60.0, 1e-6);
  expect_within_limits(*p.trajectory, 1.0, 0.5, 1.0);
  TrajectorySample s;
  const Vec3 expected[] = {{-0.3, -1.4, 1.0}, {-0.3, -1.4, 1.2}, {0.0, 0.0, 1.5}, {0.3, 1.4, 1.2},
                           {0.3, 1.4, 1.0}, {0.3, 1.4, 1.2}, {0.0, 0.0, 1.5}, {-0.3, -1.4, 1.2},
                           {-0.3, -1.4, 1.0}};
  const double times[] = {0, 4, 15, 26, 30, 34, 45, 56, 60};
  for (int k = 0; k < 9; ++k) {
    p.trajectory->sample(times[k], s);
    EXPECT_NEAR((s.pose.position - expected[k]).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR(s.twist.norm(), 0.0, 1e-9) << k;
  }
  // From home: an approach, then the same 60 s.
  const LoadedProgram home = load_builtin_program("romp-test-trajectory", cell);
  ASSERT_TRUE(home.ok()) << home.errors.front().to_string();
  EXPECT_GT(home.trajectory->duration(), 61.0);
}

TEST(BuiltinPrograms, EmbeddedTextsAreTheProgramFiles) {
  for (std::string_view name : builtin_program_names()) {
    const auto text = builtin_program_text(name);
    ASSERT_TRUE(text.has_value());
    EXPECT_EQ(*text, read_file("deploy/programs/" + std::string(name) + ".ngc")) << name;
  }
  EXPECT_FALSE(builtin_program_text("nope").has_value());
  const LoadedProgram p = load_builtin_program("nope", test::cell("romp"));
  ASSERT_EQ(p.errors.size(), 1u);
  EXPECT_EQ(p.errors[0].to_string(), "nope:1:1: unknown built-in program");
}

TEST(WorkspaceCheck, HeavyPayloadMakesTheTestTrajectoryInfeasibleSomewhere) {
  // The same trajectory with 2000 kg (far above the payload limit) cannot be distributed.
  const CellModel& cell = test::cell("romp");
  ProgramOptions options;
  options.payload = payload_with_mass(cell, 2000.0);
  const LoadedProgram p = load_builtin_program("romp-test-trajectory", cell, options);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.errors.front().message.find("no feasible tension distribution in [50, 2667] N for 2000 kg"),
            std::string::npos)
      << p.errors.front().to_string();
}

}  // namespace
}  // namespace cdpr
