#include "server_context.hpp"

#include <google/protobuf/descriptor.h>

#include "cdpr/gateway/channel_catalog.hpp"
#include "cdpr/gateway/foxglove_protocol.hpp"
#include "websocket_session.hpp"

namespace cdpr::gateway {
namespace {

std::string make_advertise_message() {
  std::vector<foxglove::AdvertisedChannel> channels;
  for (const auto& info : server_channels()) {
    channels.push_back({static_cast<std::uint32_t>(info.channel), std::string(info.topic), "protobuf",
                        info.descriptor->full_name(), descriptor_set_base64(*info.descriptor)});
  }
  return foxglove::encode_advertise(channels);
}

std::optional<StaticFileResolver> make_resolver(const GatewayOptions& options) {
  if (!options.hmi_dir) {
    return std::nullopt;
  }
  return StaticFileResolver(*options.hmi_dir);
}

} // namespace

ServerContext::ServerContext(GatewayOptions options_in, TokenStore tokens_in, CellBridge& bridge)
    : options(std::move(options_in)), tokens(std::move(tokens_in)),
      router(bridge, options.teleop_lease_timeout, options.command_limits), files(make_resolver(options)),
      advertise_message(make_advertise_message()), sessions(options.limits.max_clients) {}

void ServerContext::broadcast_session_state() const {
  for (const auto& session : sessions.sessions()) {
    session->notify_session_state();
  }
}

} // namespace cdpr::gateway
