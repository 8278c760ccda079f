#pragma once
// The hostile-input contract as test helpers (docs/hostile-input.md): a run
// under a memory and time bound, and what must hold of it whatever its input.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include <dqp/host/candump.hpp>
#include <dqp/protocol/messages.hpp>
#include "support.hpp"

namespace dqp::sim {

inline const std::string kSim = DQP_SIM_BINARY;
inline const std::string kReplay = DQP_REPLAY_BINARY;
inline const std::string kCan = DQP_CAN_BINARY;
// The node options of the logs below.
inline const std::string kArea = " --area 0,0,30,30 --planner astar --resolution 0.5";

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
// The contract's 10 s holds for the release build; the sanitized build (-O0,
// ASan) is some 20x slower, and there only the ending is checked.
constexpr double kTimeLimitS = kSanitized ? 300.0 : 10.0;

struct Outcome {
  test::RunResult r;
  double seconds = 0.0;
};

// Runs under a memory bound: 1 GB of address space in release builds (the
// largest map a file may describe needs some 100 MB); ASan, which reserves
// terabytes of shadow, instead reports any single allocation over 512 MB.
inline Outcome run_bounded(const std::string& args, const std::string& program = kSim) {
  const std::string bound = kSanitized ? "env ASAN_OPTIONS=max_allocation_size_mb=512:allocator_may_return_null=0 "
                                       : "prlimit --as=1000000000 ";
  const auto t0 = std::chrono::steady_clock::now();
  Outcome o;
  o.r = test::run(bound + "timeout " + std::to_string(static_cast<int>(kTimeLimitS) + 5) + " " + program + " " + args);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

// What must hold of every run, whatever its input.
inline void expect_contract(const Outcome& o, const std::string& args) {
  EXPECT_TRUE(o.r.exit_code == 0 || o.r.exit_code == 1 || o.r.exit_code == 2) << args << "\nexit " << o.r.exit_code << "\n" << o.r.err;
  EXPECT_LT(o.seconds, kTimeLimitS) << args;
  for (const char* report : {"runtime error", "AddressSanitizer", "LeakSanitizer", "internal error", "terminate called"})
    EXPECT_EQ(o.r.err.find(report), std::string::npos) << args << "\n" << o.r.err;
  for (const char c : o.r.err)  // no raw control bytes from a hostile file on the terminal
    EXPECT_TRUE(c == '\n' || c == '\r' || static_cast<unsigned char>(c) >= 0x20) << args << ": a control byte in " << o.r.err;
}

// A bad input: exit 2, one line naming the reason.
inline void expect_refused(const std::string& args, const std::string& needle, const std::string& program = kSim) {
  const Outcome o = run_bounded(args, program);
  expect_contract(o, args);
  EXPECT_EQ(o.r.exit_code, 2) << args << "\n" << o.r.err;
  EXPECT_EQ(test::count_lines(o.r.err), 1) << args << "\n" << o.r.err;
  EXPECT_NE(o.r.err.find(needle), std::string::npos) << args << "\n" << o.r.err;
}

// A flight's whole log (whole.log in `dir`), made without a bus: the vehicle's states (a node
// that holds where it is) and the node's own answer to them (a replay's
// --replay-out). Its replay is identical; each test below breaks one thing.
inline std::string whole_flight_log(const std::filesystem::path& dir) {
  std::string vehicle;
  char line[160];
  for (int i = 0; i < 100; ++i) {
    CanFrame f;
    EXPECT_EQ(protocol::encode(protocol::VehicleState{0.02 * i, Vec3(3, 4, 1), Vec3::Zero(), 0.5}, f), Status::kOk);
    f.timestamp_us = 1'700'000'000'000'000 + 20'000 * i + 137;
    EXPECT_GT(host::format_candump_line(f, "vcan0", line, sizeof line), 0u);
    vehicle += std::string(line) + "\n";
  }
  test::write_file(dir / "vehicle.log", vehicle);
  const auto made = test::run(kReplay + " --replay " + (dir / "vehicle.log").string() + kArea + " --replay-out " +
                              (dir / "node.log").string() + " --quiet");
  EXPECT_EQ(made.exit_code, 1) << made.err;  // nothing recorded: nothing compared
  const std::string both = vehicle + test::read_file(dir / "node.log");
  test::write_file(dir / "whole.log", both);
  return both;
}

}  // namespace dqp::sim
