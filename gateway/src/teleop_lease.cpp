#include "cdpr/gateway/teleop_lease.hpp"

namespace cdpr::gateway {

TeleopLease::TeleopLease(std::chrono::milliseconds timeout) : timeout_(timeout) {}

TeleopLease::Decision TeleopLease::on_input(std::uint64_t session_id, const std::string& name, bool dead_man,
                                            Clock::time_point now) {
  if (!holder_) {
    if (!dead_man) {
      return Decision::ignored;
    }
    holder_ = Holder{session_id, name, now};
    return Decision::acquired;
  }
  if (holder_->session_id != session_id) {
    return Decision::refused;
  }
  if (!dead_man) {
    holder_.reset();
    return Decision::released;
  }
  holder_->last_input = now;
  return Decision::renewed;
}

bool TeleopLease::release(std::uint64_t session_id) {
  if (holder_ && holder_->session_id == session_id) {
    holder_.reset();
    return true;
  }
  return false;
}

std::optional<TeleopLease::Holder> TeleopLease::expire_stale(Clock::time_point now) {
  if (holder_ && now - holder_->last_input > timeout_) {
    std::optional<Holder> former = std::move(holder_);
    holder_.reset();
    return former;
  }
  return std::nullopt;
}

} // namespace cdpr::gateway
