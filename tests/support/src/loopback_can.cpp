#include <dqp/test/loopback_can.hpp>

namespace dqp::test {

CanResult LoopbackCanPair::End::send(const CanFrame& frame) {
  if (state_ == BusState::kBusOff) {
    ++stats_.tx_dropped;
    return CanResult::kBusOff;
  }
  End& to = *peer_;
  if (to.count_ == kDepth) {
    ++stats_.tx_dropped;
    return CanResult::kWouldBlock;
  }
  CanFrame& queued = to.queue_[(to.head_ + to.count_) % kDepth];
  queued = frame;
  queued.timestamp_us = time_us_;
  ++to.count_;
  ++stats_.tx_frames;
  return CanResult::kOk;
}

CanResult LoopbackCanPair::End::receive(CanFrame& frame, std::int64_t /*timeout_ns: nothing else can send meanwhile*/) {
  if (count_ == 0) return CanResult::kTimeout;
  frame = queue_[head_];
  head_ = (head_ + 1) % kDepth;
  --count_;
  ++stats_.rx_frames;
  return CanResult::kOk;
}

}  // namespace dqp::test
