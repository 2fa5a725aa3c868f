#include "listener.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "http_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

Listener::Listener(asio::io_context& io, const tcp::endpoint& endpoint, ServerContext& context)
    : io_(io), acceptor_(asio::make_strand(io)), context_(context) {
  const auto fail = [&](const beast::error_code& error, const char* what) {
    throw std::runtime_error("gateway: cannot " + std::string(what) + " " + endpoint.address().to_string() + ":" +
                             std::to_string(endpoint.port()) + ": " + error.message());
  };
  beast::error_code error;
  acceptor_.open(endpoint.protocol(), error);
  if (error) {
    fail(error, "open");
  }
  acceptor_.set_option(asio::socket_base::reuse_address(true), error);
  acceptor_.bind(endpoint, error);
  if (error) {
    fail(error, "bind");
  }
  acceptor_.listen(asio::socket_base::max_listen_connections, error);
  if (error) {
    fail(error, "listen on");
  }
  port_ = acceptor_.local_endpoint().port();
}

void Listener::run() { do_accept(); }

void Listener::stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    beast::error_code ignored;
    self->acceptor_.close(ignored);
  });
}

void Listener::do_accept() {
  acceptor_.async_accept(asio::make_strand(io_), beast::bind_front_handler(&Listener::on_accept, shared_from_this()));
}

void Listener::on_accept(beast::error_code error, tcp::socket socket) {
  if (error == asio::error::operation_aborted || !acceptor_.is_open()) {
    return;
  }
  if (error) {
    spdlog::warn("gateway: accept failed: {}", error.message());
  } else {
    std::make_shared<HttpSession>(std::move(socket), context_)->run();
  }
  do_accept();
}

} // namespace cdpr::gateway
