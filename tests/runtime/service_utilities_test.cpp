// Lifecycle rules, cycle statistics, periodic timing, options and domain selection.

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>

#include <cstdlib>
#include <random>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/service/cycle_statistics.hpp"
#include "cdpr/runtime/service/lifecycle.hpp"
#include "cdpr/runtime/service/logging.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/periodic_timer.hpp"
#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::runtime::test {
namespace {

using namespace std::chrono_literals;
using S = LifecycleState;

TEST(Lifecycle, AllowsTheDocumentedTransitionsOnly) {
  EXPECT_TRUE(is_allowed_transition(S::configuring, S::ready));
  EXPECT_TRUE(is_allowed_transition(S::ready, S::active));
  EXPECT_TRUE(is_allowed_transition(S::active, S::ready));
  EXPECT_TRUE(is_allowed_transition(S::active, S::stopping));
  EXPECT_TRUE(is_allowed_transition(S::stopping, S::finished));
  EXPECT_TRUE(is_allowed_transition(S::fault, S::stopping));
  for (const S from : {S::configuring, S::ready, S::active, S::stopping}) {
    EXPECT_TRUE(is_allowed_transition(from, S::fault)) << to_string(from);
  }
  EXPECT_FALSE(is_allowed_transition(S::configuring, S::active));
  EXPECT_FALSE(is_allowed_transition(S::active, S::finished));
  EXPECT_FALSE(is_allowed_transition(S::fault, S::active));
  EXPECT_FALSE(is_allowed_transition(S::fault, S::finished));
  EXPECT_FALSE(is_allowed_transition(S::finished, S::stopping));
  EXPECT_EQ(to_string(S::active), "ACTIVE");
}

TEST(CycleStatistics, BinsCoverEveryValueWithinOneSixteenth) {
  std::mt19937_64 random(42);
  for (int i = 0; i < 10000; ++i) {
    const std::uint64_t value = random() >> (1 + random() % 63);  // recorded values are int64 >= 0
    const std::size_t bin = CycleStatistics::bin_of(value);
    ASSERT_LT(bin, CycleStatistics::kBinCount);
    const std::uint64_t edge = CycleStatistics::bin_upper_edge(bin);
    ASSERT_GE(edge, value);
    ASSERT_LE(static_cast<double>(edge - value), static_cast<double>(value) / 16.0 + 1.0) << value;
  }
}

TEST(CycleStatistics, PercentilesOfAUniformSample) {
  CycleStatistics statistics;
  for (int i = 1; i <= 1000; ++i) statistics.record(std::chrono::microseconds(i), i % 100 == 0);
  const auto snapshot = statistics.snapshot();
  EXPECT_EQ(snapshot.cycles, 1000U);
  EXPECT_EQ(snapshot.missed_deadlines, 10U);
  EXPECT_EQ(snapshot.max_ns, 1'000'000);
  EXPECT_NEAR(static_cast<double>(snapshot.p50_ns), 500'000.0, 500'000.0 / 16.0);
  EXPECT_NEAR(static_cast<double>(snapshot.p99_ns), 990'000.0, 990'000.0 / 16.0);
  EXPECT_LE(snapshot.p99_ns, snapshot.max_ns);
  statistics.reset();
  EXPECT_EQ(statistics.snapshot().cycles, 0U);
  EXPECT_EQ(statistics.percentile_ns(0.5), 0);
}

TEST(PeriodicTimer, KeepsAbsolutePeriodsAndSkipsOverruns) {
  // Written to hold on a loaded machine: late wake-ups only add skipped periods, never drift.
  constexpr std::int64_t kPeriod = 5'000'000;
  const std::int64_t start = monotonic_now_ns();
  PeriodicTimer timer(std::chrono::nanoseconds(kPeriod), start);
  std::uint64_t skipped = 0;
  Tick tick{};
  for (int i = 0; i < 10; ++i) {
    tick = timer.wait_next();
    skipped += tick.skipped;
    EXPECT_EQ(tick.scheduled_ns, start + static_cast<std::int64_t>(tick.index + 1) * kPeriod);  // on the grid
    EXPECT_GE(tick.lateness_ns, 0);
    EXPECT_LT(tick.lateness_ns, kPeriod);
  }
  EXPECT_EQ(tick.index, 9U + skipped);
  EXPECT_GE(monotonic_now_ns() - start, 10 * kPeriod);  // ten periods at least, never shorter

  std::this_thread::sleep_for(23ms);  // overrun by four whole periods or more
  tick = timer.wait_next();
  skipped += tick.skipped;
  EXPECT_GE(tick.skipped, 3U);
  EXPECT_EQ(timer.overruns(), skipped);
  EXPECT_LT(tick.lateness_ns, kPeriod);
  EXPECT_THROW(PeriodicTimer(0ns), std::invalid_argument);
}

TEST(ServiceOptions, ParseTheCommonFlagsAndDefaultThePartitionToTheCell) {
  CLI::App app;
  ServiceOptions options;
  add_service_options(app, options, false);
  const char* argv[] = {"svc", "--domain", "17", "--log-level", "debug", "--cell", "deploy/cells/romp.textproto"};
  ASSERT_NO_THROW(app.parse(7, argv));
  EXPECT_EQ(options.domain_id, 17U);
  EXPECT_EQ(options.log_level, "debug");
  EXPECT_EQ(resolve_partition(options, "ROMP"), "ROMP");
  EXPECT_EQ(resolve_partition(options, ""), "romp");
  options.partition = "bench";
  EXPECT_EQ(resolve_partition(options, "ROMP"), "bench");

  CLI::App bad;
  ServiceOptions bad_options;
  add_service_options(bad, bad_options, false);
  const char* bad_argv[] = {"svc", "--log-level", "loud"};
  EXPECT_THROW(bad.parse(3, bad_argv), CLI::ValidationError);
  EXPECT_THROW((void)parse_log_level("loud"), std::invalid_argument);
  EXPECT_EQ(parse_log_level("warn"), spdlog::level::warn);
}

TEST(DomainConfig, CommandLineThenEnvironmentThenZero) {
  ::unsetenv("CDPR_DOMAIN");
  EXPECT_EQ(dds::resolve_domain_id(std::nullopt), 0U);
  ::setenv("CDPR_DOMAIN", "12", 1);
  EXPECT_EQ(dds::resolve_domain_id(std::nullopt), 12U);
  EXPECT_EQ(dds::resolve_domain_id(5U), 5U);
  ::setenv("CDPR_DOMAIN", "12x", 1);
  EXPECT_THROW((void)dds::resolve_domain_id(std::nullopt), std::invalid_argument);
  ::setenv("CDPR_DOMAIN", "500", 1);
  EXPECT_THROW((void)dds::resolve_domain_id(std::nullopt), std::invalid_argument);
  ::unsetenv("CDPR_DOMAIN");
}

TEST(DomainConfig, LocalXmlUnlessCycloneDdsUriIsSet) {
  ::unsetenv("CYCLONEDDS_URI");
  ::unsetenv("CDPR_CYCLONEDDS_CONFIG");
  const dds::DomainConfig local = dds::resolve_domain_config(3U);
  EXPECT_EQ(local.domain_id, 3U);
  EXPECT_NE(local.config.find("local.xml"), std::string::npos) << local.origin;

  ::setenv("CDPR_CYCLONEDDS_CONFIG", CDPR_TEST_CYCLONEDDS_XML, 1);
  EXPECT_NE(dds::resolve_domain_config(3U).origin.find("CDPR_CYCLONEDDS_CONFIG"), std::string::npos);
  ::setenv("CDPR_CYCLONEDDS_CONFIG", "/nonexistent/cyclone.xml", 1);
  EXPECT_THROW((void)dds::resolve_domain_config(3U), std::invalid_argument);
  ::unsetenv("CDPR_CYCLONEDDS_CONFIG");

  ::setenv("CYCLONEDDS_URI", "file:///somewhere/else.xml", 1);
  const dds::DomainConfig user = dds::resolve_domain_config(3U);
  EXPECT_TRUE(user.config.empty());  // Cyclone reads CYCLONEDDS_URI itself
  EXPECT_NE(user.origin.find("CYCLONEDDS_URI"), std::string::npos);
  ::unsetenv("CYCLONEDDS_URI");
}

}  // namespace
}  // namespace cdpr::runtime::test
