#include <dqp/protocol/messages.hpp>

#include <cmath>
#include <cstring>
#include <type_traits>

#include <dqp/protocol/crc32.hpp>

namespace dqp::protocol {

namespace {

// A byte-aligned integer signal whose physical range is the whole raw range.
constexpr SignalDef sig(const char* name, std::uint8_t byte, std::uint8_t bytes, bool is_signed, double scale,
                        const char* unit, const char* comment) {
  double span = 1.0;
  for (int b = 0; b < bytes; ++b) span *= 256.0;
  const double lo = is_signed ? -span / 2 : 0.0;
  const double hi = is_signed ? span / 2 - 1 : span - 1;
  return {name, byte, bytes, is_signed, scale, 0.0, lo * scale, hi * scale, unit, comment};
}
constexpr SignalDef narrowed(SignalDef s, double lo, double hi) {
  s.min = lo;
  s.max = hi;
  return s;
}
constexpr SignalDef enumeration(SignalDef s, double hi, const char* values) {
  s.max = hi;
  s.values = values;
  return s;
}
constexpr SignalDef array(SignalDef s, std::uint8_t repeat) {
  s.repeat = repeat;
  return s;
}
constexpr SignalDef with_role(SignalDef s, SignalRole role) {
  s.role = role;
  return s;
}
// The end-to-end check in a frame's last four bytes.
constexpr SignalDef checksum(std::uint8_t byte) {
  return with_role(sig("crc", byte, 4, false, 1, "", "CRC-32C over the identifier (4 bytes, little endian) and the bytes before"),
                   SignalRole::kChecksum);
}
// The authentication fields (protocol/authentication.hpp).
constexpr SignalDef freshness(std::uint8_t byte) {
  return with_role(sig("freshness", byte, 6, false, 1, "",
                       "sender's UTC in 10 us since 2015-01-01, increasing per message: refuses replays"),
                   SignalRole::kFreshness);
}
constexpr SignalDef mac(std::uint8_t byte, const char* over) {
  return with_role(array(sig("mac", byte, 4, false, 1, "", over), 2), SignalRole::kMac);
}
constexpr const char* kMacOver =
    "HMAC-SHA-256 of the direction's key over the identifier and the bytes before, first 8 bytes (mac00: 0-3)";
constexpr const char* kScanDataMacOver =
    "HMAC-SHA-256 of the direction's key over the identifier, the bytes before and its SCAN_META's freshness, first 8 bytes";

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kModeValues = "0 idle 1 flying 2 holding 3 failsafe 4 landing 5 reached 6 failed";

// Each message is one list: X(signal, field of its typed message, factor),
// in signal order, the end-to-end check after them. The list makes both the
// signal table (DBC, documentation, generic codec) and the typed encode and
// decode below; `factor` converts the field to the signal's unit (1 but for
// the status's plan time, kept in ms and sent in s).

// Vehicle state and setpoint share one layout.
#define DQP_STATE_LIST(X, what)                                                                         \
  X(sig("time", 0, 4, false, 0.001, "s", what " time"), time_s, 1)                                       \
  X(sig("pos_x", 4, 4, true, 0.001, "m", "position, east"), position[0], 1)                              \
  X(sig("pos_y", 8, 4, true, 0.001, "m", "position, north"), position[1], 1)                             \
  X(sig("pos_z", 12, 4, true, 0.001, "m", "position, up"), position[2], 1)                               \
  X(sig("vel_x", 16, 2, true, 0.001, "m/s", "velocity, east"), velocity[0], 1)                           \
  X(sig("vel_y", 18, 2, true, 0.001, "m/s", "velocity, north"), velocity[1], 1)                          \
  X(sig("vel_z", 20, 2, true, 0.001, "m/s", "velocity, up"), velocity[2], 1)                             \
  X(narrowed(sig("yaw", 22, 2, true, 0.0001, "rad", "heading, counter-clockwise from east"), -kPi, kPi), yaw, 1)

#define DQP_VEHICLE_STATE_LIST(X) DQP_STATE_LIST(X, "vehicle clock")
#define DQP_SETPOINT_LIST(X)      \
  DQP_STATE_LIST(X, "node clock") \
  X(sig("plans_taken", 24, 1, false, 1, "", "plans whose result the node had taken (wraps): where each took effect, for replay"), plans_taken, 1)

#define DQP_MISSION_COMMAND_LIST(X)                                                                                      \
  X(sig("seq", 0, 1, false, 1, "", "command sequence number; the waypoints of one list share it"), seq, 1)                \
  X(enumeration(sig("action", 1, 1, false, 1, "", "what to do"), 3, "0 goto 1 start 2 hold 3 land"), action, 1)           \
  X(narrowed(sig("wp_index", 2, 1, false, 1, "", "goto: index of this waypoint in the list"), 0, kMaxWaypoints - 1), index, 1) \
  X(narrowed(sig("wp_count", 3, 1, false, 1, "", "goto: waypoints in the list"), 0, kMaxWaypoints), count, 1)            \
  X(sig("x", 4, 4, true, 0.001, "m", "goto: waypoint, east"), point[0], 1)                                                \
  X(sig("y", 8, 4, true, 0.001, "m", "goto: waypoint, north"), point[1], 1)                                               \
  X(sig("z", 12, 4, true, 0.001, "m", "goto: waypoint, up"), point[2], 1)

#define DQP_PLANNER_STATUS_LIST(X)                                                                                        \
  X(enumeration(sig("mode", 0, 1, false, 1, "", "node mode; in every mode the flight controller flies SETPOINT (docs/can-protocol.md, what the flight controller does)"), 6, kModeValues), mode, 1)                                    \
  X(sig("faults", 1, 1, false, 1, "", "bit 0 state timeout, 1 scan timeout, 2 plan failed, 3 deadline cut, 4 bus error, 5 frames refused by authentication in the last second; the node has reacted (its setpoints hold): the flight controller reports them"), faults, 1) \
  X(sig("plans", 2, 2, false, 1, "", "plans started (wraps)"), plans, 1)                                                   \
  X(sig("last_plan_time", 4, 2, false, 0.0001, "s", "duration of the last plan"), last_plan_ms, 1e-3)                      \
  X(sig("last_episodes", 6, 2, false, 1, "", "Q-learning episodes of the last plan"), last_episodes, 1)                    \
  X(sig("deadline_overruns", 8, 2, false, 1, "", "plans cut by their deadline"), deadline_overruns, 1)                     \
  X(sig("waypoint", 10, 1, false, 1, "", "index of the waypoint being flown to"), waypoint, 1)                             \
  X(sig("command_seq", 11, 1, false, 1, "", "seq of the last mission command taken"), command_seq, 1)                      \
  X(sig("rejected_frames", 12, 4, false, 1, "", "frames rejected: unknown id, wrong length, bad value"), rejected_frames, 1) \
  X(sig("dropped_scans", 16, 4, false, 1, "", "scans lost whole: their SCAN_META lost or corrupt"), dropped_scans, 1)      \
  X(sig("scans", 20, 2, false, 1, "", "complete scans taken (wraps)"), scans, 1)                                           \
  X(sig("lost_frames", 22, 4, false, 1, "", "frames lost to full receive queues (flood or stall)"), lost_frames, 1)      \
  X(sig("unauthentic_frames", 28, 4, false, 1, "", "frames refused: MAC missing or wrong (forged, or no key)"), unauthentic_frames, 1) \
  X(sig("stale_frames", 32, 4, false, 1, "", "frames refused: authentic but not fresh (replayed)"), stale_frames, 1)   \
  X(sig("reflex_brakes", 36, 2, false, 1, "", "times the reflex began to brake for an obstacle the latest scan showed ahead (wraps)"), reflex_brakes, 1)

#define DQP_HEARTBEAT_LIST(X)                                                                  \
  X(sig("time", 0, 4, false, 0.001, "s", "node clock"), time_s, 1)                             \
  X(sig("counter", 4, 2, false, 1, "", "increments with every heartbeat"), counter, 1)         \
  X(enumeration(sig("mode", 6, 1, false, 1, "", "node mode, as in PLANNER_STATUS"), 6, kModeValues), mode, 1)         \
  X(sig("clock_origin", 8, 4, false, 1, "s", "UTC second (since 1970) of node time 0"), clock_origin_s, 1)

#define DQP_SCAN_META_LIST(X)                                                                                        \
  X(sig("seq", 0, 2, false, 1, "", "scan sequence number"), seq, 1)                                                   \
  X(narrowed(sig("segments", 2, 1, false, 1, "", "SCAN_DATA frames that follow"), 1, kMaxScanSegments), segments, 1)  \
  X(narrowed(sig("beams", 4, 2, false, 1, "", "beams in the scan"), 1, kMaxScanSegments * kBeamsPerSegment), beams, 1) \
  X(sig("range_max", 6, 2, false, 0.002, "m", "sensor range; a range at or beyond it is no obstacle"), range_max, 1)  \
  X(sig("stamp", 8, 4, false, 0.001, "s", "vehicle time of the sweep"), stamp_s, 1)                                    \
  X(sig("origin_x", 12, 4, true, 0.001, "m", "sensor position, east"), origin[0], 1)                                   \
  X(sig("origin_y", 16, 4, true, 0.001, "m", "sensor position, north"), origin[1], 1)                                  \
  X(sig("origin_z", 20, 4, true, 0.001, "m", "sensor position, up"), origin[2], 1)                                     \
  X(narrowed(sig("yaw", 24, 2, true, 0.0001, "rad", "sensor heading"), -kPi, kPi), yaw, 1)                              \
  X(narrowed(sig("angle_min", 26, 2, true, 0.0001, "rad", "angle of beam 0 from the heading"), -kPi, kPi), angle_min, 1) \
  X(narrowed(sig("angle_increment", 28, 4, false, 2e-9, "rad", "angle between beams"), 0, 2 * kPi), angle_increment, 1)

#define DQP_SCAN_DATA_LIST(X)                                                                                         \
  X(sig("seq", 0, 2, false, 1, "", "scan sequence number"), seq, 1)                                                    \
  X(sig("segment", 2, 1, false, 1, "", "index of this segment"), index, 1)                                             \
  X(sig("segments", 3, 1, false, 1, "", "segments of the scan"), count, 1)                                             \
  X(array(sig("range", 4, 2, false, 0.002, "m", "range of beam segment * 24 + i; 0: no return"), kBeamsPerSegment), ranges, 1)

#define DQP_SIGNAL_OF(signal, field, factor) signal,

// Every message a receiver acts on is authenticated: its values, reserved
// bytes, a freshness value and a MAC over all of them, then the check in the
// last four bytes over everything before it. The planner's status stays CRC-only:
// nothing acts on it but the vehicle's re-sending of the mission, which
// authenticated commands make harmless (docs/can-protocol.md).
constexpr SignalDef kVehicleStateSignals[] = {DQP_VEHICLE_STATE_LIST(DQP_SIGNAL_OF) freshness(30), mac(36, kMacOver),
                                              checksum(44)};
constexpr SignalDef kSetpointSignals[] = {DQP_SETPOINT_LIST(DQP_SIGNAL_OF) freshness(30), mac(36, kMacOver), checksum(44)};
constexpr SignalDef kMissionCommandSignals[] = {DQP_MISSION_COMMAND_LIST(DQP_SIGNAL_OF) freshness(30), mac(36, kMacOver),
                                                checksum(44)};
constexpr SignalDef kPlannerStatusSignals[] = {DQP_PLANNER_STATUS_LIST(DQP_SIGNAL_OF) checksum(44)};
constexpr SignalDef kHeartbeatSignals[] = {DQP_HEARTBEAT_LIST(DQP_SIGNAL_OF) freshness(14), mac(20, kMacOver), checksum(28)};
constexpr SignalDef kScanMetaSignals[] = {DQP_SCAN_META_LIST(DQP_SIGNAL_OF) freshness(46), mac(52, kMacOver), checksum(60)};
// A segment has no freshness of its own: its MAC binds it to its scan's META.
constexpr SignalDef kScanDataSignals[] = {DQP_SCAN_DATA_LIST(DQP_SIGNAL_OF) mac(52, kScanDataMacOver), checksum(60)};

#undef DQP_SIGNAL_OF

#define DQP_SIGNALS(a) a, sizeof(a) / sizeof(a[0])

}  // namespace

const MessageDef kMessages[kMessageCount] = {
    {"SETPOINT", kSetpointId, 48, 20, "NODE", "VEHICLE", DQP_SIGNALS(kSetpointSignals),
     "Where the vehicle is to be: position, velocity feed-forward and heading"},
    {"HEARTBEAT", kHeartbeatId, 32, 100, "NODE", "VEHICLE", DQP_SIGNALS(kHeartbeatSignals),
     "The node is alive; the vehicle holds when it or the setpoints stop for 500 ms"},
    {"PLANNER_STATUS", kPlannerStatusId, 48, 200, "NODE", "VEHICLE", DQP_SIGNALS(kPlannerStatusSignals),
     "Mode, plan counters and timings, fault flags, rejected and refused frames (CRC-only: nothing acts on it)"},
    {"VEHICLE_STATE", kVehicleStateId, 48, 20, "VEHICLE", "NODE", DQP_SIGNALS(kVehicleStateSignals),
     "The vehicle's state estimate; the node holds when it stops for 200 ms"},
    {"MISSION_COMMAND", kMissionCommandId, 48, 0, "VEHICLE", "NODE", DQP_SIGNALS(kMissionCommandSignals),
     "Goal or waypoint list, start, hold, land"},
    {"SCAN_META", kScanMetaId, 64, 100, "VEHICLE", "NODE", DQP_SIGNALS(kScanMetaSignals),
     "First frame of a LIDAR scan: geometry, segment count"},
    {"SCAN_DATA", kScanDataId, 64, 100, "VEHICLE", "NODE", DQP_SIGNALS(kScanDataSignals),
     "24 ranges of a LIDAR scan, checked on their own: a lost or corrupt segment leaves its beams out, not the scan"},
};

#undef DQP_SIGNALS

const MessageDef* find_message(std::uint32_t id) {
  for (std::size_t i = 0; i < kMessageCount; ++i)
    if (kMessages[i].id == id) return &kMessages[i];
  return nullptr;
}

double frame_time_s(const CanFrame& f, double nominal_bps, double data_bps) {
  // SOF, 11-bit id, RRS, IDE, FDF, res, BRS | ... | CRC delimiter, ACK slot and
  // delimiter, 7-bit EOF, 3-bit intermission.
  const double nominal_bits = 1 + 11 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 7 + 3;
  const double crc_bits = f.len <= 16 ? 17 : 21;
  const double data_bits = 1 /*ESI*/ + 4 /*DLC*/ + 8.0 * f.len + 4 /*stuff count*/ + crc_bits + crc_bits / 4 /*fixed stuff*/;
  const bool switched = (f.flags & CanFrame::kFd) && (f.flags & CanFrame::kBitRateSwitch);
  return nominal_bits / nominal_bps + data_bits / (switched ? data_bps : nominal_bps);
}

const char* to_string(NodeMode m) {
  switch (m) {
    case NodeMode::kIdle: return "idle";
    case NodeMode::kFlying: return "flying";
    case NodeMode::kHolding: return "holding";
    case NodeMode::kFailsafe: return "failsafe";
    case NodeMode::kLanding: return "landing";
    case NodeMode::kReached: return "reached";
    case NodeMode::kFailed: return "failed";
  }
  return "unknown";
}

namespace {

// The end-to-end check of a frame: CRC-32C over its identifier and the `n`
// bytes before the check.
std::uint32_t frame_check(const CanFrame& f, std::size_t n) {
  const std::uint8_t id[4] = {static_cast<std::uint8_t>(f.id), static_cast<std::uint8_t>(f.id >> 8),
                              static_cast<std::uint8_t>(f.id >> 16), static_cast<std::uint8_t>(f.id >> 24)};
  return crc32c_final(crc32c_update(crc32c_update(crc32c_init(), id, 4), f.data, n));
}

std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
         static_cast<std::uint32_t>(p[3]) << 24;
}

}  // namespace

Status pack(const MessageDef& def, const double* values, CanFrame& frame) {
  frame = CanFrame{};
  frame.id = def.id;
  frame.flags = CanFrame::kFd | CanFrame::kBitRateSwitch;
  frame.len = def.length;
  std::size_t v = 0;
  for (std::size_t i = 0; i < def.signal_count; ++i) {
    const SignalDef& s = def.signals[i];
    for (int k = 0; k < s.repeat; ++k, ++v) {
      const double value = s.role == SignalRole::kChecksum ? 0.0 : values[v];  // written below, over the finished payload
      // NaN fails both comparisons; the half step lets a value that rounds to a limit through.
      if (!(value >= s.min - s.scale / 2) || !(value <= s.max + s.scale / 2)) return Status::kInvalidArgument;
      const double raw = std::round((value - s.offset) / s.scale);
      const std::int64_t r = static_cast<std::int64_t>(raw);
      const std::uint64_t bits = static_cast<std::uint64_t>(r);
      const std::size_t at = s.start_byte + static_cast<std::size_t>(k) * s.bytes;
      for (int b = 0; b < s.bytes; ++b) frame.data[at + b] = static_cast<std::uint8_t>(bits >> (8 * b));
    }
  }
  write_check(def, frame);
  return Status::kOk;
}

void write_check(const MessageDef& def, CanFrame& frame) {
  if (const SignalDef* c = def.signal_of(SignalRole::kChecksum)) {
    const std::uint32_t crc = frame_check(frame, c->start_byte);
    for (int b = 0; b < 4; ++b) frame.data[c->start_byte + b] = static_cast<std::uint8_t>(crc >> (8 * b));
  }
}

Status unpack(const MessageDef& def, const CanFrame& frame, double* values) {
  if (frame.id != def.id || frame.len != def.length || (frame.flags & CanFrame::kError)) return Status::kInvalidArgument;
  if (const SignalDef* c = def.signal_of(SignalRole::kChecksum); c && read_u32(frame.data + c->start_byte) != frame_check(frame, c->start_byte))
    return Status::kInvalidArgument;
  // Reserved bytes must be zero: a frame that decodes encodes back to itself
  // (a finding of the bus fuzzer: a CRC-valid frame with data in them).
  bool used[CanFrame::kMaxData] = {};
  for (std::size_t i = 0; i < def.signal_count; ++i)
    for (int b = 0; b < def.signals[i].bytes * def.signals[i].repeat; ++b) used[def.signals[i].start_byte + b] = true;
  for (std::size_t b = 0; b < frame.len; ++b)
    if (!used[b] && frame.data[b] != 0) return Status::kInvalidArgument;
  std::size_t v = 0;
  for (std::size_t i = 0; i < def.signal_count; ++i) {
    const SignalDef& s = def.signals[i];
    for (int k = 0; k < s.repeat; ++k, ++v) {
      const std::size_t at = s.start_byte + static_cast<std::size_t>(k) * s.bytes;
      std::uint64_t bits = 0;
      for (int b = 0; b < s.bytes; ++b) bits |= static_cast<std::uint64_t>(frame.data[at + b]) << (8 * b);
      std::int64_t raw = static_cast<std::int64_t>(bits);
      if (s.is_signed && (bits >> (8 * s.bytes - 1)) != 0) raw -= std::int64_t{1} << (8 * s.bytes);
      const double value = static_cast<double>(raw) * s.scale + s.offset;
      if (value < s.min - s.scale / 2 || value > s.max + s.scale / 2) return Status::kInvalidArgument;
      values[v] = value;
    }
  }
  return Status::kOk;
}

// --- Typed messages: each one's values in signal order, from its list ------

namespace {

// A field as the signal's value(s): a number, an enumeration, or an array
// (one value per element), times `factor`.
template <typename T>
void put(double*& v, const T& field, double factor) {
  if constexpr (std::is_array_v<T>) {
    for (const auto& e : field) *v++ = e * factor;
  } else if constexpr (std::is_enum_v<T>) {
    *v++ = static_cast<double>(static_cast<std::underlying_type_t<T>>(field));
  } else {
    *v++ = static_cast<double>(field) * factor;
  }
}
// The reverse: integers and enumerations rounded to the nearest.
template <typename T>
void get(const double*& v, T& field, double factor) {
  const double to_field = 1.0 / factor;
  if constexpr (std::is_array_v<T>) {
    for (auto& e : field) e = *v++ * to_field;
  } else if constexpr (std::is_enum_v<T>) {
    field = static_cast<T>(std::llround(*v++));
  } else if constexpr (std::is_integral_v<T>) {
    field = static_cast<T>(std::llround(*v++ * to_field));
  } else {
    field = *v++ * to_field;
  }
}

Status unpack_id(std::uint32_t id, const CanFrame& f, double* v) {
  const MessageDef* def = find_message(id);
  return def ? unpack(*def, f, v) : Status::kInvalidArgument;
}
Status pack_id(std::uint32_t id, const double* v, CanFrame& f) {
  const MessageDef* def = find_message(id);
  return def ? pack(*def, v, f) : Status::kInvalidArgument;
}

// What a decoded message must also satisfy, beyond each signal's range.
bool consistent(const VehicleState&) { return true; }
bool consistent(const SetpointMsg&) { return true; }
bool consistent(const PlannerStatus&) { return true; }
bool consistent(const Heartbeat&) { return true; }
bool consistent(const MissionCommand& m) { return m.action != CommandAction::kGoto || (m.count != 0 && m.index < m.count); }
// The segment count must carry exactly the beams.
bool consistent(const ScanMeta& m) { return m.segments == (m.beams + kBeamsPerSegment - 1) / kBeamsPerSegment; }
bool consistent(const ScanData& m) { return m.count != 0 && m.index < m.count; }

}  // namespace

#define DQP_PUT(signal, field, factor) put(w, m.field, factor);
#define DQP_GET(signal, field, factor) get(r, m.field, factor);
// encode and decode of one typed message from its list; the values after
// the list's are the guarding fields: 0 (pack writes the check,
// authentication.hpp the freshness and MAC).
#define DQP_TYPED_CODEC(Type, id, LIST)                 \
  Status encode(const Type& m, CanFrame& f) {           \
    double v[kMaxValues] = {};                          \
    double* w = v;                                      \
    LIST(DQP_PUT)                                       \
    return pack_id(id, v, f);                           \
  }                                                     \
  Status decode(const CanFrame& f, Type& m) {           \
    double v[kMaxValues];                               \
    const Status st = unpack_id(id, f, v);              \
    if (st != Status::kOk) return st;                   \
    const double* r = v;                                \
    LIST(DQP_GET)                                       \
    return consistent(m) ? Status::kOk : Status::kInvalidArgument; \
  }

DQP_TYPED_CODEC(VehicleState, kVehicleStateId, DQP_VEHICLE_STATE_LIST)
DQP_TYPED_CODEC(SetpointMsg, kSetpointId, DQP_SETPOINT_LIST)
DQP_TYPED_CODEC(MissionCommand, kMissionCommandId, DQP_MISSION_COMMAND_LIST)
DQP_TYPED_CODEC(PlannerStatus, kPlannerStatusId, DQP_PLANNER_STATUS_LIST)
DQP_TYPED_CODEC(Heartbeat, kHeartbeatId, DQP_HEARTBEAT_LIST)
DQP_TYPED_CODEC(ScanMeta, kScanMetaId, DQP_SCAN_META_LIST)
DQP_TYPED_CODEC(ScanData, kScanDataId, DQP_SCAN_DATA_LIST)

#undef DQP_TYPED_CODEC
#undef DQP_GET
#undef DQP_PUT

}  // namespace dqp::protocol

#undef DQP_STATE_LIST
#undef DQP_VEHICLE_STATE_LIST
#undef DQP_SETPOINT_LIST
#undef DQP_MISSION_COMMAND_LIST
#undef DQP_PLANNER_STATUS_LIST
#undef DQP_HEARTBEAT_LIST
#undef DQP_SCAN_META_LIST
#undef DQP_SCAN_DATA_LIST
