#include "cdpr/integration/setpoint_player.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "cdpr/integration/test_environment.hpp"

namespace cdpr::integration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kColumns = 20;  // t,x,y,z,roll,pitch,yaw,vx..wz,ax,ay,az,tool_axis,line,jet,magnets
constexpr std::size_t kBatch = 64;

std::filesystem::path tool_executable() {
  if (const char* path = std::getenv("CDPR_TOOL_EXECUTABLE"); path != nullptr && *path != '\0') return path;
  return binary_dir() / "services" / "tools" / "cdpr";
}

std::string quoted(const std::string& text) { return "'" + text + "'"; }

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SetpointSample parse_sample(const std::string& line, std::size_t number, const std::string& file) {
  std::array<double, kColumns> v{};
  std::size_t column = 0;
  const char* p = line.c_str();
  while (column < kColumns && *p != '\0') {
    char* end = nullptr;
    v[column] = std::strtod(p, &end);
    if (end == p) break;
    ++column;
    p = end;
    if (*p == ',') ++p;
  }
  if (column != kColumns) {
    throw std::runtime_error(file + ":" + std::to_string(number) + ": expected " + std::to_string(kColumns) +
                             " numbers, got " + std::to_string(column));
  }
  SetpointSample s;
  s.time = v[0];
  s.pose.position = Vec3(v[1], v[2], v[3]);
  s.pose.rotation = rotation_from_rpy(v[4] * kDeg, v[5] * kDeg, v[6] * kDeg);
  s.twist << v[7], v[8], v[9], v[10], v[11], v[12];
  s.acceleration << v[13], v[14], v[15], 0.0, 0.0, 0.0;
  s.line = static_cast<int>(v[17]);
  s.jet = v[18] != 0.0;
  return s;
}

void fill(cdpr_PlatformSetpoint& out, std::uint64_t cycle, const SetpointSample& s, bool at_rest) {
  out = cdpr_PlatformSetpoint{};
  out.cycle = cycle;
  const Eigen::Quaterniond q(s.pose.rotation);
  for (int a = 0; a < 3; ++a) out.position[a] = s.pose.position(a);
  out.orientation[0] = q.w();
  out.orientation[1] = q.x();
  out.orientation[2] = q.y();
  out.orientation[3] = q.z();
  for (int a = 0; a < 6; ++a) {
    out.twist[a] = at_rest ? 0.0 : s.twist(a);
    out.acceleration[a] = at_rest ? 0.0 : s.acceleration(a);
  }
  out.program_line = s.line;
  out.mode = at_rest ? cdpr_MOTION_MODE_HOLD : cdpr_MOTION_MODE_PROGRAM;
}

}  // namespace

const SetpointSample& SetpointProgram::at(std::uint64_t index) const {
  return samples[std::min<std::uint64_t>(index, samples.size() - 1)];
}

SetpointProgram plan_program(const PlanRequest& request) {
  static std::atomic<int> counter{0};
  const std::filesystem::path dir = results_dir() / "plans";
  std::filesystem::create_directories(dir);
  const std::string stem = request.program + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const std::filesystem::path csv = dir / (stem + ".csv");
  const std::filesystem::path log = dir / (stem + ".log");
  std::string command = quoted(tool_executable().string()) + " gcode plan " + quoted(request.program) +
                        " --cell " + quoted(request.cell) + " --samples " + quoted(csv.string()) + " --json";
  if (!request.start.empty()) command += " --start=" + quoted(request.start);
  if (request.mass) command += " --mass " + std::to_string(*request.mass);
  command += " > " + quoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  if (status != 0) {
    throw std::runtime_error("plan_program: `" + command + "` failed (" + std::to_string(status) +
                             "): " + read_text(log));
  }
  SetpointProgram program;
  program.name = request.program;
  std::ifstream in(csv);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;  // header
    program.samples.push_back(parse_sample(line, number, csv.string()));
  }
  if (program.samples.size() < 2) throw std::runtime_error("plan_program: no samples in " + csv.string());
  program.rate = 1.0 / (program.samples[1].time - program.samples[0].time);
  std::filesystem::remove(csv);
  return program;
}

SetpointPlayer::SetpointPlayer(const DdsProbe& probe, const SetpointProgram& program, SetpointPlayerOptions options)
    : program_(program),
      options_(std::move(options)),
      states_(probe.reader<cdpr_DriveState>(256)),
      truths_(probe.reader<cdpr_SimTruth>(256)),
      setpoints_(probe.writer<cdpr_PlatformSetpoint>()),
      io_(probe.writer<cdpr_IoCommand>()),
      payload_(probe.writer<cdpr_PayloadEstimate>()) {
  if (program_.samples.empty()) throw std::invalid_argument("SetpointPlayer: empty program " + program_.name);
  last_index_ = program_.samples.size() - 1;
  if (options_.play_duration) {
    const auto n = static_cast<std::uint64_t>(std::llround(*options_.play_duration * program_.rate));
    last_index_ = std::min(last_index_, n);
  }
}

SetpointPlayer::~SetpointPlayer() { stop(); }

void SetpointPlayer::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void SetpointPlayer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

bool SetpointPlayer::wait_finished(std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!finished_.load() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return finished_.load();
}

std::optional<std::uint64_t> SetpointPlayer::motion_start_cycle() const noexcept {
  if (!have_start_.load()) return std::nullopt;
  return start_cycle_.load();
}

std::optional<std::uint64_t> SetpointPlayer::motion_end_cycle() const noexcept {
  if (!have_start_.load()) return std::nullopt;
  return start_cycle_.load() + last_index_;
}

SetpointSample SetpointPlayer::desired_for_cycle(std::uint64_t cycle) const {
  const std::uint64_t start = start_cycle_.load();
  if (!have_start_.load() || cycle <= start) {
    SetpointSample s = program_.samples.front();  // at rest: sample 0 of a rest-to-rest plan
    s.twist.setZero();
    s.acceleration.setZero();
    return s;
  }
  // Beyond the played stretch the program goes on (a stretch may end in motion: holding there
  // would be a step of the setpoint); after the program's end its last sample, at rest.
  return program_.at(cycle - start);
}

void SetpointPlayer::run() {
  // The lockstep sim waits for cdpr-control, not for the player: on a loaded machine a player
  // thread descheduled for more than lead + 5 cycles would let control hold (stale setpoint).
  // Real-time priority where the test may take it (the thread does little work); else as is.
  sched_param priority{};
  priority.sched_priority = 10;
  realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &priority) == 0;
  std::array<cdpr_DriveState, kBatch> states{};
  std::array<cdpr_SimTruth, kBatch> truths{};
  cdpr_PlatformSetpoint setpoint{};
  bool jet_sent = false;
  bool jet_on = false;
  std::uint64_t io_id = 1;
  while (!stop_.load()) {
    if (!states_.wait_for_data(std::chrono::milliseconds(20))) continue;
    const auto taken = states_.take_all(std::span<cdpr_DriveState>(states));
    if (taken.count == 0) continue;
    const std::uint64_t k = states[taken.count - 1].cycle;
    if (published_.load() > 0) {
      for (std::size_t i = 0; i < taken.count; ++i) {
        if (states[i].cycle > setpoint.cycle + 5) late_cycles_.fetch_add(1);  // control held
      }
    }
    if (!have_start_.load()) {
      start_cycle_ = k + options_.lead_cycles + options_.hold_cycles;
      have_start_ = true;
    }
    const std::uint64_t next = k + options_.lead_cycles;
    const SetpointSample s = desired_for_cycle(next);
    const std::uint64_t start = start_cycle_.load();
    const bool moving = next > start && next - start < program_.samples.size() - 1;
    fill(setpoint, next, s, !moving);
    (void)setpoints_.write(setpoint);
    published_.fetch_add(1);
    if (next >= start + last_index_) finished_ = true;

    if (options_.drive_jet && (!jet_sent || s.jet != jet_on) && next >= start) {
      cdpr_IoCommand command{};
      command.request_id = io_id++;
      command.cycle = k;
      command.apply_mask = cdpr_IO_APPLY_WATER_JET;
      command.water_jet_on = s.jet;
      if (io_.write(command) == dds::WriteResult::ok) {
        jet_sent = true;
        jet_on = s.jet;
        jet_commands_.fetch_add(1);
      }
    }

    if (options_.oracle_payload_platform) {
      const auto t = truths_.take_all(std::span<cdpr_SimTruth>(truths));
      if (t.count > 0) {
        const cdpr_SimTruth& truth = truths[t.count - 1];
        const MassProperties& platform = *options_.oracle_payload_platform;
        const double m = platform.mass + truth.payload_mass;
        const Vec3 c_payload(truth.payload_center_of_mass[0], truth.payload_center_of_mass[1],
                             truth.payload_center_of_mass[2]);
        const Vec3 c = (platform.mass * platform.center_of_mass + truth.payload_mass * c_payload) / m;
        cdpr_PayloadEstimate estimate{};
        estimate.cycle = truth.cycle;
        estimate.mass = m;
        estimate.payload_mass = truth.payload_mass;
        for (int a = 0; a < 3; ++a) estimate.center_of_mass[a] = c(a);
        estimate.model = cdpr_PAYLOAD_MODEL_PULLEYS;
        estimate.source = cdpr_TENSION_SOURCE_SENSORS;
        estimate.valid = true;
        (void)payload_.write(estimate);
      }
    } else {
      (void)truths_.take_all(std::span<cdpr_SimTruth>(truths));
    }
  }
}

}  // namespace cdpr::integration
