#include "cdpr/recorder/recording_files.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "cdpr/recorder/protobuf_schema.hpp"

namespace cdpr::recorder {

namespace fs = std::filesystem;

void validate(const RotationOptions& options) {
  if (options.max_file_ns < 0) {
    throw std::invalid_argument("max file duration: " + std::to_string(options.max_file_ns) + " ns, expected >= 0");
  }
  if (options.max_total_bytes > 0) {
    if (options.max_file_bytes == 0) {
      throw std::invalid_argument("a total budget needs a maximum file size (max file bytes = 0)");
    }
    if (options.max_total_bytes < 2 * options.max_file_bytes) {
      throw std::invalid_argument("total budget " + std::to_string(options.max_total_bytes) +
                                  " bytes is below two files of " + std::to_string(options.max_file_bytes) +
                                  " bytes");
    }
  }
  if (options.prefix.empty() || options.prefix.find('/') != std::string::npos) {
    throw std::invalid_argument("file prefix '" + options.prefix + "': expected a non-empty name without '/'");
  }
}

RecordingFiles::RecordingFiles(RotationOptions options, std::vector<ChannelSpec> channels, FileExtras extras)
    : options_(std::move(options)), channels_(std::move(channels)), extras_(std::move(extras)) {
  validate(options_);
  for (const ChannelSpec& c : channels_) {
    if (c.descriptor == nullptr) throw std::invalid_argument("channel '" + c.topic + "' without a message type");
    schema_data_.push_back(file_descriptor_set(*c.descriptor));
  }
  sequences_.assign(channels_.size(), 0);
  channel_ids_.assign(channels_.size(), 0);
  std::error_code error;
  fs::create_directories(options_.directory, error);
  if (error) {
    throw std::runtime_error("cannot create recording folder '" + options_.directory.string() + "': " + error.message());
  }
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  session_stamp_ = stamp;
  buffer_.reserve(4096);
}

RecordingFiles::~RecordingFiles() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): destructor
  }
}

void RecordingFiles::open_next() {
  if (writer_.is_open()) close();
  ++file_sequence_;
  char name[64];
  std::snprintf(name, sizeof name, "-%s-%04u.mcap", session_stamp_.c_str(), file_sequence_);
  const fs::path path = options_.directory / (options_.prefix + name);
  writer_.open(path, options_.writer);
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const std::string& fds = schema_data_[i];
    const auto schema = writer_.add_schema(
        channels_[i].descriptor->full_name(), "protobuf",
        {reinterpret_cast<const std::uint8_t*>(fds.data()), fds.size()});
    channel_ids_[i] = writer_.add_channel(schema, channels_[i].topic, "protobuf", channels_[i].metadata);
  }
  for (const FileAttachment& a : extras_.attachments) {
    writer_.add_attachment({.name = a.name,
                            .media_type = a.media_type,
                            .log_time = a.create_time,
                            .create_time = a.create_time,
                            .data = {reinterpret_cast<const std::uint8_t*>(a.data.data()), a.data.size()}});
  }
  for (const NamedMetadata& m : extras_.metadata) writer_.add_metadata(m.name, m.metadata);
  files_.push_back(path);
  file_has_messages_ = false;
  enforce_budget();
}

void RecordingFiles::enforce_budget() {
  if (options_.max_total_bytes == 0) return;
  struct Entry {
    fs::path path;
    std::uint64_t size;
  };
  std::vector<Entry> closed;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(options_.directory, error)) {
    const std::string name = entry.path().filename().string();
    if (entry.path() == writer_.path()) continue;
    if (name.rfind(options_.prefix + "-", 0) != 0 || entry.path().extension() != ".mcap") continue;
    std::error_code size_error;
    const auto size = entry.file_size(size_error);
    if (!size_error) closed.push_back({entry.path(), size});
  }
  std::sort(closed.begin(), closed.end(), [](const Entry& a, const Entry& b) { return a.path < b.path; });
  std::uint64_t total = options_.max_file_bytes;
  for (const Entry& e : closed) total += e.size;
  for (const Entry& e : closed) {
    if (total <= options_.max_total_bytes) break;
    std::error_code remove_error;
    if (fs::remove(e.path, remove_error)) {
      total -= e.size;
      deleted_.push_back(e.path);
    }
  }
}

void RecordingFiles::write(std::size_t channel, const google::protobuf::Message& message, std::uint64_t log_time,
                           std::uint64_t publish_time) {
  if (channel >= channels_.size()) {
    throw std::invalid_argument("RecordingFiles::write: channel " + std::to_string(channel) + " out of range");
  }
  if (!message.SerializeToString(&buffer_)) {
    throw std::runtime_error("cannot serialize a " + message.GetTypeName() + " message");
  }
  // Record prefix + message fields; + 16 (its message index entry) + 48 (a new chunk record and
  // chunk index, if this message starts one) in the test below.
  constexpr std::uint64_t kMessageOverhead = 9 + 22;
  if (!writer_.is_open()) {
    open_next();
  } else if (file_has_messages_) {
    bool too_big = options_.max_file_bytes > 0 &&
                         writer_.projected_size() + buffer_.size() + kMessageOverhead + 16 + 48 > options_.max_file_bytes;
    const bool too_long = options_.max_file_ns > 0 && publish_time >= file_first_publish_time_ &&
                          publish_time - file_first_publish_time_ >= static_cast<std::uint64_t>(options_.max_file_ns);
    if (too_big && !too_long && writer_.open_chunk_bytes() > 0) {
      // The open chunk counts uncompressed; compressed, it may leave room for more chunks.
      writer_.flush_chunk();
      if (writer_.projected_size() + buffer_.size() + kMessageOverhead + 16 + 48 <= options_.max_file_bytes) {
        too_big = false;
      }
    }
    if (too_big || too_long) open_next();
  }
  if (!file_has_messages_) {
    file_has_messages_ = true;
    file_first_publish_time_ = publish_time;
  }
  writer_.write({.channel_id = channel_ids_[channel],
                 .sequence = sequences_[channel]++,
                 .log_time = log_time,
                 .publish_time = publish_time,
                 .data = {reinterpret_cast<const std::uint8_t*>(buffer_.data()), buffer_.size()}});
  ++messages_;
}

void RecordingFiles::close() {
  if (!writer_.is_open()) return;
  writer_.close();
  std::error_code error;
  const auto size = fs::file_size(writer_.path(), error);
  if (!error) closed_bytes_ += size;
}

}  // namespace cdpr::recorder
