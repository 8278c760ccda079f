// libFuzzer target: dqp-replay's reader and comparison (sim_host/tools/src/
// replay.cpp) on bus logs made from the input: vehicle states, the node's
// heartbeats and setpoints (valid frames, so the time lines and the
// comparison are what is tested), raw frames, and now and then a raw 64-bit
// timestamp. Invariants: only InputError escapes (a refusal), the result is
// 0 or 1, and 0 means every recorded setpoint was replayed and equal.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include <dqp/host/candump.hpp>
#include <dqp/protocol/messages.hpp>
#include "fuzz_input.hpp"
#include <dqp/host/input_error.hpp>
#include <dqp/config/node_setup.hpp>
#include <dqp/tools/replay.hpp>

namespace {

using namespace dqp;

std::string log_from(fuzz::Input& in) {
  std::string log;
  std::int64_t t_us = 1'700'000'000'000'000;
  char line[192];
  for (int k = 0; k < 300 && !in.empty(); ++k) {
    t_us += static_cast<std::int64_t>(in.raw<std::uint16_t>()) * 1000;  // up to 65 s between frames
    CanFrame f;
    bool ok = false;
    switch (in.byte() % 5) {
      case 0: ok = protocol::encode(protocol::VehicleState{(t_us % 100'000'000) * 1e-6, Vec3(in.number(-5, 35), in.number(-5, 35), 1),
                                                        Vec3::Zero(), 0.0}, f) == Status::kOk; break;
      case 1: ok = protocol::encode(protocol::Heartbeat{in.number(0, 100), in.raw<std::uint16_t>(), protocol::NodeMode::kIdle,
                                                        1'700'000'000u + in.byte() % 3}, f) == Status::kOk; break;
      case 2: {
        protocol::SetpointMsg sp;
        sp.time_s = in.number(0, 100);
        sp.position = Vec3(in.number(0, 30), in.number(0, 30), 1);
        sp.plans_taken = in.byte();
        ok = protocol::encode(sp, f) == Status::kOk;
        break;
      }
      case 3:
        f.id = in.pick({protocol::kSetpointId, protocol::kHeartbeatId, protocol::kPlannerStatusId, protocol::kVehicleStateId,
                        protocol::kMissionCommandId, 0x7FFu});
        f.len = in.byte() % (CanFrame::kMaxData + 1);
        for (std::size_t i = 0; i < f.len; ++i) f.data[i] = in.byte();
        f.flags = 1;
        ok = true;
        break;
      default:
        t_us = in.raw<std::int64_t>() & 0x3FFFFFFFFFFFFFFF;  // a time line that jumps (room left to add to)
        continue;
    }
    if (!ok) continue;
    f.timestamp_us = t_us;
    if (host::format_candump_line(f, "vcan0", line, sizeof line) > 0) log += std::string(line) + "\n";
  }
  return log;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto storage = std::make_unique<NodeStorage>();
  static auto planners = std::make_unique<PlannerSet>();
  static const std::string dir = "/tmp/fuzz_replay." + std::to_string(::getpid());
  static const bool made = [] {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    return std::filesystem::is_directory(dir, ec);
  }();
  if (!made) fuzz::broken("fuzz_replay", "no scratch folder");
  fuzz::Input in(data, size);
  const std::string log = log_from(in);
  const std::string log_path = dir + "/bus.log", report = dir + "/replay.json";
  std::ofstream(log_path, std::ios::trunc) << log;
  std::remove(report.c_str());
  node::NodeSetupOptions setup;
  setup.area = "0,0,30,30";
  setup.planner.planner = "astar";
  NodeParams params;
  Planner* planner = nullptr;
  char why[256];
  if (!node::prepare(setup, *storage, *planners, planner, params, why, sizeof why)) fuzz::broken("fuzz_replay", why);
  tools::ReplayOptions o;
  o.log = log_path;
  o.report = report;
  o.quiet = true;
  int result = -1;
  try {
    result = tools::replay(o, "fuzz", *storage, *planner, planners->refiner, params);
  } catch (const host::InputError&) {
    return 0;  // refused with a reason: the contract
  }
  if (result != 0 && result != 1) fuzz::broken("fuzz_replay", "a result other than 0 or 1");
  std::ifstream r(report);
  const auto j = nlohmann::json::parse(r, nullptr, false);
  if (j.is_discarded()) fuzz::broken("fuzz_replay", "a report that is not JSON");
  const auto& s = j["setpoints"];
  if (result == 0 && (s["recorded"].get<long>() == 0 || s["identical"] != s["recorded"]))
    fuzz::broken("fuzz_replay", "exit 0 without every recorded setpoint replayed and equal");
  return 0;
}
