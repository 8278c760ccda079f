// Both ends of an authenticated bus over an in-memory CAN pair: the vehicle
// end (dqp-sim's BusVehicle) obeys only the node's authentic, fresh
// setpoints and heartbeats and holds when only forged ones arrive; the node's
// link takes only authentic, fresh inputs and counts what it refuses.
#include <gtest/gtest.h>

#include <memory>

#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/hal/clock.hpp>
#include <dqp/sim/bus_vehicle.hpp>
#include <dqp/test/loopback_can.hpp>

namespace dqp::sim {
namespace {

using protocol::BusKey;
using protocol::Direction;
using protocol::FrameSealer;

BusKey key_of(std::uint8_t seed) {
  BusKey k;
  for (auto& b : k.bytes) b = seed;
  return k;
}

CanFrame setpoint_frame(double t) {
  CanFrame f;
  protocol::SetpointMsg sp;
  sp.time_s = t;
  sp.position = Vec3(4, 5, 3);
  EXPECT_EQ(protocol::encode(sp, f), Status::kOk);
  return f;
}
CanFrame heartbeat_frame(double t) {
  CanFrame f;
  protocol::Heartbeat hb;
  hb.time_s = t;
  EXPECT_EQ(protocol::encode(hb, f), Status::kOk);
  return f;
}

// The node's side of the pair sends `f`, sealed by `sealer` (or not), stamped now.
void node_sends(test::LoopbackCanPair::End& node, CanFrame f, FrameSealer* sealer) {
  const std::int64_t now = hal::utc_now_us();
  if (sealer) ASSERT_EQ(sealer->seal(f, now), Status::kOk);
  node.set_time_us(now);
  ASSERT_EQ(node.send(f), hal::CanResult::kOk);
}

TEST(BusAuthentication, TheVehicleRefusesForgedSetpointsAndHoldsWhenOnlyTheyArrive) {
  auto bus = std::make_unique<test::LoopbackCanPair>();
  BusAuthentication auth;
  auth.key = key_of(7);
  BusVehicle vehicle(bus->b, BusFaults{}, auth);
  vehicle.setpoint_at = vehicle.heartbeat_at = 0.0;
  FrameSealer node(key_of(7), Direction::kNodeToVehicle), rogue(key_of(8), Direction::kNodeToVehicle);
  // 1 s of forged setpoints and heartbeats (another key), and unsigned ones.
  for (int k = 0; k < 50; ++k) {
    node_sends(bus->a, setpoint_frame(0.02 * k), k % 2 ? &rogue : nullptr);
    if (k % 5 == 0) node_sends(bus->a, heartbeat_frame(0.02 * k), &rogue);
    vehicle.pump(0.02 * k);
  }
  EXPECT_EQ(vehicle.setpoints, 0);
  EXPECT_EQ(vehicle.heartbeats, 0);
  EXPECT_EQ(vehicle.refused_unauthentic, 60);
  EXPECT_TRUE(vehicle.node_silent(1.0));  // the vehicle's failsafe: hold
  // The node's own frames are obeyed; a replay of one is not.
  CanFrame sp = setpoint_frame(1.0);
  ASSERT_EQ(node.seal(sp, hal::utc_now_us()), Status::kOk);
  node_sends(bus->a, sp, nullptr);
  node_sends(bus->a, heartbeat_frame(1.0), &node);
  vehicle.pump(1.0);
  EXPECT_EQ(vehicle.setpoints, 1);
  EXPECT_FALSE(vehicle.node_silent(1.1));
  EXPECT_NEAR(vehicle.setpoint.position.x(), 4.0, 1e-9);
  node_sends(bus->a, sp, nullptr);
  vehicle.pump(1.2);
  EXPECT_EQ(vehicle.setpoints, 1);
  EXPECT_EQ(vehicle.refused_stale, 1);
}

TEST(BusAuthentication, TheNodeTakesOnlyAuthenticFreshInputs) {
  auto bus = std::make_unique<test::LoopbackCanPair>();
  hal::CanVehicleLink link(bus->a);
  const std::int64_t start = hal::utc_now_us();
  link.set_time_origin_us(start / 1'000'000 * 1'000'000);
  FrameSealer node_sealer(key_of(3), Direction::kNodeToVehicle);
  protocol::FrameVerifier node_verifier(key_of(3), Direction::kVehicleToNode, start, 100'000);
  link.set_authentication(node_sealer, node_verifier);
  FrameSealer vehicle(key_of(3), Direction::kVehicleToNode), rogue(key_of(4), Direction::kVehicleToNode);
  auto send = [&](FrameSealer& by, const protocol::MissionCommand& c) {
    CanFrame f;
    EXPECT_EQ(protocol::encode(c, f), Status::kOk);
    const std::int64_t now = hal::utc_now_us();
    EXPECT_EQ(by.seal(f, now), Status::kOk);
    bus->b.set_time_us(now);
    EXPECT_EQ(bus->b.send(f), hal::CanResult::kOk);
    return f;
  };
  const protocol::MissionCommand go{1, protocol::CommandAction::kGoto, 0, 1, Vec3(10, 10, 3)};
  const protocol::MissionCommand start_cmd{1, protocol::CommandAction::kStart, 0, 0, Vec3::Zero()};
  send(rogue, go);
  send(vehicle, go);
  const CanFrame started = send(vehicle, start_cmd);
  bus->b.set_time_us(hal::utc_now_us());
  ASSERT_EQ(bus->b.send(started), hal::CanResult::kOk);  // a replay
  link.pump(0);
  NodeInput input;
  auto scan = std::make_unique<Scan>();
  int commands = 0;
  while (link.poll(1e9, input, *scan)) commands += input.kind == NodeInput::Kind::kCommand;
  EXPECT_EQ(commands, 2);
  const LinkCounters c = link.counters();
  EXPECT_EQ(c.unauthentic_frames, 1u);
  EXPECT_EQ(c.stale_frames, 1u);
  EXPECT_EQ(c.rejected_frames, 0u);
  // What the node sends is sealed: the vehicle's verifier takes it.
  protocol::SetpointMsg sp;
  sp.time_s = 0.5;
  link.send_setpoint(sp);
  CanFrame out;
  ASSERT_EQ(bus->b.receive(out, 0), hal::CanResult::kOk);
  out.timestamp_us = start / 1'000'000 * 1'000'000 + 500'000;
  protocol::FrameVerifier at_vehicle(key_of(3), Direction::kNodeToVehicle, start - 1'000'000, 100'000);
  EXPECT_EQ(at_vehicle.verify(out), protocol::Verdict::kAuthentic);
}

}  // namespace
}  // namespace dqp::sim
