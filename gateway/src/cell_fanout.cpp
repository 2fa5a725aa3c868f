#include "cell_fanout.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "websocket_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

CellFanout::CellFanout(asio::io_context& io, ServerContext& context)
    : context_(context), strand_(asio::make_strand(io)), timer_(strand_),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / context.options.snapshot_rate))),
      // The scene's static entities about once a second for late subscribers.
      foxglove_(static_cast<std::uint32_t>(std::max(1.0, context.options.snapshot_rate))) {}

void CellFanout::start() {
  asio::dispatch(strand_, [self = shared_from_this()] {
    self->next_tick_ = std::chrono::steady_clock::now() + self->period_;
    self->schedule();
  });
}

void CellFanout::stop() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->timer_.cancel();
  });
}

void CellFanout::schedule() {
  if (stopped_) {
    return;
  }
  timer_.expires_at(next_tick_);
  timer_.async_wait([self = shared_from_this()](beast::error_code error) {
    if (error || self->stopped_) {
      return;
    }
    self->tick();
    // Fixed rate without drift; after a stall skip the missed ticks instead of bursting.
    const auto now = std::chrono::steady_clock::now();
    self->next_tick_ += self->period_;
    if (self->next_tick_ < now) {
      self->next_tick_ = now + self->period_;
    }
    self->schedule();
  });
}

void CellFanout::tick() {
  if (context_.router.expire_stale_lease(CommandRouter::Clock::now())) {
    context_.broadcast_session_state();
  }
  fan_out_snapshot();
  fan_out_latest<hmi::CellGeometry>(ServerChannel::geometry, context_.hub.geometry(), sent_geometry_version_);
  fan_out_latest<hmi::ProgramText>(ServerChannel::program, context_.hub.program(), sent_program_version_);

  const auto events = context_.hub.take_part_events();
  if (!events.empty()) {
    const auto sessions = context_.sessions.sessions();
    for (const auto& event : events) {
      const auto payload = std::make_shared<const std::string>(event.SerializeAsString());
      for (const auto& session : sessions) {
        session->deliver(ServerChannel::parts, payload, event.stamp_ns());
      }
    }
  }
  const auto lines = context_.hub.take_log_lines();
  if (!lines.empty()) {
    const auto sessions = context_.sessions.sessions();
    for (const auto& line : lines) {
      const auto payload = std::make_shared<const std::string>(line.SerializeAsString());
      const auto stamp_ns = static_cast<std::uint64_t>(line.timestamp().seconds()) * 1'000'000'000ULL +
                            static_cast<std::uint64_t>(line.timestamp().nanos());
      for (const auto& session : sessions) {
        session->deliver(ServerChannel::log, payload, stamp_ns);
      }
    }
  }
  const auto dropped = context_.hub.dropped_part_events();
  if (dropped != reported_dropped_part_events_) {
    spdlog::warn("gateway: {} part events dropped (queue full)", dropped - reported_dropped_part_events_);
    reported_dropped_part_events_ = dropped;
  }
}

void CellFanout::fan_out_snapshot() {
  const auto latest = context_.hub.snapshot();
  if (!latest.value || latest.version == sent_snapshot_version_) {
    return;
  }
  sent_snapshot_version_ = latest.version;
  hmi::CellSnapshot snapshot = *latest.value;
  const auto lease = context_.router.lease();
  snapshot.mutable_teleop()->set_lease_held(lease.held);
  snapshot.mutable_teleop()->set_lease_holder(lease.holder_name);
  const auto payload = std::make_shared<const std::string>(snapshot.SerializeAsString());
  const auto sessions = context_.sessions.sessions();
  for (const auto& session : sessions) {
    session->deliver(ServerChannel::snapshot, payload, snapshot.stamp_ns());
  }
  const auto geometry = context_.hub.geometry();
  const auto program = context_.hub.program();
  for (const auto& foxglove_payload : foxglove_.update(snapshot, geometry.value.get(), geometry.version,
                                                       program.value.get(), program.version)) {
    for (const auto& session : sessions) {
      session->deliver(foxglove_payload.channel, foxglove_payload.bytes, snapshot.stamp_ns());
    }
  }
}

template <typename Message>
void CellFanout::fan_out_latest(ServerChannel channel, const typename LatestValueSlot<Message>::Snapshot& latest,
                                std::uint64_t& sent_version) {
  if (!latest.value || latest.version == sent_version) {
    return;
  }
  sent_version = latest.version;
  const auto payload = std::make_shared<const std::string>(latest.value->SerializeAsString());
  for (const auto& session : context_.sessions.sessions()) {
    session->deliver(channel, payload, latest.value->stamp_ns());
  }
}

} // namespace cdpr::gateway
