// The SocketCAN backend on real vcan interfaces (run as root where vcan
// exists: the host-in-the-loop VM): its one-line errors, CAN FD and classic
// traffic, timeouts, and error frames taken into the bus state.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>

#include <dqp/hal/socketcan_port.hpp>

namespace dqp::hal {

namespace {

void sh(const std::string& cmd) { ASSERT_EQ(std::system((cmd + " 2>/dev/null").c_str()), 0) << cmd; }
void make_vcan(const std::string& name, int mtu, bool up) {
  std::system(("ip link del " + name + " 2>/dev/null").c_str());
  sh("ip link add dev " + name + " type vcan");
  sh("ip link set " + name + " mtu " + std::to_string(mtu));
  if (up) sh("ip link set up " + name);
}

TEST(SocketCan, AMissingInterfaceIsNamedWithTheFix) {
  SocketCanPort port;
  char why[256] = "";
  EXPECT_FALSE(port.open("dqpnone0", why, sizeof why));
  EXPECT_NE(std::string(why).find("no CAN interface 'dqpnone0'"), std::string::npos) << why;
  EXPECT_NE(std::string(why).find("ip link add dev dqpnone0 type vcan"), std::string::npos) << why;
}

TEST(SocketCan, AnInterfaceThatIsDownIsRefused) {
  make_vcan("dqpdown0", 72, false);
  SocketCanPort port;
  char why[256] = "";
  EXPECT_FALSE(port.open("dqpdown0", why, sizeof why));
  EXPECT_NE(std::string(why).find("is down"), std::string::npos) << why;
}

TEST(SocketCan, AClassicInterfaceIsRefusedWithItsMtu) {
  make_vcan("dqpclassic0", 16, true);
  SocketCanPort port;
  char why[256] = "";
  EXPECT_FALSE(port.open("dqpclassic0", why, sizeof why));
  EXPECT_NE(std::string(why).find("not CAN FD (mtu 16, needs 72)"), std::string::npos) << why;
}

TEST(SocketCan, FdAndClassicFramesCrossTheBusIntact) {
  make_vcan("dqpfd0", 72, true);
  SocketCanPort a, b;
  char why[256] = "";
  ASSERT_TRUE(a.open("dqpfd0", why, sizeof why)) << why;
  ASSERT_TRUE(b.open("dqpfd0", why, sizeof why)) << why;
  CanFrame fd;
  fd.id = 0x301;
  fd.flags = CanFrame::kFd | CanFrame::kBitRateSwitch;
  fd.len = 64;
  for (int i = 0; i < 64; ++i) fd.data[i] = static_cast<std::uint8_t>(i * 7 + 1);
  CanFrame classic;
  classic.id = 0x1ABCDE;
  classic.flags = CanFrame::kExtended;
  classic.len = 8;
  std::memcpy(classic.data, "dqp-can!", 8);
  ASSERT_EQ(a.send(fd), CanResult::kOk);
  ASSERT_EQ(a.send(classic), CanResult::kOk);
  CanFrame got;
  ASSERT_EQ(b.receive(got, 1'000'000'000), CanResult::kOk);
  EXPECT_EQ(got.id, fd.id);
  EXPECT_EQ(got.len, 64);
  EXPECT_TRUE(got.fd());
  EXPECT_TRUE(got.flags & CanFrame::kBitRateSwitch);
  EXPECT_EQ(std::memcmp(got.data, fd.data, 64), 0);
  ASSERT_EQ(b.receive(got, 1'000'000'000), CanResult::kOk);
  EXPECT_EQ(got.id, classic.id);
  EXPECT_TRUE(got.flags & CanFrame::kExtended);
  EXPECT_FALSE(got.fd());
  EXPECT_EQ(std::memcmp(got.data, "dqp-can!", 8), 0);
  EXPECT_EQ(a.stats().tx_frames, 2u);
  EXPECT_EQ(b.stats().rx_frames, 2u);
  // Nothing more: a bounded wait, then kTimeout.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(b.receive(got, 50'000'000), CanResult::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(45));
  EXPECT_EQ(b.receive(got, 0), CanResult::kTimeout);
}

TEST(SocketCan, ErrorFramesSetTheBusStateAndBusOffStopsSending) {
  make_vcan("dqperr0", 72, true);
  SocketCanPort port;
  char why[256] = "";
  ASSERT_TRUE(port.open("dqperr0", why, sizeof why)) << why;
  // What a controller would report, injected on the virtual bus by a raw socket.
  const int raw = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(raw, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex("dqperr0"));
  ASSERT_EQ(::bind(raw, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  can_frame passive{};
  passive.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  passive.len = CAN_ERR_DLC;
  passive.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  ASSERT_EQ(::write(raw, &passive, sizeof passive), static_cast<ssize_t>(sizeof passive));
  CanFrame got;
  EXPECT_EQ(port.receive(got, 200'000'000), CanResult::kTimeout);  // taken, not returned as data
  EXPECT_EQ(port.state(), BusState::kPassive);
  can_frame off{};
  off.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  off.len = CAN_ERR_DLC;
  ASSERT_EQ(::write(raw, &off, sizeof off), static_cast<ssize_t>(sizeof off));
  EXPECT_EQ(port.receive(got, 200'000'000), CanResult::kTimeout);
  EXPECT_EQ(port.state(), BusState::kBusOff);
  EXPECT_EQ(port.stats().bus_off, 1u);
  EXPECT_EQ(port.stats().error_frames, 2u);
  CanFrame f;
  f.id = 0x100;
  f.len = 8;
  EXPECT_EQ(port.send(f), CanResult::kBusOff);
  can_frame restarted{};
  restarted.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  restarted.len = CAN_ERR_DLC;
  ASSERT_EQ(::write(raw, &restarted, sizeof restarted), static_cast<ssize_t>(sizeof restarted));
  EXPECT_EQ(port.receive(got, 200'000'000), CanResult::kTimeout);
  EXPECT_EQ(port.state(), BusState::kActive);
  EXPECT_EQ(port.send(f), CanResult::kOk);
  ::close(raw);
}

TEST(SocketCan, AnInterfaceThatGoesDownMidRunIsReported) {
  make_vcan("dqpgone0", 72, true);
  SocketCanPort port;
  char why[256] = "";
  ASSERT_TRUE(port.open("dqpgone0", why, sizeof why)) << why;
  sh("ip link set down dqpgone0");
  CanFrame f;
  f.id = 0x100;
  f.len = 8;
  EXPECT_EQ(port.send(f), CanResult::kDown);
}

}  // namespace

}  // namespace dqp::hal
