// record_sample_writer OUT.mcap [COMPRESSION [ATTACHMENT]]: writes a small recording with known
// values through the recorder's own path (DDS C struct -> to_proto -> RecordingFiles / McapWriter,
// chunked, COMPRESSION zstd (default), lz4 or none) for the Node read-back test
// (node/read_mcap.test.mjs checks the same values). Topics /DriveState, /ControlStatus,
// /SafetyState; ATTACHMENT (a cell file) is attached as text/plain under its file name, and a
// Metadata record "cdpr.run" holds {cell: romp, compression: <COMPRESSION>}.
//   DriveState    cycles 0..999: stamp_ns = 2 ms * cycle, q[i] = 0.001 * cycle + i, sto = (cycle >= 900)
//   ControlStatus cycles 0..999: e_q[i] = 1e-4 * i * (cycle % 10), alpha[i] = 0.5, tda_polygon_area = cycle
//   SafetyState   3 messages (seq 1..3), the last STOPPED / STO with one cause "tension 12.5 N below 20 N"
// log_time = 1.7e18 + 2 ms * cycle, publish_time = drive stamp.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cdpr/proto/recording.pb.h"
#include "cdpr/recorder/recording_files.hpp"
#include "cdpr/recorder/topic_conversion.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: record_sample_writer OUT.mcap [zstd|lz4|none [ATTACHMENT]]\n");
    return 2;
  }
  try {
    namespace fs = std::filesystem;
    const fs::path out(argv[1]);
    cdpr::recorder::RotationOptions options;
    options.directory = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    options.prefix = "sample";
    options.max_file_bytes = 0;
    options.writer.chunk_size = 32 * 1024;
    const std::string compression = argc >= 3 ? argv[2] : "zstd";
    options.writer.compression = cdpr::mcap::parse_compression(compression);
    cdpr::recorder::FileExtras extras;
    extras.metadata.push_back({"cdpr.run", {{"cell", "romp"}, {"compression", compression}}});
    if (argc == 4) {
      const fs::path attachment(argv[3]);
      std::ifstream in(attachment, std::ios::binary);
      if (!in) throw std::runtime_error("cannot read '" + attachment.string() + "'");
      std::ostringstream text;
      text << in.rdbuf();
      extras.attachments.push_back({attachment.filename().string(), "text/plain", text.str(), 1'600'000'000'000'000'000ULL});
    }
    std::vector<fs::path> written;
    {
      cdpr::recorder::RecordingFiles files(
          options,
          {{"/DriveState", cdpr::recording::DriveState::descriptor(), {{"cell", "romp"}, {"tension_max", "2000"}}},
           {"/ControlStatus", cdpr::recording::ControlStatus::descriptor(), {{"cell", "romp"}}},
           {"/SafetyState", cdpr::recording::SafetyState::descriptor(), {{"cell", "romp"}}}},
          std::move(extras));
      cdpr::recording::DriveState drive;
      cdpr::recording::ControlStatus control;
      cdpr::recording::SafetyState safety;
      const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
      for (std::uint64_t k = 0; k < 1000; ++k) {
        cdpr_DriveState d{};
        d.cycle = k;
        d.stamp_ns = static_cast<std::int64_t>(k * 2'000'000);
        d.period_ns = 2'000'000;
        for (int i = 0; i < 8; ++i) d.q[i] = 0.001 * static_cast<double>(k) + i;
        d.sto = k >= 900;
        cdpr::recorder::to_proto(d, drive);
        files.write(0, drive, t0 + k * 2'000'000, k * 2'000'000);
        cdpr_ControlStatus c{};
        c.cycle = k;
        for (int i = 0; i < 8; ++i) {
          c.e_q[i] = 1e-4 * i * static_cast<double>(k % 10);
          c.alpha[i] = 0.5;
        }
        c.tda_polygon_area = static_cast<double>(k);
        cdpr::recorder::to_proto(c, control);
        files.write(1, control, t0 + k * 2'000'000 + 1000, k * 2'000'000);
        if (k == 0 || k == 850 || k == 900) {
          char text[] = "tension 12.5 N below 20 N";
          cdpr_SafetyCause cause{};
          cause.code = cdpr_SAFETY_CAUSE_TENSION_LOW;
          cause.category = cdpr_STOP_CATEGORY_STO;
          cause.text = text;
          cause.cycle = 850;
          cause.active = true;
          cdpr_SafetyState s{};
          s.seq = k == 0 ? 1 : (k == 850 ? 2 : 3);
          s.cycle = k;
          s.state = k == 0 ? cdpr_SAFETY_NORMAL : (k == 850 ? cdpr_SAFETY_STOPPING : cdpr_SAFETY_STOPPED);
          s.stop_category = k == 0 ? cdpr_STOP_CATEGORY_NONE : cdpr_STOP_CATEGORY_STO;
          if (k > 0) {
            s.causes._buffer = &cause;
            s.causes._length = 1;
            s.latched = true;
          }
          cdpr::recorder::to_proto(s, safety);
          files.write(2, safety, t0 + k * 2'000'000 + 2000, k * 2'000'000);
        }
      }
      files.close();
      written = files.files_written();
    }
    fs::rename(written.at(0), out);
    std::printf("%s\n", out.c_str());
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "record_sample_writer: %s\n", error.what());
    return 1;
  }
}
