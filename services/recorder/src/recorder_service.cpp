#include "cdpr/recorder/recorder_service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "cdpr/proto/recording.pb.h"
#include "cdpr/recorder/foxglove_track.hpp"
#include "cdpr/recorder/topic_conversion.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/dds_log_sink.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "foxglove/Log.pb.h"

namespace cdpr::recorder {

namespace dds = runtime::dds;

namespace {

constexpr dds::WaitSet::Token kStopToken = 1000;
constexpr std::size_t kTakeBatch = 64;

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string{} : s.substr(b, e - b + 1);
}

// The drive clock: cycle -> drive stamp from the latest DriveState.
struct DriveClock {
  bool known{false};
  std::uint64_t cycle{0};
  std::int64_t stamp_ns{0};
  std::uint32_t period_ns{2'000'000};

  [[nodiscard]] std::uint64_t stamp_of(std::uint64_t k) const noexcept {
    if (!known) return 0;
    const auto dk = static_cast<std::int64_t>(k) - static_cast<std::int64_t>(cycle);
    const std::int64_t s = stamp_ns + dk * static_cast<std::int64_t>(period_ns);
    return s > 0 ? static_cast<std::uint64_t>(s) : 0;
  }
};

std::uint64_t wall_now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

std::uint64_t log_time_of(const dds::SampleInfo& info) {
  return info.source_timestamp_ns > 0 ? static_cast<std::uint64_t>(info.source_timestamp_ns) : wall_now_ns();
}

// The drive stamp of a sample.
template <class T>
std::uint64_t publish_time_of(const T& sample, const DriveClock& clock) {
  if constexpr (std::is_same_v<T, cdpr_AuditRecord>) {
    (void)sample;  // its stamp_ns is wall clock, not drive time
    return clock.known ? clock.stamp_of(clock.cycle) : 0;
  } else if constexpr (requires { sample.stamp_ns; }) {
    return sample.stamp_ns > 0 ? static_cast<std::uint64_t>(sample.stamp_ns) : 0;
  } else {
    return clock.stamp_of(sample.cycle);
  }
}

// The Foxglove channels of the recording: the track and the RecordingFiles channel of each.
struct FoxgloveOutput {
  FoxgloveTrack track;
  std::size_t transforms;
  std::size_t scene;
  std::size_t pose_estimate;
  std::size_t pose_setpoint;

  template <class T>
  void feed(const T& sample, RecordingFiles& files, std::uint64_t log_time, std::uint64_t publish_time) {
    if constexpr (std::is_same_v<T, cdpr_PoseEstimate>) {
      if (!track.observe(sample, publish_time)) return;
      files.write(transforms, track.transforms(), log_time, publish_time);
      files.write(scene, track.scene(), log_time, publish_time);
      files.write(pose_estimate, track.pose_estimate(), log_time, publish_time);
      if (const auto* setpoint = track.pose_setpoint()) files.write(pose_setpoint, *setpoint, log_time, publish_time);
    } else if constexpr (std::is_same_v<T, cdpr_PlatformSetpoint> || std::is_same_v<T, cdpr_CableTension> ||
                         std::is_same_v<T, cdpr_SimTruth>) {
      track.observe(sample);
    }
  }
};

class TopicChannel {
 public:
  virtual ~TopicChannel() = default;
  // Takes every available sample and writes it; returns the count.
  virtual std::size_t drain(RecordingFiles& files, DriveClock& clock) = 0;
  [[nodiscard]] virtual const dds::ReaderBase& reader() const = 0;
};

template <class T, class P>
class TypedChannel final : public TopicChannel {
 public:
  TypedChannel(const runtime::ServiceHost& host, std::size_t channel, bool record, FoxgloveOutput* foxglove)
      : reader_(host.subscriber(), make_qos(host.rate_hz())), channel_(channel), record_(record), foxglove_(foxglove) {
    samples_.resize(kTakeBatch);
    infos_.resize(kTakeBatch);
  }

  std::size_t drain(RecordingFiles& files, DriveClock& clock) override {
    std::size_t total = 0;
    for (;;) {
      const dds::TakeResult result = reader_.take_all(std::span(samples_), std::span(infos_));
      for (std::size_t i = 0; i < result.count; ++i) {
        const T& sample = value(samples_[i]);
        if constexpr (std::is_same_v<T, cdpr_DriveState>) {
          clock.known = true;
          clock.cycle = sample.cycle;
          clock.stamp_ns = sample.stamp_ns;
          if (sample.period_ns > 0) clock.period_ns = sample.period_ns;
        }
        if (!record_) continue;
        to_proto(sample, message_);
        const std::uint64_t log_time = log_time_of(infos_[i]);
        const std::uint64_t publish_time = publish_time_of(sample, clock);
        files.write(channel_, message_, log_time, publish_time);
        if (foxglove_ != nullptr) foxglove_->feed(sample, files, log_time, publish_time);
      }
      total += result.count;
      if (result.count < samples_.size()) break;
    }
    return total;
  }

  [[nodiscard]] const dds::ReaderBase& reader() const override { return reader_; }

 private:
  using Storage = std::conditional_t<dds::HeapFreeTopicType<T>, T, dds::OwnedSample<T>>;

  static dds::Qos make_qos(double rate_hz) {
    dds::Qos qos = dds::qos_for(dds::TopicTraits<T>::kind, rate_hz);
    qos.keep_last(kReaderDepth);
    return qos;
  }
  static const T& value(const Storage& s) {
    if constexpr (dds::HeapFreeTopicType<T>) {
      return s;
    } else {
      return *s;
    }
  }

  dds::Reader<T> reader_;
  std::size_t channel_;
  bool record_;
  FoxgloveOutput* foxglove_;
  std::vector<Storage> samples_;
  std::vector<dds::SampleInfo> infos_;
  P message_;
};

// LogLine -> /log (foxglove.Log), every line in order.
class LogChannel final : public TopicChannel {
 public:
  LogChannel(const runtime::ServiceHost& host, std::size_t channel)
      : reader_(host.subscriber(), make_qos(host.rate_hz())), channel_(channel) {
    lines_.resize(kTakeBatch);
  }

  std::size_t drain(RecordingFiles& files, DriveClock& /*clock*/) override {
    std::size_t total = 0;
    for (;;) {
      const dds::TakeResult result = reader_.take_all(std::span(lines_));
      for (std::size_t i = 0; i < result.count; ++i) {
        const cdpr_LogLine& l = lines_[i];
        const auto stamp = static_cast<std::uint64_t>(std::max<std::int64_t>(0, l.stamp_ns));
        foxglove_scene::log_line(stamp, runtime::log_level_name(l.level), dds::view(l.name), dds::view(l.message),
                                 dds::view(l.file), l.line, message_, l.dropped_before);
        files.write(channel_, message_, stamp, stamp);
      }
      total += result.count;
      if (result.count < lines_.size()) break;
    }
    return total;
  }

  [[nodiscard]] const dds::ReaderBase& reader() const override { return reader_; }

 private:
  static dds::Qos make_qos(double rate_hz) {
    dds::Qos qos = dds::qos_for(dds::TopicKind::log_line, rate_hz);
    qos.keep_last(kReaderDepth);
    return qos;
  }

  dds::Reader<cdpr_LogLine> reader_;
  std::size_t channel_;
  std::vector<cdpr_LogLine> lines_;
  ::foxglove::Log message_;
};

const google::protobuf::Descriptor* descriptor_of(const std::string& topic) {
  if (topic == "DriveState") return recording::DriveState::descriptor();
  if (topic == "CableTension") return recording::CableTension::descriptor();
  if (topic == "PlatformSetpoint") return recording::PlatformSetpoint::descriptor();
  if (topic == "ControlStatus") return recording::ControlStatus::descriptor();
  if (topic == "PayloadEstimate") return recording::PayloadEstimate::descriptor();
  if (topic == "PoseEstimate") return recording::PoseEstimate::descriptor();
  if (topic == "SafetyState") return recording::SafetyState::descriptor();
  if (topic == "MotionStatus") return recording::MotionStatus::descriptor();
  if (topic == "SimTruth") return recording::SimTruth::descriptor();
  if (topic == "AuditRecord") return recording::AuditRecord::descriptor();
  return nullptr;
}

std::unique_ptr<TopicChannel> make_channel(const std::string& topic, const runtime::ServiceHost& host,
                                           std::size_t channel, bool record, FoxgloveOutput* fox) {
  if (topic == "DriveState") return std::make_unique<TypedChannel<cdpr_DriveState, recording::DriveState>>(host, channel, record, fox);
  if (topic == "CableTension") return std::make_unique<TypedChannel<cdpr_CableTension, recording::CableTension>>(host, channel, record, fox);
  if (topic == "PlatformSetpoint") return std::make_unique<TypedChannel<cdpr_PlatformSetpoint, recording::PlatformSetpoint>>(host, channel, record, fox);
  if (topic == "ControlStatus") return std::make_unique<TypedChannel<cdpr_ControlStatus, recording::ControlStatus>>(host, channel, record, fox);
  if (topic == "PayloadEstimate") return std::make_unique<TypedChannel<cdpr_PayloadEstimate, recording::PayloadEstimate>>(host, channel, record, fox);
  if (topic == "PoseEstimate") return std::make_unique<TypedChannel<cdpr_PoseEstimate, recording::PoseEstimate>>(host, channel, record, fox);
  if (topic == "SafetyState") return std::make_unique<TypedChannel<cdpr_SafetyState, recording::SafetyState>>(host, channel, record, fox);
  if (topic == "MotionStatus") return std::make_unique<TypedChannel<cdpr_MotionStatus, recording::MotionStatus>>(host, channel, record, fox);
  if (topic == "SimTruth") return std::make_unique<TypedChannel<cdpr_SimTruth, recording::SimTruth>>(host, channel, record, fox);
  if (topic == "AuditRecord") return std::make_unique<TypedChannel<cdpr_AuditRecord, recording::AuditRecord>>(host, channel, record, fox);
  throw std::invalid_argument("--topics: unknown topic '" + topic + "'");
}

std::string number(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

void check_non_negative(double value, const char* option, const char* unit) {
  if (!std::isfinite(value) || value < 0.0) {
    throw std::invalid_argument(std::string(option) + ": " + number(value) + " " + unit + ", expected >= 0");
  }
}

}  // namespace

const std::vector<std::string>& supported_topics() {
  static const std::vector<std::string> topics{"DriveState",     "CableTension", "PlatformSetpoint",
                                               "ControlStatus",  "PayloadEstimate", "PoseEstimate",
                                               "SafetyState",    "MotionStatus", "SimTruth",
                                               "AuditRecord"};
  return topics;
}

std::string channel_topic(const std::string& dds_topic) { return "/" + dds_topic; }

void add_recorder_options(CLI::App& app, RecorderOptions& options) {
  runtime::add_service_options(app, options.service);
  app.add_option("--topics", options.topics, "comma-separated topics to record (default: all supported)")
      ->capture_default_str();
  app.add_option("--out", options.out_dir, "folder of the MCAP files (created if missing)")->capture_default_str();
  app.add_option("--max-file-mb", options.max_file_mb, "[MiB] rotate before a file exceeds this size, 0 = no limit")
      ->capture_default_str();
  app.add_option("--max-file-s", options.max_file_s, "[s] drive time per file, 0 = no limit")->capture_default_str();
  app.add_option("--max-total-mb", options.max_total_mb,
                 "[MiB] disk budget of the folder, oldest files deleted, 0 = no limit")
      ->capture_default_str();
  app.add_option("--chunk-kb", options.chunk_kb, "[KiB] MCAP chunk size, 0 = no chunks")->capture_default_str();
  app.add_option("--compression", options.compression, "MCAP chunk compression: zstd, lz4 or none")
      ->capture_default_str();
  app.add_option("--foxglove-hz", options.foxglove_hz,
                 "[Hz] rate of the Foxglove channels (/tf, /cell/scene, /cell/pose_*) derived from PoseEstimate, 0 = off")
      ->capture_default_str();
  app.add_flag("--log-lines,!--no-log-lines", options.log_lines,
               "record every service's log lines (LogLine) as foxglove.Log on /log")
      ->capture_default_str();
  app.add_option("--prefix", options.prefix, "file name prefix (default cdpr-<partition>)");
}

std::vector<std::string> parse_topics(const std::string& text) {
  std::vector<std::string> topics;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    item = trim(item);
    if (item.empty()) continue;
    const auto& supported = supported_topics();
    if (std::find(supported.begin(), supported.end(), item) == supported.end()) {
      std::string list;
      for (const auto& s : supported) list += (list.empty() ? "" : ", ") + s;
      throw std::invalid_argument("--topics: unknown topic '" + item + "', expected some of " + list);
    }
    if (std::find(topics.begin(), topics.end(), item) != topics.end()) {
      throw std::invalid_argument("--topics: topic '" + item + "' given twice");
    }
    topics.push_back(item);
  }
  if (topics.empty()) throw std::invalid_argument("--topics: '" + text + "' names no topic");
  return topics;
}

RotationOptions rotation_options(const RecorderOptions& options, const std::string& partition) {
  check_non_negative(options.max_file_mb, "--max-file-mb", "MiB");
  check_non_negative(options.max_file_s, "--max-file-s", "s");
  check_non_negative(options.max_total_mb, "--max-total-mb", "MiB");
  check_non_negative(options.chunk_kb, "--chunk-kb", "KiB");
  check_non_negative(options.foxglove_hz, "--foxglove-hz", "Hz");
  if (options.out_dir.empty()) throw std::invalid_argument("--out: empty folder name");
  RotationOptions out;
  out.directory = options.out_dir;
  out.prefix = !options.prefix.empty() ? options.prefix : (partition.empty() ? "cdpr" : "cdpr-" + partition);
  out.max_file_bytes = static_cast<std::uint64_t>(std::llround(options.max_file_mb * 1024.0 * 1024.0));
  out.max_file_ns = std::llround(options.max_file_s * 1e9);
  out.max_total_bytes = static_cast<std::uint64_t>(std::llround(options.max_total_mb * 1024.0 * 1024.0));
  out.writer.chunk_size = static_cast<std::uint64_t>(std::llround(options.chunk_kb * 1024.0));
  try {
    out.writer.compression = mcap::parse_compression(options.compression);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("--compression: '" + options.compression + "', expected zstd, lz4 or none");
  }
  out.writer.profile = "";
  out.writer.library = std::string("cdpr-recorder ") + CDPR_VERSION;
  if (out.max_total_bytes > 0 && out.max_file_bytes == 0) {
    throw std::invalid_argument("--max-total-mb " + number(options.max_total_mb) + " needs --max-file-mb > 0");
  }
  if (out.max_total_bytes > 0 && out.max_total_bytes < 2 * out.max_file_bytes) {
    throw std::invalid_argument("--max-total-mb " + number(options.max_total_mb) +
                                ": expected at least twice --max-file-mb (" + number(options.max_file_mb) + ")");
  }
  if (out.writer.chunk_size > 0 && out.max_file_bytes > 0 && out.writer.chunk_size > out.max_file_bytes) {
    out.writer.chunk_size = out.max_file_bytes / 2;  // a chunk never spans more than half a file
  }
  validate(out);
  return out;
}

void validate_options(const RecorderOptions& options) {
  (void)parse_topics(options.topics);
  (void)rotation_options(options, "x");
}

struct RecorderService::Impl {
  explicit Impl(RecorderOptions o);
  int run();
  std::size_t drain_all();

  RecorderOptions options;
  CellModel cell;
  std::vector<std::string> topics;
  runtime::ServiceHost host;
  std::unique_ptr<FoxgloveOutput> foxglove;             // when PoseEstimate is recorded and --foxglove-hz > 0
  std::vector<std::unique_ptr<TopicChannel>> channels;  // [0] is DriveState (the clock)
  std::unique_ptr<RecordingFiles> files;
  DriveClock clock;
  dds::WaitSet waitset;
};

namespace {
CellModel load(const RecorderOptions& options) { return runtime::load_cell(options.service.cell_file); }

// The cell file as an attachment and the run's parameters as the "cdpr.run" metadata record.
FileExtras file_extras(const RecorderOptions& options, const CellModel& cell, const runtime::ServiceHost& host,
                       const RotationOptions& rotation) {
  namespace fs = std::filesystem;
  const fs::path cell_path(options.service.cell_file);
  std::ifstream in(cell_path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the cell file '" + cell_path.string() + "' to attach it");
  std::ostringstream text;
  text << in.rdbuf();
  std::error_code error;
  const auto modified = fs::last_write_time(cell_path, error);
  std::uint64_t create_time = 0;
  if (!error) {
    // The file clock's time as wall clock time (both read now).
    const auto age = fs::file_time_type::clock::now() - modified;
    const auto system = std::chrono::system_clock::now() - std::chrono::duration_cast<std::chrono::system_clock::duration>(age);
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(system.time_since_epoch()).count();
    create_time = ns > 0 ? static_cast<std::uint64_t>(ns) : 0;
  }
  FileExtras extras;
  extras.attachments.push_back({cell_path.filename().string(), "text/plain", text.str(), create_time});
  extras.metadata.push_back(
      {"cdpr.run",
       {{"cell", cell.name},
        {"cell_file", cell_path.string()},
        {"partition", host.partition()},
        {"domain", options.service.domain_id ? std::to_string(*options.service.domain_id) : std::string("default")},
        {"rate_hz", number(cell.control.rate)},
        {"cable_count", std::to_string(cell.cables.size())},
        {"tension_min", number(cell.tension.min)},
        {"tension_max", number(cell.tension.max)},
        {"topics", options.topics},
        {"recorder_version", CDPR_VERSION},
        {"compression", std::string(mcap::compression_name(rotation.writer.compression))},
        {"chunk_bytes", std::to_string(rotation.writer.chunk_size)},
        {"max_file_bytes", std::to_string(rotation.max_file_bytes)},
        {"max_file_ns", std::to_string(rotation.max_file_ns)},
        {"max_total_bytes", std::to_string(rotation.max_total_bytes)}}});
  return extras;
}
}  // namespace

RecorderService::Impl::Impl(RecorderOptions o)
    : options(std::move(o)),
      cell(load(options)),
      topics(parse_topics(options.topics)),
      host(runtime::ServiceHostSettings{.name = "recorder", .options = options.service, .cell_name = cell.name,
                                        .rate_hz = cell.control.rate}),
      waitset(host.participant()) {
  const RotationOptions rotation = rotation_options(options, host.partition());
  std::vector<ChannelSpec> specs;
  mcap::Metadata metadata{{"cell", cell.name},
                          {"partition", host.partition()},
                          {"rate_hz", number(cell.control.rate)},
                          {"cable_count", std::to_string(cell.cables.size())},
                          {"tension_min", number(cell.tension.min)},
                          {"tension_max", number(cell.tension.max)},
                          {"tension_slack_alarm", number(cell.tension.slack_alarm)},
                          {"tension_trip", number(cell.tension.trip)}};
  for (const auto& topic : topics) specs.push_back({channel_topic(topic), descriptor_of(topic), metadata});
  const bool with_pose = std::find(topics.begin(), topics.end(), "PoseEstimate") != topics.end();
  if (with_pose && options.foxglove_hz > 0.0) {
    const auto decimation = static_cast<std::uint32_t>(std::max(1.0, std::round(cell.control.rate / options.foxglove_hz)));
    const std::size_t first = specs.size();
    foxglove = std::make_unique<FoxgloveOutput>(
        FoxgloveOutput{FoxgloveTrack(cell, decimation, cell.control.rate), first, first + 1, first + 2, first + 3});
    specs.push_back({"/tf", ::foxglove::FrameTransforms::descriptor(), {}});
    specs.push_back({"/cell/scene", ::foxglove::SceneUpdate::descriptor(), {}});
    specs.push_back({"/cell/pose_estimate", ::foxglove::PoseInFrame::descriptor(), {}});
    specs.push_back({"/cell/pose_setpoint", ::foxglove::PoseInFrame::descriptor(), {}});
  }
  const std::size_t log_channel = specs.size();
  if (options.log_lines) specs.push_back({"/log", ::foxglove::Log::descriptor(), {}});
  files = std::make_unique<RecordingFiles>(rotation, std::move(specs), file_extras(options, cell, host, rotation));

  // DriveState first (the clock), recorded or not; then the others in --topics order.
  const auto drive = std::find(topics.begin(), topics.end(), "DriveState");
  channels.push_back(make_channel("DriveState", host, drive != topics.end() ? static_cast<std::size_t>(drive - topics.begin()) : 0,
                                  drive != topics.end(), nullptr));
  for (std::size_t i = 0; i < topics.size(); ++i) {
    if (topics[i] == "DriveState") continue;
    channels.push_back(make_channel(topics[i], host, i, true, foxglove.get()));
  }
  if (options.log_lines) channels.push_back(std::make_unique<LogChannel>(host, log_channel));
  for (std::size_t i = 0; i < channels.size(); ++i) {
    waitset.attach(channels[i]->reader(), static_cast<dds::WaitSet::Token>(i + 1));
  }
  waitset.attach(host.stop_guard(), kStopToken);
  spdlog::info("recorder: cell {} partition '{}', topics {}, folder '{}', prefix '{}', max file {} MiB / {} s, budget {} MiB, chunk {} KiB {}",
               cell.name, host.partition(), options.topics, rotation.directory.string(), rotation.prefix,
               options.max_file_mb, options.max_file_s, options.max_total_mb, options.chunk_kb, options.compression);
}

std::size_t RecorderService::Impl::drain_all() {
  std::size_t n = 0;
  for (auto& c : channels) n += c->drain(*files, clock);
  if (clock.known) host.set_last_cycle(clock.cycle);
  return n;
}

int RecorderService::Impl::run() {
  host.set_state(runtime::LifecycleState::ready);
  std::vector<dds::WaitSet::Token> fired(channels.size() + 1);
  std::size_t files_seen = 0;
  std::size_t deleted_seen = 0;
  try {
    while (!host.stop_requested()) {
      (void)waitset.wait(std::chrono::milliseconds(100), fired);
      const std::size_t n = drain_all();
      if (n > 0 && host.state() == runtime::LifecycleState::ready) {
        host.set_state(runtime::LifecycleState::active);
      }
      if (files->files_written().size() != files_seen) {
        files_seen = files->files_written().size();
        spdlog::info("recorder: writing '{}'", files->files_written().back().string());
      }
      for (; deleted_seen < files->files_deleted().size(); ++deleted_seen) {
        spdlog::info("recorder: budget: deleted '{}'", files->files_deleted()[deleted_seen].string());
      }
    }
    host.set_state(runtime::LifecycleState::stopping);
    (void)drain_all();
    files->close();
  } catch (const std::exception& error) {
    spdlog::error("recorder: {}", error.what());
    try {
      files->close();
    } catch (const std::exception& close_error) {
      spdlog::error("recorder: {}", close_error.what());
    }
    host.set_state(runtime::LifecycleState::fault, error.what());
    return host.finish();
  }
  spdlog::info("recorder: {} messages, {} bytes in {} files ({} deleted by the budget)", files->messages_written(),
               files->bytes_written(), files->files_written().size(), files->files_deleted().size());
  return host.finish();
}

RecorderService::RecorderService(RecorderOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
RecorderService::~RecorderService() = default;
int RecorderService::run() { return impl_->run(); }

}  // namespace cdpr::recorder
