// DdsLogSink publishes a service's log lines on LogLine: level, name, file:line and message; a
// burst over the rate limit is cut and the next line says how many were left out; logging a line
// allocates nothing on the caller's thread; ServiceHost installs the sink for every service.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/service/dds_log_sink.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "dds_fixture.hpp"

// Allocations of the calling thread (the sink's caller must not allocate).
namespace {
thread_local std::size_t t_allocations = 0;
}  // namespace

// GCC sees free() of a pointer from the replaced operator new as a mismatch; it is the pair.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  ++t_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace cdpr::runtime::test {
namespace {

using namespace std::chrono_literals;

class LogLineReader {
 public:
  explicit LogLineReader(const dds::Subscriber& subscriber)
      : reader_(subscriber, dds::qos_for(dds::TopicKind::log_line, 500.0)) {}

  // Takes lines until `count` were received or `timeout` elapsed.
  std::vector<cdpr_LogLine> wait_for(std::size_t count, std::chrono::nanoseconds timeout = kDiscoveryTimeout) {
    (void)eventually(
        [&] {
          std::array<cdpr_LogLine, 16> samples{};
          const auto result = reader_.take_all(std::span(samples));
          lines_.insert(lines_.end(), samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(result.count));
          return lines_.size() >= count;
        },
        timeout);
    return lines_;
  }
  [[nodiscard]] const dds::Reader<cdpr_LogLine>& reader() const { return reader_; }

 private:
  dds::Reader<cdpr_LogLine> reader_;
  std::vector<cdpr_LogLine> lines_;
};

using DdsLogSinkTest = DdsTest;

TEST_F(DdsLogSinkTest, PublishesLinesAtInfoAndAboveWithLevelNameLocationAndMessage) {
  LogLineReader lines(subscriber_);
  auto sink = std::make_shared<DdsLogSink>(publisher_, DdsLogSinkOptions{.name = "control"});
  spdlog::logger logger("control", sink);
  logger.set_level(spdlog::level::trace);
  ASSERT_TRUE(lines.reader().wait_for_writers(1, kDiscoveryTimeout));

  const auto before = std::chrono::system_clock::now();
  logger.debug("not published: below info");
  SPDLOG_LOGGER_INFO(&logger, "cycle {} ready", 42);
  const std::uint32_t info_line = __LINE__ - 1;
  logger.warn("tension {:.1f} N near the limit", 2999.5);
  const auto received = lines.wait_for(2);
  ASSERT_EQ(received.size(), 2U);

  EXPECT_EQ(received[0].level, cdpr_LOG_LEVEL_INFO);
  EXPECT_STREQ(received[0].name, "control");
  EXPECT_STREQ(received[0].message, "cycle 42 ready");
  EXPECT_STREQ(received[0].file, "dds_log_sink_test.cpp");
  EXPECT_EQ(received[0].line, info_line);
  EXPECT_EQ(received[0].pid, static_cast<std::int32_t>(::getpid()));
  EXPECT_EQ(received[0].dropped_before, 0U);
  const auto stamp = std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(received[0].stamp_ns)));
  EXPECT_GE(stamp, before - 1ms);
  EXPECT_LE(stamp, std::chrono::system_clock::now());

  EXPECT_EQ(received[1].level, cdpr_LOG_LEVEL_WARN);
  EXPECT_STREQ(received[1].message, "tension 2999.5 N near the limit");
  EXPECT_STREQ(received[1].file, "");  // logger.warn() records no location
  EXPECT_EQ(received[1].line, 0U);
  sink->stop();
  EXPECT_EQ(sink->counters().published, 2U);
}

TEST_F(DdsLogSinkTest, ABurstOverTheRateLimitIsCutAndTheNextLineSaysHowManyWereLeftOut) {
  LogLineReader lines(subscriber_);
  auto sink = std::make_shared<DdsLogSink>(publisher_,
                                           DdsLogSinkOptions{.name = "sim", .rate = 10.0, .burst = 5.0});
  spdlog::logger logger("sim", sink);
  ASSERT_TRUE(lines.reader().wait_for_writers(1, kDiscoveryTimeout));

  for (int i = 0; i < 50; ++i) logger.warn("storm line {}", i);
  EXPECT_EQ(lines.wait_for(5).size(), 5U);
  std::this_thread::sleep_for(300ms);  // >= 1 token back at 10 lines/s
  logger.error("after the storm");
  const auto received = lines.wait_for(6);
  ASSERT_EQ(received.size(), 6U);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(std::string(received[static_cast<std::size_t>(i)].message), "storm line " + std::to_string(i));
  }
  EXPECT_STREQ(received[5].message, "after the storm");
  EXPECT_EQ(received[5].level, cdpr_LOG_LEVEL_ERROR);
  EXPECT_EQ(received[5].dropped_before, 45U);
  const auto counters = sink->counters();
  EXPECT_EQ(counters.published, 6U);
  EXPECT_EQ(counters.dropped, 45U);
}

TEST_F(DdsLogSinkTest, LoggingALineAllocatesNothingOnTheCallersThread) {
  auto sink = std::make_shared<DdsLogSink>(publisher_, DdsLogSinkOptions{.name = "control", .burst = 1000.0});
  const std::string text(4000, 'x');  // longer than a LogLine message: cut, not copied to the heap
  const spdlog::details::log_msg message(spdlog::source_loc{"/src/control_service.cpp", 17, "f"}, "control",
                                         spdlog::level::warn, text);
  const std::size_t before = t_allocations;
  for (int i = 0; i < 100; ++i) sink->log(message);
  EXPECT_EQ(t_allocations - before, 0U);
  sink->stop();
  EXPECT_EQ(sink->counters().published + sink->counters().dropped, 100U);
}

TEST_F(DdsLogSinkTest, ServiceHostPublishesTheDefaultLoggersLinesUnderTheServiceName) {
  LogLineReader lines(subscriber_);
  ServiceHostSettings settings;
  settings.name = "trajectory";
  settings.options.partition = partition_;
  settings.handle_signals = false;
  settings.domain = test_domain();
  ServiceHost host(std::move(settings));
  ASSERT_TRUE(lines.reader().wait_for_writers(1, kDiscoveryTimeout));
  host.set_state(LifecycleState::ready);  // logged by the host: "trajectory: CONFIGURING -> READY"
  bool found = false;
  (void)eventually([&] {
    for (const auto& line : lines.wait_for(1, 100ms)) {
      if (std::string(line.name) == "trajectory" && std::string(line.message).find("-> READY") != std::string::npos) {
        found = line.level == cdpr_LOG_LEVEL_INFO && std::string(line.file) == "service_host.cpp" && line.line > 0;
      }
    }
    return found;
  });
  EXPECT_TRUE(found) << "no LogLine 'trajectory: ... -> READY' from service_host.cpp";
  EXPECT_EQ(host.finish(), 0);
}

}  // namespace
}  // namespace cdpr::runtime::test
