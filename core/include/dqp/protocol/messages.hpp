#pragma once
// The dqp CAN FD protocol, defined once. Each message is one list in
// messages.cpp: its signals' place, scaling, range and unit, each bound to the
// field of its typed message below; the list makes both the table (kMessages:
// identifier, length, period, sender, signals) and the typed encode/decode.
// The codec packs and unpacks frames from the table; `dqp-can dbc` and `dqp-can table` print docs/dqp.dbc and
// the table of docs/can-protocol.md from them, and a test holds both files to
// that output, so code, DBC and documentation cannot drift apart.
//
// Signals are little-endian ("Intel" in DBC terms), byte aligned, integers of
// 1, 2, 4 or 6 bytes with physical = raw * scale + offset. Encoding rejects a
// value outside the signal's range (or NaN) with kInvalidArgument instead of
// clamping it: a setpoint that does not fit is a bug, not a smaller setpoint.
// Decoding rejects a frame with a wrong length, a failed end-to-end check (every
// message carries a CRC-32C over identifier and payload, so a frame damaged
// above the CAN controller, by a gateway or in memory, is caught), or an enum
// value out of range. The authentication fields (freshness and MAC) are
// values like any other here: the codec packs what it is given (the typed
// encoders give 0) and unpacks what is there; protocol/authentication.hpp
// writes and checks them.
// Pure functions: no state, no allocation; cost linear in the signal count.
#include <cstddef>
#include <cstdint>

#include <dqp/geometry.hpp>
#include <dqp/protocol/can_frame.hpp>
#include <dqp/status.hpp>

namespace dqp::protocol {

// What a signal is for: a value of the message, or one of the fields that
// guard it.
enum class SignalRole : std::uint8_t {
  kValue,
  // The frame's end-to-end check, its last 4 bytes: CRC-32C over the
  // identifier (4 bytes, little endian) and every byte before it. pack()
  // writes it whatever value it is given; unpack() rejects a frame whose
  // check does not match.
  kChecksum,
  kFreshness,  // the sender's freshness value (authentication.hpp)
  kMac,        // the truncated MAC (authentication.hpp), as two 32-bit halves
};

struct SignalDef {
  const char* name;
  std::uint8_t start_byte;
  std::uint8_t bytes;      // 1, 2, 4 or 6
  bool is_signed;
  double scale;
  double offset;
  double min;              // physical range
  double max;
  const char* unit;
  const char* comment;
  // Value names for an enumeration ("0=idle 1=flying ..."), nullptr otherwise.
  const char* values = nullptr;
  std::uint8_t repeat = 1;  // an array: name00, name01, ... at consecutive places
  SignalRole role = SignalRole::kValue;
};

struct MessageDef {
  const char* name;
  std::uint32_t id;        // 11-bit standard identifier
  std::uint8_t length;     // bytes (a CAN FD length)
  int period_ms;           // 0: sent on events
  const char* sender;
  const char* receiver;
  const SignalDef* signals;
  std::size_t signal_count;
  const char* comment;
  // Values after expanding arrays: what the generic codec reads and writes.
  std::size_t value_count() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < signal_count; ++i) n += signals[i].repeat;
    return n;
  }
  // The signal of that role, or nullptr (a message has at most one of each).
  const SignalDef* signal_of(SignalRole role) const {
    for (std::size_t i = 0; i < signal_count; ++i)
      if (signals[i].role == role) return &signals[i];
    return nullptr;
  }
  bool authenticated() const { return signal_of(SignalRole::kMac) != nullptr; }
};

// Identifiers: lower wins arbitration, so the node's setpoints and heartbeat
// come first, the bulky scans last.
inline constexpr std::uint32_t kSetpointId = 0x100;
inline constexpr std::uint32_t kHeartbeatId = 0x110;
inline constexpr std::uint32_t kPlannerStatusId = 0x120;
inline constexpr std::uint32_t kVehicleStateId = 0x200;
inline constexpr std::uint32_t kMissionCommandId = 0x210;
inline constexpr std::uint32_t kScanMetaId = 0x300;
inline constexpr std::uint32_t kScanDataId = 0x301;

// Beams carried by one SCAN_DATA frame (64 bytes: a 4-byte header, the
// ranges, its MAC and its check), and the most segments a scan may have.
inline constexpr int kBeamsPerSegment = 24;
inline constexpr int kMaxScanSegments = 255;
// The most waypoints one mission command list may carry.
inline constexpr int kMaxWaypoints = 32;

// The messages of the protocol: kMessageCount of them (a constant, so that
// per-message state fits fixed arrays).
inline constexpr std::size_t kMessageCount = 7;
extern const MessageDef kMessages[kMessageCount];
// The definition of `id`, or nullptr for an identifier the protocol does not use.
const MessageDef* find_message(std::uint32_t id);
// The most values any message has after expanding arrays.
inline constexpr std::size_t kMaxValues = 40;

// Generic codec over a definition: values in signal order (arrays expanded).
[[nodiscard]] Status pack(const MessageDef& def, const double* values, CanFrame& frame);
[[nodiscard]] Status unpack(const MessageDef& def, const CanFrame& frame, double* values);
// Writes the end-to-end check over the frame as it is (after its
// authentication fields were written); nothing for a message without one.
void write_check(const MessageDef& def, CanFrame& frame);

// Time one frame holds the bus: the arbitration and end fields at the nominal
// bit rate, the data phase (DLC, data, stuff count, CRC) at the data rate when
// the frame switches bit rate. Stuff bits are not counted (they add up to
// about 20 % in the worst case); CAN FD's fixed stuff bits are.
double frame_time_s(const CanFrame& frame, double nominal_bps, double data_bps);

// --- Typed messages -------------------------------------------------------

// Vehicle -> node: the vehicle's state estimate (world frame).
struct VehicleState {
  double time_s = 0.0;  // vehicle clock
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
};

// Node -> vehicle: where to be, how fast, facing where; time = node clock.
struct SetpointMsg {
  double time_s = 0.0;
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
  // Plans whose result the node had taken when it computed this setpoint
  // (wraps at 256): where a plan took effect, for log replay.
  std::uint8_t plans_taken = 0;
};

enum class CommandAction : std::uint8_t { kGoto = 0, kStart = 1, kHold = 2, kLand = 3 };

// Ground/vehicle -> node. kGoto carries one waypoint of a list (index of
// count, all with the same seq): a single goal is a list of one. A complete
// list replaces the mission's goals at once, mid-flight too. kStart begins
// (or resumes) the mission, kHold stops where the vehicle is, kLand descends.
struct MissionCommand {
  std::uint8_t seq = 0;
  CommandAction action = CommandAction::kGoto;
  std::uint8_t index = 0;
  std::uint8_t count = 1;
  Vec3 point = Vec3::Zero();
};

enum class NodeMode : std::uint8_t {
  kIdle = 0,      // no mission yet: holding where the vehicle is
  kFlying = 1,
  kHolding = 2,   // commanded hold
  kFailsafe = 3,  // inputs lost: holding until they return
  kLanding = 4,
  kReached = 5,   // last waypoint reached
  kFailed = 6,    // no path: holding, see the fault flags
};
const char* to_string(NodeMode m);

// Fault flags of the status message.
inline constexpr std::uint8_t kFaultStateTimeout = 1;   // no vehicle state for the input timeout
inline constexpr std::uint8_t kFaultScanTimeout = 2;    // no complete scan for the input timeout
inline constexpr std::uint8_t kFaultPlanFailed = 4;     // the last plan found no path
inline constexpr std::uint8_t kFaultDeadline = 8;       // the last plan was cut by its deadline
inline constexpr std::uint8_t kFaultBus = 16;           // the CAN port reports errors or bus-off
inline constexpr std::uint8_t kFaultAuthentication = 32;  // frames refused by authentication in the last second

struct PlannerStatus {
  NodeMode mode = NodeMode::kIdle;
  std::uint8_t faults = 0;
  std::uint16_t plans = 0;             // plans started (wraps)
  double last_plan_ms = 0.0;
  std::uint16_t last_episodes = 0;
  std::uint16_t deadline_overruns = 0;
  std::uint8_t waypoint = 0;           // index of the waypoint flown to
  std::uint8_t command_seq = 0;        // seq of the last command taken
  std::uint32_t rejected_frames = 0;   // malformed or unknown frames
  std::uint32_t dropped_scans = 0;     // scans with a lost, duplicated or corrupt segment
  std::uint16_t scans = 0;             // complete scans taken (wraps)
  std::uint32_t lost_frames = 0;       // frames the node's receive queues overflowed on
  std::uint32_t unauthentic_frames = 0;  // refused: MAC missing or wrong (forged)
  std::uint32_t stale_frames = 0;        // refused: authentic but not fresh (replayed)
  std::uint16_t reflex_brakes = 0;       // times the reflex began to brake (wraps)
};

// The node's clock is seconds since `clock_origin_s`, a whole second of UTC
// (CLOCK_REALTIME) taken at its start: the frames' receive times convert to it,
// so a bus log replays on the node's own time line.
struct Heartbeat {
  double time_s = 0.0;                 // node clock
  std::uint16_t counter = 0;
  NodeMode mode = NodeMode::kIdle;
  std::uint32_t clock_origin_s = 0;    // UTC seconds (since 1970) of node time 0
};

// First frame of a scan transfer: everything but the ranges.
struct ScanMeta {
  std::uint16_t seq = 0;
  std::uint8_t segments = 0;
  std::uint16_t beams = 0;
  double range_max = 0.0;
  double stamp_s = 0.0;
  Vec3 origin = Vec3::Zero();
  double yaw = 0.0;
  double angle_min = 0.0;
  double angle_increment = 0.0;
};

// One segment of ranges: beams [index * 24, index * 24 + 24) of scan `seq`,
// in metres; 0 = no return.
struct ScanData {
  std::uint16_t seq = 0;
  std::uint8_t index = 0;
  std::uint8_t count = 0;
  double ranges[kBeamsPerSegment]{};
};

[[nodiscard]] Status encode(const VehicleState& m, CanFrame& f);
[[nodiscard]] Status encode(const SetpointMsg& m, CanFrame& f);
[[nodiscard]] Status encode(const MissionCommand& m, CanFrame& f);
[[nodiscard]] Status encode(const PlannerStatus& m, CanFrame& f);
[[nodiscard]] Status encode(const Heartbeat& m, CanFrame& f);
[[nodiscard]] Status encode(const ScanMeta& m, CanFrame& f);
[[nodiscard]] Status encode(const ScanData& m, CanFrame& f);
// kInvalidArgument when the frame is not that message (id, length) or holds
// a value the message does not allow.
[[nodiscard]] Status decode(const CanFrame& f, VehicleState& m);
[[nodiscard]] Status decode(const CanFrame& f, SetpointMsg& m);
[[nodiscard]] Status decode(const CanFrame& f, MissionCommand& m);
[[nodiscard]] Status decode(const CanFrame& f, PlannerStatus& m);
[[nodiscard]] Status decode(const CanFrame& f, Heartbeat& m);
[[nodiscard]] Status decode(const CanFrame& f, ScanMeta& m);
[[nodiscard]] Status decode(const CanFrame& f, ScanData& m);

}  // namespace dqp::protocol
