// hal's portable CAN parts: the in-memory loopback port and the node's
// vehicle link over a port.
#include <gtest/gtest.h>

#include <memory>

#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/test/loopback_can.hpp>
#include <dqp/protocol/messages.hpp>

namespace dqp::hal {
using test::LoopbackCanPair;

namespace {

CanFrame numbered(std::uint32_t n) {
  CanFrame f;
  f.id = 0x123;
  f.len = 8;
  for (int b = 0; b < 4; ++b) f.data[b] = static_cast<std::uint8_t>(n >> (8 * b));
  return f;
}

std::uint32_t number_of(const CanFrame& f) {
  std::uint32_t n = 0;
  for (int b = 0; b < 4; ++b) n |= static_cast<std::uint32_t>(f.data[b]) << (8 * b);
  return n;
}

CanFrame vehicle_state_at(double t_s) {
  protocol::VehicleState s;
  s.time_s = t_s;
  s.position = Vec3(1.0, 2.0, 3.0);
  CanFrame f;
  EXPECT_EQ(protocol::encode(s, f), Status::kOk);
  return f;
}

}  // namespace

TEST(LoopbackCan, AFullQueueRefusesTheNextFrameAndKeepsTheOrder) {
  auto bus = std::make_unique<LoopbackCanPair>();
  for (std::uint32_t n = 0; n < LoopbackCanPair::kDepth; ++n) ASSERT_EQ(bus->a.send(numbered(n)), CanResult::kOk) << n;
  EXPECT_EQ(bus->a.send(numbered(99999)), CanResult::kWouldBlock);
  EXPECT_EQ(bus->a.stats().tx_dropped, 1u);
  EXPECT_EQ(bus->b.queued(), LoopbackCanPair::kDepth);
  CanFrame f;
  for (std::uint32_t n = 0; n < LoopbackCanPair::kDepth; ++n) {
    ASSERT_EQ(bus->b.receive(f, 0), CanResult::kOk);
    ASSERT_EQ(number_of(f), n);
  }
  EXPECT_EQ(bus->b.receive(f, 0), CanResult::kTimeout);
  bus->a.set_state(BusState::kBusOff);
  EXPECT_EQ(bus->a.send(numbered(1)), CanResult::kBusOff);
}

// The node loop asks for the inputs up to its own time: a frame received
// later waits for its turn.
TEST(CanVehicleLink, AFrameReceivedAfterTheAskedTimeWaitsForIt) {
  auto bus = std::make_unique<LoopbackCanPair>();
  auto link = std::make_unique<CanVehicleLink>(bus->a);
  link->set_time_origin_us(1'000'000);
  bus->b.set_time_us(1'000'000 + 500'000);  // received at node time 0.5 s
  ASSERT_EQ(bus->b.send(vehicle_state_at(0.5)), CanResult::kOk);
  ASSERT_EQ(link->pump(0), 1);
  NodeInput in;
  auto scan = std::make_unique<Scan>();
  EXPECT_FALSE(link->poll(0.4, in, *scan));
  EXPECT_FALSE(link->poll(0.499, in, *scan));
  ASSERT_TRUE(link->poll(0.5, in, *scan));
  EXPECT_EQ(in.kind, NodeInput::Kind::kState);
  EXPECT_DOUBLE_EQ(in.time_s, 0.5);
  EXPECT_FALSE(link->poll(10.0, in, *scan));
}

// Frames of the node's own messages come from another node on the bus: they
// are counted as such, apart from the frames nobody should send.
TEST(CanVehicleLink, AnotherNodesFramesAreForeignNotRejected) {
  auto bus = std::make_unique<LoopbackCanPair>();
  auto link = std::make_unique<CanVehicleLink>(bus->a);
  protocol::SetpointMsg sp;
  CanFrame setpoint;
  ASSERT_EQ(protocol::encode(sp, setpoint), Status::kOk);
  ASSERT_EQ(bus->b.send(setpoint), CanResult::kOk);
  ASSERT_EQ(bus->b.send(numbered(7)), CanResult::kOk);  // an identifier of no message
  ASSERT_EQ(link->pump(0), 2);
  NodeInput in;
  auto scan = std::make_unique<Scan>();
  EXPECT_FALSE(link->poll(1.0, in, *scan));
  EXPECT_EQ(link->foreign_node_frames(), 1u);
  EXPECT_EQ(link->counters().rejected_frames, 1u);
}

// Any state but error-active is a bus fault in the node's status.
TEST(CanVehicleLink, EveryBusStateButActiveIsAFault) {
  auto bus = std::make_unique<LoopbackCanPair>();
  auto link = std::make_unique<CanVehicleLink>(bus->a);
  EXPECT_FALSE(link->counters().bus_fault);
  for (BusState s : {BusState::kWarning, BusState::kPassive, BusState::kBusOff}) {
    bus->a.set_state(s);
    EXPECT_TRUE(link->counters().bus_fault) << to_string(s);
  }
}

}  // namespace dqp::hal
