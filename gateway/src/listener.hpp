#pragma once

#include <memory>

#include "beast.hpp"
#include "server_context.hpp"

namespace cdpr::gateway {

// Accepts TCP connections and hands each to an HttpSession on its own strand.
class Listener : public std::enable_shared_from_this<Listener> {
public:
  // Binds and listens; throws std::runtime_error naming the endpoint when that fails.
  Listener(net_detail::asio::io_context& io, const net_detail::tcp::endpoint& endpoint, ServerContext& context);

  void run();
  void stop(); // thread-safe
  [[nodiscard]] std::uint16_t port() const { return port_; }

private:
  void do_accept();
  void on_accept(net_detail::beast::error_code error, net_detail::tcp::socket socket);

  net_detail::asio::io_context& io_;
  net_detail::tcp::acceptor acceptor_;
  ServerContext& context_;
  std::uint16_t port_ = 0;
};

} // namespace cdpr::gateway
