#include "server_context.hpp"

#include <google/protobuf/descriptor.h>
#include <openssl/ssl.h>

#include "cdpr/gateway/channel_catalog.hpp"
#include "cdpr/gateway/foxglove_protocol.hpp"
#include "websocket_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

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

std::unique_ptr<AuditLog> make_audit(const GatewayOptions& options, CellBridge& bridge) {
  if (!options.audit) {
    return nullptr;
  }
  return std::make_unique<AuditLog>(*options.audit,
                                    [&bridge](const AuditRecord& record) { bridge.publish_audit(record); });
}

std::unique_ptr<ssl::context> make_tls(const GatewayOptions& options) {
  if (!options.tls) {
    return nullptr;
  }
  return make_tls_context(*options.tls);
}

} // namespace

std::unique_ptr<ssl::context> make_tls_context(const TlsOptions& options) {
  auto context = std::make_unique<ssl::context>(ssl::context::tls_server);
  context->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                       ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 | ssl::context::single_dh_use);
  if (SSL_CTX_set_min_proto_version(context->native_handle(), TLS1_2_VERSION) != 1) {
    throw std::runtime_error("TLS: cannot require TLS 1.2 or newer");
  }
  const auto load = [](const std::filesystem::path& file, const char* what, auto&& action) {
    beast::error_code error;
    action(error);
    if (error) {
      throw std::runtime_error(std::string("TLS ") + what + " " + file.string() + ": " + error.message());
    }
  };
  load(options.certificate, "certificate (--tls-cert)", [&](beast::error_code& error) {
    context->use_certificate_chain_file(options.certificate.string(), error);
  });
  load(options.private_key, "key (--tls-key)", [&](beast::error_code& error) {
    context->use_private_key_file(options.private_key.string(), ssl::context::pem, error);
  });
  if (SSL_CTX_check_private_key(context->native_handle()) != 1) {
    throw std::runtime_error("TLS key " + options.private_key.string() + " does not belong to the certificate " +
                             options.certificate.string());
  }
  if (options.client_ca) {
    load(*options.client_ca, "client CA (--tls-client-ca)",
         [&](beast::error_code& error) { context->load_verify_file(options.client_ca->string(), error); });
    STACK_OF(X509_NAME)* names = SSL_load_client_CA_file(options.client_ca->c_str());
    if (names != nullptr) {
      SSL_CTX_set_client_CA_list(context->native_handle(), names);
    }
    context->set_verify_mode(ssl::verify_peer | ssl::verify_fail_if_no_peer_cert);
  }
  return context;
}

ServerContext::ServerContext(GatewayOptions options_in, TokenStore tokens_in, CellBridge& bridge)
    : options(std::move(options_in)), audit(make_audit(options, bridge)),
      router(bridge, options.teleop_lease_timeout, options.command_limits, audit.get()),
      files(make_resolver(options)), advertise_message(make_advertise_message()),
      sessions(options.limits.max_clients), logins(options.session_lifetime, options.max_login_sessions),
      login_throttle(options.login_limits), tls(make_tls(options)),
      tokens_(std::make_shared<const TokenStore>(std::move(tokens_in))) {}

void ServerContext::broadcast_session_state() const {
  for (const auto& session : sessions.sessions()) {
    session->notify_session_state();
  }
}

std::shared_ptr<const TokenStore> ServerContext::tokens() const {
  const std::lock_guard lock(tokens_mutex_);
  return tokens_;
}

void ServerContext::set_tokens(TokenStore tokens) {
  auto fresh = std::make_shared<const TokenStore>(std::move(tokens));
  const std::lock_guard lock(tokens_mutex_);
  tokens_.swap(fresh);
}

void ServerContext::audit_event(std::string command, bool accepted, std::string reason, const Identity* identity,
                                const std::string& address, std::uint64_t session_id) const {
  if (!audit) {
    return;
  }
  AuditRecord record;
  record.command = std::move(command);
  record.answer = accepted ? "accepted" : "refused";
  record.reason = std::move(reason);
  if (identity != nullptr) {
    record.role = identity->authenticated ? std::string(to_string(identity->role)) : std::string();
    record.name = identity->name;
  }
  record.address = address;
  record.session_id = session_id;
  audit->record(record);
}

} // namespace cdpr::gateway
