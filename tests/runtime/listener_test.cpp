// Listener callbacks: deadline missed when a writer stops, liveliness lost when the writer's
// participant is deleted or its process is killed, publication / subscription matched.

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <csignal>
#include <mutex>
#include <optional>
#include <vector>

#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_fixture.hpp"

namespace cdpr::runtime::test {
namespace {

using Listeners = DdsTest;

TEST_F(Listeners, DeadlineMissedFiresOnlyAfterTheWriterStops) {
  // 50 Hz cell: deadline 5 cycles = 100 ms, samples every 10 ms meet it with a wide margin.
  const dds::Qos qos = dds::qos_for(dds::TopicKind::drive_state, 50.0);
  std::atomic<std::uint32_t> reader_misses{0};
  std::atomic<std::uint32_t> writer_misses{0};
  dds::ReaderCallbacks reader_callbacks;
  reader_callbacks.on_deadline_missed = [&](const dds::DeadlineMissedStatus& s) { reader_misses = s.total_count; };
  dds::WriterCallbacks writer_callbacks;
  writer_callbacks.on_deadline_missed = [&](const dds::DeadlineMissedStatus& s) { writer_misses = s.total_count; };
  dds::Reader<cdpr_DriveState> reader(subscriber_, qos, reader_callbacks);
  dds::Writer<cdpr_DriveState> writer(publisher_, qos, writer_callbacks);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));

  cdpr_DriveState state{};
  for (int i = 0; i < 30; ++i) {
    state.cycle = static_cast<uint64_t>(i);
    ASSERT_EQ(writer.write(state), dds::WriteResult::ok);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(reader_misses.load(), 0U);
  EXPECT_EQ(writer_misses.load(), 0U);

  // The writer stops: the reader's deadline fires within a few deadline periods.
  const auto stopped = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually([&] { return reader_misses.load() > 0; }, 3s));
  EXPECT_GE(std::chrono::steady_clock::now() - stopped, 50ms);
  EXPECT_TRUE(eventually([&] { return writer_misses.load() > 0; }, 3s));
}

TEST_F(Listeners, ADataListenerReadsWhatArrivedAndTheOwnersTakeStillGetsEverySample) {
  // The pattern of cdpr-sim --command-latency-out: the listener looks (read_unread), the owner's
  // thread takes.
  dds::Qos qos = dds::qos_for(dds::TopicKind::drive_command, 500.0);
  qos.keep_last(16);  // the five samples stay until the take
  std::mutex mutex;
  std::vector<std::uint64_t> seen;
  std::optional<dds::Reader<cdpr_DriveCommand>> reader;
  std::atomic<bool> listening{false};
  dds::ReaderCallbacks callbacks;
  callbacks.on_data_available = [&] {
    if (!listening.load()) return;
    std::array<cdpr_DriveCommand, 8> batch{};
    const auto read = reader->read_unread(batch);
    const std::lock_guard lock(mutex);
    for (std::size_t i = 0; i < read.count; ++i) seen.push_back(batch[i].cycle);
  };
  reader.emplace(subscriber_, qos, callbacks);
  listening = true;
  dds::Writer<cdpr_DriveCommand> writer(publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  cdpr_DriveCommand command{};
  for (std::uint64_t k = 1; k <= 5; ++k) {
    command.cycle = k;
    ASSERT_EQ(writer.write(command), dds::WriteResult::ok);
  }
  ASSERT_TRUE(eventually([&] {
    const std::lock_guard lock(mutex);
    return seen.size() == 5;
  }));
  {
    const std::lock_guard lock(mutex);
    EXPECT_EQ(seen, (std::vector<std::uint64_t>{1, 2, 3, 4, 5})) << "each sample read once, in order";
  }
  std::array<cdpr_DriveCommand, 8> again{};
  EXPECT_EQ(reader->read_unread(again).count, 0U) << "read samples are not unread any more";
  std::array<cdpr_DriveCommand, 8> taken{};
  const auto result = reader->take_all(taken);
  ASSERT_EQ(result.count, 5U) << "reading left the samples for the take";
  EXPECT_EQ(taken[0].cycle, 1U);
  EXPECT_EQ(taken[4].cycle, 5U);
  listening = false;
  reader.reset();
}

TEST_F(Listeners, MatchedCallbacksCountPeers) {
  std::atomic<std::uint32_t> readers{0};
  std::atomic<std::uint32_t> writers{0};
  dds::WriterCallbacks writer_callbacks;
  writer_callbacks.on_publication_matched = [&](const dds::MatchedStatus& s) { readers = s.current_count; };
  dds::ReaderCallbacks reader_callbacks;
  reader_callbacks.on_subscription_matched = [&](const dds::MatchedStatus& s) { writers = s.current_count; };
  const dds::Qos qos = dds::qos_for(dds::TopicKind::safety_request, 500.0);
  dds::Writer<cdpr_SafetyRequest> writer(publisher_, qos, writer_callbacks);
  {
    dds::Reader<cdpr_SafetyRequest> reader(subscriber_, qos, reader_callbacks);
    EXPECT_TRUE(eventually([&] { return readers.load() == 1 && writers.load() == 1; }));
  }
  EXPECT_TRUE(eventually([&] { return readers.load() == 0; }));
}

TEST_F(Listeners, LivelinessLostWhenTheWriterParticipantIsDeleted) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::service_status, 500.0);
  std::atomic<std::uint32_t> alive{0};
  std::atomic<std::uint32_t> changes{0};
  dds::ReaderCallbacks callbacks;
  callbacks.on_liveliness_changed = [&](const dds::LivelinessChangedStatus& s) {
    alive = s.alive_count;
    ++changes;
  };
  dds::Reader<cdpr_ServiceStatus> reader(subscriber_, qos, callbacks);

  auto other = std::make_unique<dds::Participant>(test_domain(), "doomed");
  auto publisher = std::make_unique<dds::Publisher>(*other, partition_);
  auto writer = std::make_unique<dds::Writer<cdpr_ServiceStatus>>(*publisher, qos);
  dds::OwnedSample<cdpr_ServiceStatus> status;
  dds::assign_string(status->name, "doomed");
  ASSERT_TRUE(writer->wait_for_readers(1, kDiscoveryTimeout));
  ASSERT_EQ(writer->write(*status), dds::WriteResult::ok);
  ASSERT_TRUE(eventually([&] { return alive.load() == 1; }));

  other.reset();  // deletes the participant and, with it, its publisher and writer
  EXPECT_TRUE(eventually([&] { return alive.load() == 0; }, 3s));
  writer.reset();  // their handles are gone already: destroying the wrappers is harmless
  publisher.reset();
  EXPECT_GE(changes.load(), 2U);
}

TEST_F(Listeners, LivelinessLostWhenTheWriterProcessIsKilled) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::service_status, 500.0);
  std::atomic<std::uint32_t> alive{0};
  std::atomic<std::uint32_t> not_alive{0};
  dds::ReaderCallbacks callbacks;
  callbacks.on_liveliness_changed = [&](const dds::LivelinessChangedStatus& s) {
    alive = s.alive_count;
    not_alive = s.not_alive_count;
  };
  dds::Reader<cdpr_ServiceStatus> reader(subscriber_, qos, callbacks);

  ChildProcess child({"status-writer", "--domain", std::to_string(test_domain_id()), "--partition", partition_,
                      "--config", CDPR_TEST_CYCLONEDDS_XML, "--name", "child"});
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(eventually([&] { return alive.load() == 1; })) << "the child's writer was never seen alive";
  dds::OwnedSample<cdpr_ServiceStatus> status;
  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));
  ASSERT_EQ(reader.take_latest(status).status, dds::TakeStatus::ok);
  EXPECT_EQ(dds::view(status->name), "child");

  child.signal(SIGKILL);  // no goodbye: only the 250 ms lease can tell
  ASSERT_TRUE(child.wait_exit(5s).has_value());
  const auto killed = std::chrono::steady_clock::now();
  EXPECT_TRUE(eventually([&] { return alive.load() == 0; }, 3s));
  const auto detection = std::chrono::steady_clock::now() - killed;
  EXPECT_LT(detection, 2s) << "lease 250 ms";
  // Seen as NOT_ALIVE (lease expiry), not as a writer that went away (participant lease, 5 s).
  EXPECT_EQ(not_alive.load(), 1U);
}

}  // namespace
}  // namespace cdpr::runtime::test
