#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include "beast.hpp"
#include "cdpr/gateway/channel_catalog.hpp"
#include "foxglove_channels.hpp"
#include "server_context.hpp"

namespace cdpr::gateway {

// The periodic task that moves cell data from the CellDataHub to the sessions, at the snapshot
// rate: new snapshot (decimated: only the newest is sent) with the Foxglove channels derived from
// it (foxglove_channels.hpp), changed geometry and program, queued part events and log lines (/log); it also expires a
// stale teleop lease. Runs on its own strand; never blocks on a
// session (each delivery is posted to the session's strand).
class CellFanout : public std::enable_shared_from_this<CellFanout> {
public:
  CellFanout(net_detail::asio::io_context& io, ServerContext& context);

  void start();
  void stop(); // thread-safe

private:
  void schedule();
  void tick();
  void fan_out_snapshot();
  template <typename Message>
  void fan_out_latest(ServerChannel channel, const typename LatestValueSlot<Message>::Snapshot& latest,
                      std::uint64_t& sent_version);

  ServerContext& context_;
  net_detail::asio::strand<net_detail::asio::io_context::executor_type> strand_;
  net_detail::asio::steady_timer timer_;
  std::chrono::steady_clock::duration period_;
  std::chrono::steady_clock::time_point next_tick_;
  bool stopped_ = false;
  std::uint64_t sent_snapshot_version_ = 0;
  std::uint64_t sent_geometry_version_ = 0;
  std::uint64_t sent_program_version_ = 0;
  std::uint64_t reported_dropped_part_events_ = 0;
  FoxgloveChannels foxglove_;
};

} // namespace cdpr::gateway
