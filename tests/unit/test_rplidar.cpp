// The node's own LIDAR: the RPLIDAR A-series protocol (requests and their
// checksum, descriptors, health, the standard scan's samples and their check
// bits, resynchronisation after garbage), the sweep it makes, the device's
// start-up and restart after silence, and the link that poses its sweeps at
// the vehicle state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <dqp/hal/rplidar.hpp>
#include <dqp/hal/rplidar_sensor.hpp>
#include <dqp/hal/sensor_vehicle_link.hpp>
#include <dqp/hal/world_lidar.hpp>
#include <dqp/test/fake_rplidar.hpp>

namespace dqp::hal {
namespace {

using rplidar::Decoder;

std::vector<Decoder::Event> feed_all(Decoder& d, const std::vector<std::uint8_t>& bytes, std::vector<rplidar::Sample>* samples = nullptr) {
  std::vector<Decoder::Event> events;
  for (std::uint8_t b : bytes) {
    const Decoder::Event e = d.feed(b);
    if (e == Decoder::Event::kNone) continue;
    events.push_back(e);
    if (e == Decoder::Event::kSample && samples) samples->push_back(d.sample());
  }
  return events;
}

std::vector<std::uint8_t> sample_bytes(double angle_deg, double distance_m, bool start, int quality = 47) {
  std::uint8_t b[5];
  rplidar::encode_sample({angle_deg, distance_m, static_cast<std::uint8_t>(quality), start}, b);
  return {b, b + 5};
}

TEST(Rplidar, ARequestWithAPayloadEndsWithTheXorOfEveryByteBeforeIt) {
  std::uint8_t out[8];
  ASSERT_EQ(rplidar::encode_request(rplidar::Command::kStop, nullptr, 0, out, sizeof out), 2);
  EXPECT_EQ(out[0], 0xA5);
  EXPECT_EQ(out[1], 0x25);
  // Motor PWM 660 (0x0294): A5 F0 02 94 02, then A5^F0^02^94^02 = C1.
  const std::uint8_t pwm[2] = {0x94, 0x02};
  ASSERT_EQ(rplidar::encode_request(rplidar::Command::kMotorPwm, pwm, 2, out, sizeof out), 6);
  const std::uint8_t expected[6] = {0xA5, 0xF0, 0x02, 0x94, 0x02, 0xC1};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(out[i], expected[i]) << "byte " << i;
  EXPECT_EQ(rplidar::encode_request(rplidar::Command::kMotorPwm, pwm, 2, out, 5), 0) << "no room: nothing written";
}

TEST(Rplidar, TheHealthResponseIsReadAfterItsDescriptor) {
  Decoder d;
  d.expect(rplidar::kHealthDescriptor);
  // Descriptor A5 5A 03 00 00 00 06; status 2 (error), error code 0x1234.
  const auto events = feed_all(d, {0xA5, 0x5A, 0x03, 0x00, 0x00, 0x00, 0x06, 0x02, 0x34, 0x12});
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0], Decoder::Event::kHealth);
  EXPECT_EQ(d.health().status, 2);
  EXPECT_EQ(d.health().error_code, 0x1234);
  EXPECT_EQ(d.discarded_bytes(), 0u);
}

TEST(Rplidar, ASampleIsDecodedFromTheBytesTheProtocolDescribes) {
  Decoder d;
  d.expect(rplidar::kScanDescriptor);
  std::vector<rplidar::Sample> s;
  // Descriptor A5 5A 05 00 00 40 81; then quality 15 with the start flag
  // (0x3D), angle 90 deg = 5760/64 (check bit set: 0x01 0x2D), 1000 mm = 4000/4 (A0 0F).
  feed_all(d, {0xA5, 0x5A, 0x05, 0x00, 0x00, 0x40, 0x81, 0x3D, 0x01, 0x2D, 0xA0, 0x0F}, &s);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_TRUE(s[0].start);
  EXPECT_EQ(s[0].quality, 15);
  EXPECT_DOUBLE_EQ(s[0].angle_deg, 90.0);
  EXPECT_DOUBLE_EQ(s[0].distance_m, 1.0);
}

TEST(Rplidar, GarbageBeforeTheDescriptorAndBetweenSamplesIsSkippedAndCounted) {
  Decoder d;
  d.expect(rplidar::kScanDescriptor);
  // A boot banner, a stray sync byte, another response's descriptor, then the scan's.
  std::vector<std::uint8_t> bytes = {'R', 'P', ' ', 'L', 'I', 'D', 'A', 'R', 0xA5, 0xA5, 0x5A, 0x03, 0x00, 0x00, 0x00, 0x06};
  const std::uint8_t scan[7] = {0xA5, 0x5A, 0x05, 0x00, 0x00, 0x40, 0x81};
  bytes.insert(bytes.end(), scan, scan + 7);
  auto good = sample_bytes(10.0, 2.5, true);
  bytes.insert(bytes.end(), good.begin(), good.end());
  // Three bytes of noise whose check bits fail (start == not start), then samples again.
  bytes.insert(bytes.end(), {0x00, 0xFF, 0x00});
  for (double a : {11.0, 12.0}) {
    auto more = sample_bytes(a, 3.0, false);
    bytes.insert(bytes.end(), more.begin(), more.end());
  }
  std::vector<rplidar::Sample> s;
  feed_all(d, bytes, &s);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s[0].distance_m, 2.5);
  EXPECT_NEAR(s[1].angle_deg, 11.0, 1.0 / 64);
  EXPECT_NEAR(s[2].angle_deg, 12.0, 1.0 / 64);
  EXPECT_GE(d.discarded_bytes(), 9u + 7u + 3u);
  EXPECT_GE(d.bad_samples(), 3u);
}

TEST(Rplidar, ARotationBecomesAScanCounterClockwiseFromTheFront) {
  rplidar::SweepBuilder sweep;
  sweep.configure(360, 12.0);
  // The device's angles run clockwise: a wall 2 m to its right (90 deg) is
  // at 270 deg counter-clockwise; 1 m ahead stays at 0.
  bool done = false;
  for (int rotation = 0; rotation < 2; ++rotation)
    for (int a = 0; a < 360; ++a) {
      const double r = a == 90 ? 2.0 : a == 0 ? 1.0 : a == 180 ? 0.0 : 5.0;
      done |= sweep.add({static_cast<double>(a), r, 47, a == 0});
    }
  EXPECT_TRUE(sweep.add({0.0, 1.0, 47, true})) << "the second rotation completes at the next start flag";
  (void)done;
  Scan scan;
  sweep.take(scan);
  ASSERT_EQ(scan.beams, 360);
  EXPECT_NEAR(scan.angle_increment, 2 * M_PI / 360, 1e-12);
  EXPECT_FLOAT_EQ(scan.ranges[0], 1.0f);
  EXPECT_FLOAT_EQ(scan.ranges[270], 2.0f);
  EXPECT_FLOAT_EQ(scan.ranges[90], 5.0f);
  EXPECT_FLOAT_EQ(scan.ranges[180], 0.0f) << "no measurement is a dropout, not a free beam";
}

TEST(Rplidar, ARotationCutShortIsDropped) {
  rplidar::SweepBuilder sweep;
  sweep.configure(360, 12.0);
  for (int a = 0; a < 60; ++a) (void)sweep.add({static_cast<double>(a), 3.0, 47, a == 0});
  EXPECT_FALSE(sweep.add({0.0, 3.0, 47, true})) << "60 of 360 bins is no sweep to fly on";
}

using FakeDevice = test::FakeRplidar;

// Runs the sensor at 100 Hz for `seconds` from t, the device turning at 10 Hz.
int run(RplidarSensor& sensor, FakeDevice& device, double& t, double seconds) {
  int sweeps = 0;
  for (int i = 0; i < static_cast<int>(seconds * 100); ++i, t += 0.01) {
    if (i % 10 == 0) device.turn([](double) { return 1.0; });
    sweeps += sensor.pump(t, nullptr) ? 1 : 0;
  }
  return sweeps;
}

TEST(RplidarSensor, StopsChecksHealthAndStartsTheScanThenDeliversASweepEachRotation) {
  FakeDevice device;
  RplidarSensor sensor(device, RplidarSettings{});
  double t = 0.0;
  const int sweeps = run(sensor, device, t, 2.0);
  ASSERT_GE(device.requests.size(), 4u);
  EXPECT_EQ(device.requests[0], 0x25) << "stop first: the device may still be scanning from before";
  EXPECT_EQ(device.requests[1], 0x52);
  EXPECT_EQ(device.requests[2], 0xF0) << "the A2/A3 motor";
  EXPECT_EQ(device.requests[3], 0x20);
  EXPECT_GE(sweeps, 17) << "10 Hz for 2 s, less the start-up";
  EXPECT_TRUE(sensor.scanning());
  Scan scan;
  sensor.take(scan);
  EXPECT_FLOAT_EQ(scan.ranges[123], 1.0f);
}

TEST(RplidarSensor, ADeviceThatFallsSilentIsRestartedAndResumes) {
  FakeDevice device;
  RplidarSensor sensor(device, RplidarSettings{});
  double t = 0.0;
  ASSERT_GT(run(sensor, device, t, 1.0), 5);
  device.silent = true;
  EXPECT_EQ(run(sensor, device, t, 0.9), 0);
  EXPECT_EQ(sensor.counters().restarts, 0u) << "not yet: silence_s is 1 s";
  EXPECT_EQ(run(sensor, device, t, 0.5), 0);
  EXPECT_EQ(sensor.counters().restarts, 1u);
  device.silent = false;
  EXPECT_GT(run(sensor, device, t, 1.0), 5) << "after the restart's stop, health and scan";
}

TEST(RplidarSensor, AHealthErrorResetsTheDevice) {
  FakeDevice device;
  device.health = 2;
  RplidarSensor sensor(device, RplidarSettings{});
  double t = 0.0;
  EXPECT_EQ(run(sensor, device, t, 0.3), 0);
  EXPECT_EQ(sensor.counters().health_errors, 1u);
  ASSERT_GE(device.requests.size(), 3u);
  EXPECT_EQ(device.requests[2], 0x40) << "reset after the error";
  device.health = 0;
  EXPECT_GT(run(sensor, device, t, 1.5), 5);
}

// A bus that takes whatever the node sends.
class QuietBus : public PumpedLink {
 public:
  int pump(std::int64_t) override { return 0; }
  void send_setpoint(const protocol::SetpointMsg&) override {}
  void send_status(const protocol::PlannerStatus&) override {}
  void send_heartbeat(const protocol::Heartbeat&) override {}
  LinkCounters counters() const override { return {}; }
};

// The bus side of SensorVehicleLink: a state, then a scan sent on the bus.
class FakeBus final : public QuietBus {
 public:
  bool poll(double up_to, NodeInput& input, Scan& scan) override {
    if (next >= 2 || up_to < 0.0) return false;
    input = NodeInput{};
    input.time_s = 0.0;
    if (next++ == 0) {
      input.kind = NodeInput::Kind::kState;
      input.state.position = Vec3(4.0, -2.0, 3.0);
      input.state.yaw = 0.5;
    } else {
      input.kind = NodeInput::Kind::kScan;
      scan.beams = 7;
    }
    return true;
  }
  int next = 0;
};

class OneSweep final : public SweepSource {
 public:
  bool pump(double, const protocol::VehicleState*) override { return ready; }
  void take(Scan& scan) const override {
    scan.beams = 4;
    scan.range_max = 12.0;
  }
  double sweep_duration_s() const override { return duration; }
  bool ready = false;
  double duration = 0.0;
};

double clock_at(const void* t) { return *static_cast<const double*>(t); }

TEST(SensorVehicleLink, TakesTheBusStateDropsTheBusScansAndPosesItsOwnSweepAtTheState) {
  FakeBus bus;
  OneSweep sensor;
  double now = 0.25;
  SensorVehicleLink link(bus, sensor, clock_at, &now);
  NodeInput in;
  Scan scan;
  sensor.ready = true;
  (void)link.pump(0);  // a sweep at 0.25 s, before any state
  sensor.ready = false;
  ASSERT_TRUE(link.poll(1.0, in, scan));
  EXPECT_EQ(in.kind, NodeInput::Kind::kState) << "no sweep before the first state: it would have no pose";
  ASSERT_TRUE(link.poll(1.0, in, scan)) << "then the sweep, posed at that state";
  EXPECT_EQ(in.kind, NodeInput::Kind::kScan);
  EXPECT_FALSE(link.poll(1.0, in, scan)) << "the bus's scan is dropped";
  EXPECT_EQ(link.bus_scans_dropped(), 1u);
  now = 0.5;
  sensor.ready = true;
  (void)link.pump(0);
  EXPECT_FALSE(link.poll(0.4, in, scan)) << "a sweep completed at 0.5 s is not an input up to 0.4 s";
  ASSERT_TRUE(link.poll(0.5, in, scan));
  EXPECT_EQ(in.kind, NodeInput::Kind::kScan);
  EXPECT_DOUBLE_EQ(in.time_s, 0.5);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 0.5);
  EXPECT_EQ(scan.beams, 4);
  EXPECT_EQ(scan.origin, Vec3(4.0, -2.0, 3.0));
  EXPECT_DOUBLE_EQ(scan.yaw, 0.5);
  EXPECT_EQ(link.sweeps_delivered(), 2u);
}

// A bus with two vehicle states, at 0 and 0.2 s.
class TwoStates final : public QuietBus {
 public:
  TwoStates(const Vec3& p0, double yaw0, const Vec3& p1, double yaw1) : position_{p0, p1}, yaw_{yaw0, yaw1} {}
  bool poll(double up_to, NodeInput& input, Scan&) override {
    if (next_ >= 2 || up_to < 0.2 * next_) return false;
    input = NodeInput{};
    input.kind = NodeInput::Kind::kState;
    input.time_s = 0.2 * next_;
    input.state.position = position_[next_];
    input.state.yaw = yaw_[next_];
    ++next_;
    return true;
  }

 private:
  Vec3 position_[2];
  double yaw_[2];
  int next_ = 0;
};

// Takes both states, then the sweep the sensor completes at 0.2 s.
void sweep_after_two_states(SensorVehicleLink& link, NodeInput& in, Scan& scan) {
  ASSERT_TRUE(link.poll(0.2, in, scan));
  ASSERT_TRUE(link.poll(0.2, in, scan));
  (void)link.pump(0);
  ASSERT_TRUE(link.poll(0.2, in, scan));
  ASSERT_EQ(in.kind, NodeInput::Kind::kScan);
}

TEST(SensorVehicleLink, ASweepIsPosedWhereTheVehicleWasHalfwayThroughIt) {
  // Crossing yaw +-pi between the states.
  TwoStates bus(Vec3(0.0, 0.0, 3.0), 3.0, Vec3(2.0, 0.0, 3.0), -3.0);
  OneSweep sensor;
  sensor.duration = 0.2;  // measured from 0.0 to 0.2 s
  sensor.ready = true;
  double now = 0.2;
  SensorVehicleLink link(bus, sensor, clock_at, &now);
  NodeInput in;
  Scan scan;
  sweep_after_two_states(link, in, scan);
  if (HasFatalFailure()) return;
  EXPECT_NEAR(scan.origin.x(), 1.0, 1e-12) << "at 0.1 s, between x = 0 and x = 2";
  EXPECT_NEAR(std::abs(std::remainder(scan.yaw, 2 * M_PI)), M_PI, 1e-12) << "the short way from 3 to -3 rad: through pi";
}

// One 360-beam turn of 0.2 s with a single return: 2 m straight north.
class NorthReturn final : public SweepSource {
 public:
  bool pump(double, const protocol::VehicleState*) override { return true; }
  void take(Scan& scan) const override {
    float ranges[360] = {};
    ranges[90] = 2.0f;
    fill_full_circle(scan, ranges, 360, 12.0);
  }
  double sweep_duration_s() const override { return 0.2; }
};

TEST(SensorVehicleLink, ATurningHeadsSweepIsDeskewedToItsMiddle) {
  // Flying east at 2 m/s.
  TwoStates bus(Vec3(0.0, 0.0, 3.0), 0.0, Vec3(0.4, 0.0, 3.0), 0.0);
  NorthReturn sensor;
  double now = 0.2;
  SensorVehicleLink link(bus, sensor, clock_at, &now);
  NodeInput in;
  Scan scan;
  sweep_after_two_states(link, in, scan);
  if (HasFatalFailure()) return;
  // North is 270 degrees into the clockwise turn: measured at 0.15 s, from
  // x = 0.3, so the wall point is (0.3, 2); from the middle (x = 0.2) it is
  // at atan2(2, 0.1) = 87.1 degrees, 2.0025 m.
  EXPECT_NEAR(scan.origin.x(), 0.2, 1e-12);
  EXPECT_FLOAT_EQ(scan.ranges[90], 0.0f);
  EXPECT_NEAR(scan.ranges[87], std::hypot(0.1, 2.0), 1e-5);
}

}  // namespace
}  // namespace dqp::hal

namespace dqp::hal {
namespace {

// A ROS map in a fresh folder: 10 x 4 pixels of 0.5 m from (-1, -1), the
// pixel column 6 (x in [2, 2.5) m) occupied.
std::string write_ros_map(const char* name, int width = 10, bool negate = false) {
  const std::string dir = ::testing::TempDir() + name;
  std::system(("mkdir -p " + dir).c_str());
  std::FILE* f = std::fopen((dir + "/w.pgm").c_str(), "wb");
  std::fprintf(f, "P5\n# a comment\n%d 4\n255\n", width);
  for (int r = 0; r < 4; ++r)
    for (int x = 0; x < width; ++x) std::fputc((x == 6) != negate ? 0 : 254, f);
  std::fclose(f);
  f = std::fopen((dir + "/w.yaml").c_str(), "w");
  std::fprintf(f, "image: w.pgm\nresolution: 0.5\norigin: [-1.0, -1.0, 0.0]\nnegate: %d\noccupied_thresh: 0.65\n", negate ? 1 : 0);
  std::fclose(f);
  return dir + "/w.yaml";
}

TEST(WorldLidar, ARosMapIsReadAndItsWallCastFromTheVehicle) {
  std::uint8_t bits[8];
  RasterWorld world(bits, sizeof bits);
  char why[300];
  ASSERT_TRUE(world.load_ros_map(write_ros_map("ros-map").c_str(), why, sizeof why)) << why;
  EXPECT_EQ(world.width(), 10);
  EXPECT_TRUE(world.occupied(6, 0));
  EXPECT_FALSE(world.occupied(5, 3));
  // From (0, 0) east: the wall's face at x = -1 + 6 * 0.5 = 2 m.
  EXPECT_NEAR(world.cast(0.0, 0.0, 0.0, 10.0), 2.0, 0.5 * 0.25 + 1e-9);
  EXPECT_DOUBLE_EQ(world.cast(0.0, 0.0, M_PI, 10.0), 10.0) << "west: off the map, nothing";
  WorldLidar lidar(world, 4, 10.0, 10.0);
  protocol::VehicleState s;
  s.position = Vec3(0.0, 0.0, 1.0);
  s.yaw = M_PI / 2;  // facing north: the wall is to the right, beam 3 of 4
  EXPECT_FALSE(lidar.pump(0.0, nullptr)) << "no pose, no sweep";
  ASSERT_TRUE(lidar.pump(0.0, &s));
  EXPECT_FALSE(lidar.pump(0.05, &s)) << "10 Hz";
  Scan scan;
  lidar.take(scan);
  ASSERT_EQ(scan.beams, 4);
  EXPECT_NEAR(scan.ranges[3], 2.0, 0.13);
  EXPECT_FLOAT_EQ(scan.ranges[0], 10.0f);
}

TEST(WorldLidar, AMapLargerThanTheMemoryGivenOrNotAMapIsRefusedWithTheReason) {
  std::uint8_t bits[8];  // 64 pixels
  RasterWorld world(bits, sizeof bits);
  char why[300];
  EXPECT_FALSE(world.load_ros_map(write_ros_map("ros-map-big", 20).c_str(), why, sizeof why));
  EXPECT_NE(std::strstr(why, "max_world_pixels"), nullptr) << why;
  EXPECT_FALSE(world.load_ros_map("/nonexistent/w.yaml", why, sizeof why));
  const std::string yaml = write_ros_map("ros-map-bad");
  std::FILE* f = std::fopen(yaml.c_str(), "w");
  std::fputs("resolution: 0.5\n", f);
  std::fclose(f);
  EXPECT_FALSE(world.load_ros_map(yaml.c_str(), why, sizeof why));
  EXPECT_NE(std::strstr(why, "not a ROS map"), nullptr) << why;
  // Values that would make a ray's steps or pixel indices undefined or endless.
  for (const char* header : {"resolution: 0.5\norigin: [nan, 0, 0]\n", "resolution: 0.5\norigin: [1e300, 0, 0]\n",
                             "resolution: 1e-9\norigin: [0, 0, 0]\n", "resolution: nan\norigin: [0, 0, 0]\n",
                             "resolution: 0.5\norigin: [0, 0, 0]\noccupied_thresh: nan\n"}) {
    f = std::fopen(yaml.c_str(), "w");
    std::fprintf(f, "image: w.pgm\n%s", header);
    std::fclose(f);
    EXPECT_FALSE(world.load_ros_map(yaml.c_str(), why, sizeof why)) << header;
  }
  ASSERT_TRUE(world.load_ros_map(write_ros_map("ros-map-negate", 10, true).c_str(), why, sizeof why)) << why;
  // The wall written white with negate: 1 (white is occupied) is the same world.
  EXPECT_TRUE(world.occupied(6, 0));
  EXPECT_FALSE(world.occupied(5, 0));
}

}  // namespace
}  // namespace dqp::hal
