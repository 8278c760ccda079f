#pragma once
// Two CanPorts joined back to back in memory: what one sends, the other
// receives, in order, up to a fixed queue depth. For tests of whatever sits
// on a CAN port (the node loop, the codec), on any machine. Single-threaded:
// receive() never waits; a full queue makes send() return kWouldBlock.
#include <cstddef>

#include <dqp/hal/can_port.hpp>

namespace dqp::test {

using hal::BusState;
using hal::CanPort;
using hal::CanResult;
using hal::CanStats;

class LoopbackCanPair {
 public:
  static constexpr std::size_t kDepth = 4096;

  class End final : public CanPort {
   public:
    CanResult send(const CanFrame& frame) override;
    CanResult receive(CanFrame& frame, std::int64_t timeout_ns) override;
    BusState state() const override { return state_; }
    const CanStats& stats() const override { return stats_; }
    // Test hooks: the state this end reports, frames waiting for it, and the
    // time (UTC us) it stamps on what it sends (the receive time at the peer).
    void set_state(BusState s) { state_ = s; }
    void set_time_us(std::int64_t t) { time_us_ = t; }
    std::size_t queued() const { return count_; }

   private:
    friend class LoopbackCanPair;
    End* peer_ = nullptr;
    CanFrame queue_[kDepth];
    std::size_t head_ = 0, count_ = 0;
    BusState state_ = BusState::kActive;
    CanStats stats_{};
    std::int64_t time_us_ = 0;
  };

  LoopbackCanPair() {
    a.peer_ = &b;
    b.peer_ = &a;
  }
  LoopbackCanPair(const LoopbackCanPair&) = delete;
  LoopbackCanPair& operator=(const LoopbackCanPair&) = delete;

  End a, b;
};

}  // namespace dqp::test
