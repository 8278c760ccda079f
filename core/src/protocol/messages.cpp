#include <dqp/protocol/messages.hpp>

#include <cmath>
#include <cstring>

#include <dqp/protocol/crc32.hpp>

namespace dqp::protocol {

namespace {

// A byte-aligned integer signal whose physical range is the whole raw range.
constexpr SignalDef sig(const char* name, std::uint8_t byte, std::uint8_t bytes, bool is_signed, double scale,
                        const char* unit, const char* comment) {
  const double span = bytes == 1 ? 256.0 : bytes == 2 ? 65536.0 : 4294967296.0;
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
// The end-to-end check in a frame's last four bytes.
constexpr SignalDef checksum(std::uint8_t byte) {
  SignalDef s = sig("crc", byte, 4, false, 1, "", "CRC-32C over the identifier (4 bytes, little endian) and the bytes before");
  s.checksum = true;
  return s;
}

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kModeValues = "0 idle 1 flying 2 holding 3 failsafe 4 landing 5 reached 6 failed";

// Vehicle state and setpoint share one layout.
#define DQP_STATE_SIGNALS(what)                                                                  \
  sig("time", 0, 4, false, 0.001, "s", what " time"),                                            \
  sig("pos_x", 4, 4, true, 0.001, "m", "position, east"),                                        \
  sig("pos_y", 8, 4, true, 0.001, "m", "position, north"),                                       \
  sig("pos_z", 12, 4, true, 0.001, "m", "position, up"),                                         \
  sig("vel_x", 16, 2, true, 0.001, "m/s", "velocity, east"),                                     \
  sig("vel_y", 18, 2, true, 0.001, "m/s", "velocity, north"),                                    \
  sig("vel_z", 20, 2, true, 0.001, "m/s", "velocity, up"),                                       \
  narrowed(sig("yaw", 22, 2, true, 0.0001, "rad", "heading, counter-clockwise from east"), -kPi, kPi)

constexpr SignalDef kVehicleStateSignals[] = {DQP_STATE_SIGNALS("vehicle clock"), checksum(28)};
constexpr SignalDef kSetpointSignals[] = {
    DQP_STATE_SIGNALS("node clock"),
    sig("plans_taken", 24, 1, false, 1, "", "plans whose result the node had taken (wraps): where each took effect, for replay"),
    checksum(28)};
#undef DQP_STATE_SIGNALS

constexpr SignalDef kMissionCommandSignals[] = {
    sig("seq", 0, 1, false, 1, "", "command sequence number; the waypoints of one list share it"),
    enumeration(sig("action", 1, 1, false, 1, "", "what to do"), 3, "0 goto 1 start 2 hold 3 land"),
    narrowed(sig("wp_index", 2, 1, false, 1, "", "goto: index of this waypoint in the list"), 0, kMaxWaypoints - 1),
    narrowed(sig("wp_count", 3, 1, false, 1, "", "goto: waypoints in the list"), 0, kMaxWaypoints),
    sig("x", 4, 4, true, 0.001, "m", "goto: waypoint, east"),
    sig("y", 8, 4, true, 0.001, "m", "goto: waypoint, north"),
    sig("z", 12, 4, true, 0.001, "m", "goto: waypoint, up"),
    checksum(16),
};

constexpr SignalDef kPlannerStatusSignals[] = {
    enumeration(sig("mode", 0, 1, false, 1, "", "node mode"), 6, kModeValues),
    sig("faults", 1, 1, false, 1, "", "bit 0 state timeout, 1 scan timeout, 2 plan failed, 3 deadline cut, 4 bus error"),
    sig("plans", 2, 2, false, 1, "", "plans started (wraps)"),
    sig("last_plan_time", 4, 2, false, 0.0001, "s", "duration of the last plan"),
    sig("last_episodes", 6, 2, false, 1, "", "Q-learning episodes of the last plan"),
    sig("deadline_overruns", 8, 2, false, 1, "", "plans cut by their deadline"),
    sig("waypoint", 10, 1, false, 1, "", "index of the waypoint being flown to"),
    sig("command_seq", 11, 1, false, 1, "", "seq of the last mission command taken"),
    sig("rejected_frames", 12, 4, false, 1, "", "frames rejected: unknown id, wrong length, bad value"),
    sig("dropped_scans", 16, 4, false, 1, "", "scans lost whole: their SCAN_META lost or corrupt"),
    sig("scans", 20, 2, false, 1, "", "complete scans taken (wraps)"),
    sig("lost_frames", 22, 4, false, 1, "", "frames lost to full receive queues (flood or stall)"),
    checksum(28),
};

constexpr SignalDef kHeartbeatSignals[] = {
    sig("time", 0, 4, false, 0.001, "s", "node clock"),
    sig("counter", 4, 2, false, 1, "", "increments with every heartbeat"),
    enumeration(sig("mode", 6, 1, false, 1, "", "node mode"), 6, kModeValues),
    sig("clock_origin", 8, 4, false, 1, "s", "UTC second (since 1970) of node time 0"),
    checksum(12),
};

constexpr SignalDef kScanMetaSignals[] = {
    sig("seq", 0, 2, false, 1, "", "scan sequence number"),
    narrowed(sig("segments", 2, 1, false, 1, "", "SCAN_DATA frames that follow"), 1, kMaxScanSegments),
    narrowed(sig("beams", 4, 2, false, 1, "", "beams in the scan"), 1, kMaxScanSegments * kBeamsPerSegment),
    sig("range_max", 6, 2, false, 0.002, "m", "sensor range; a range at or beyond it is no obstacle"),
    sig("stamp", 8, 4, false, 0.001, "s", "vehicle time of the sweep"),
    sig("origin_x", 12, 4, true, 0.001, "m", "sensor position, east"),
    sig("origin_y", 16, 4, true, 0.001, "m", "sensor position, north"),
    sig("origin_z", 20, 4, true, 0.001, "m", "sensor position, up"),
    narrowed(sig("yaw", 24, 2, true, 0.0001, "rad", "sensor heading"), -kPi, kPi),
    narrowed(sig("angle_min", 26, 2, true, 0.0001, "rad", "angle of beam 0 from the heading"), -kPi, kPi),
    narrowed(sig("angle_increment", 28, 4, false, 2e-9, "rad", "angle between beams"), 0, 2 * kPi),
    checksum(44),  // at the end, so the reserved bytes 32-43 are checked too
};

constexpr SignalDef kScanDataSignals[] = {
    sig("seq", 0, 2, false, 1, "", "scan sequence number"),
    sig("segment", 2, 1, false, 1, "", "index of this segment"),
    sig("segments", 3, 1, false, 1, "", "segments of the scan"),
    array(sig("range", 4, 2, false, 0.002, "m", "range of beam segment * 28 + i; 0: no return"), kBeamsPerSegment),
    checksum(60),
};

#define DQP_SIGNALS(a) a, sizeof(a) / sizeof(a[0])

}  // namespace

const MessageDef kMessages[] = {
    {"SETPOINT", kSetpointId, 32, 20, "NODE", "VEHICLE", DQP_SIGNALS(kSetpointSignals),
     "Where the vehicle is to be: position, velocity feed-forward and heading"},
    {"HEARTBEAT", kHeartbeatId, 16, 100, "NODE", "VEHICLE", DQP_SIGNALS(kHeartbeatSignals),
     "The node is alive; the vehicle holds when it or the setpoints stop for 500 ms"},
    {"PLANNER_STATUS", kPlannerStatusId, 32, 200, "NODE", "VEHICLE", DQP_SIGNALS(kPlannerStatusSignals),
     "Mode, plan counters and timings, fault flags, rejected frames"},
    {"VEHICLE_STATE", kVehicleStateId, 32, 20, "VEHICLE", "NODE", DQP_SIGNALS(kVehicleStateSignals),
     "The vehicle's state estimate; the node holds when it stops for 200 ms"},
    {"MISSION_COMMAND", kMissionCommandId, 20, 0, "VEHICLE", "NODE", DQP_SIGNALS(kMissionCommandSignals),
     "Goal or waypoint list, start, hold, land"},
    {"SCAN_META", kScanMetaId, 48, 100, "VEHICLE", "NODE", DQP_SIGNALS(kScanMetaSignals),
     "First frame of a LIDAR scan: geometry, segment count"},
    {"SCAN_DATA", kScanDataId, 64, 100, "VEHICLE", "NODE", DQP_SIGNALS(kScanDataSignals),
     "28 ranges of a LIDAR scan, checked on their own: a lost or corrupt segment leaves its beams out, not the scan"},
};
const std::size_t kMessageCount = sizeof(kMessages) / sizeof(kMessages[0]);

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

const SignalDef* checksum_of(const MessageDef& def) {
  for (std::size_t i = 0; i < def.signal_count; ++i)
    if (def.signals[i].checksum) return &def.signals[i];
  return nullptr;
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
      const double value = s.checksum ? 0.0 : values[v];  // written below, over the finished payload
      // NaN fails both comparisons; the half step lets a value that rounds to a limit through.
      if (!(value >= s.min - s.scale / 2) || !(value <= s.max + s.scale / 2)) return Status::kInvalidArgument;
      const double raw = std::round((value - s.offset) / s.scale);
      const std::int64_t r = static_cast<std::int64_t>(raw);
      const std::uint32_t bits = static_cast<std::uint32_t>(r);
      const std::size_t at = s.start_byte + static_cast<std::size_t>(k) * s.bytes;
      for (int b = 0; b < s.bytes; ++b) frame.data[at + b] = static_cast<std::uint8_t>(bits >> (8 * b));
    }
  }
  if (const SignalDef* c = checksum_of(def)) {
    const std::uint32_t crc = frame_check(frame, c->start_byte);
    for (int b = 0; b < 4; ++b) frame.data[c->start_byte + b] = static_cast<std::uint8_t>(crc >> (8 * b));
  }
  return Status::kOk;
}

Status unpack(const MessageDef& def, const CanFrame& frame, double* values) {
  if (frame.id != def.id || frame.len != def.length || (frame.flags & CanFrame::kError)) return Status::kInvalidArgument;
  if (const SignalDef* c = checksum_of(def); c && read_u32(frame.data + c->start_byte) != frame_check(frame, c->start_byte))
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
      std::uint32_t bits = 0;
      for (int b = 0; b < s.bytes; ++b) bits |= static_cast<std::uint32_t>(frame.data[at + b]) << (8 * b);
      std::int64_t raw = bits;
      if (s.is_signed && s.bytes < 4 && (bits & (1u << (8 * s.bytes - 1)))) raw -= std::int64_t{1} << (8 * s.bytes);
      if (s.is_signed && s.bytes == 4) raw = static_cast<std::int32_t>(bits);
      const double value = static_cast<double>(raw) * s.scale + s.offset;
      if (value < s.min - s.scale / 2 || value > s.max + s.scale / 2) return Status::kInvalidArgument;
      values[v] = value;
    }
  }
  return Status::kOk;
}

// --- Typed messages: each one's values in signal order ---------------------

namespace {

template <typename T>
void put_state(const T& m, double* v) {
  v[0] = m.time_s;
  for (int i = 0; i < 3; ++i) v[1 + i] = m.position[i];
  for (int i = 0; i < 3; ++i) v[4 + i] = m.velocity[i];
  v[7] = m.yaw;
  v[8] = 0.0;  // the check, or the setpoint's plans_taken (set after)
  v[9] = 0.0;
}
template <typename T>
void get_state(const double* v, T& m) {
  m.time_s = v[0];
  for (int i = 0; i < 3; ++i) m.position[i] = v[1 + i];
  for (int i = 0; i < 3; ++i) m.velocity[i] = v[4 + i];
  m.yaw = v[7];
}

template <typename U>
U as(double v) {
  return static_cast<U>(std::lround(v));
}

Status unpack_id(std::uint32_t id, const CanFrame& f, double* v) {
  const MessageDef* def = find_message(id);
  return def ? unpack(*def, f, v) : Status::kInvalidArgument;
}
Status pack_id(std::uint32_t id, const double* v, CanFrame& f) {
  const MessageDef* def = find_message(id);
  return def ? pack(*def, v, f) : Status::kInvalidArgument;
}

}  // namespace

Status encode(const VehicleState& m, CanFrame& f) {
  double v[kMaxValues];
  put_state(m, v);
  return pack_id(kVehicleStateId, v, f);
}
Status decode(const CanFrame& f, VehicleState& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kVehicleStateId, f, v);
  if (st == Status::kOk) get_state(v, m);
  return st;
}
Status encode(const SetpointMsg& m, CanFrame& f) {
  double v[kMaxValues];
  put_state(m, v);
  v[8] = m.plans_taken;
  return pack_id(kSetpointId, v, f);
}
Status decode(const CanFrame& f, SetpointMsg& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kSetpointId, f, v);
  if (st != Status::kOk) return st;
  get_state(v, m);
  m.plans_taken = as<std::uint8_t>(v[8]);
  return st;
}

Status encode(const MissionCommand& m, CanFrame& f) {
  const double v[] = {double(m.seq), double(static_cast<std::uint8_t>(m.action)), double(m.index), double(m.count),
                      m.point.x(), m.point.y(), m.point.z(), 0.0};
  return pack_id(kMissionCommandId, v, f);
}
Status decode(const CanFrame& f, MissionCommand& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kMissionCommandId, f, v);
  if (st != Status::kOk) return st;
  m.seq = as<std::uint8_t>(v[0]);
  m.action = static_cast<CommandAction>(as<std::uint8_t>(v[1]));
  m.index = as<std::uint8_t>(v[2]);
  m.count = as<std::uint8_t>(v[3]);
  m.point = Vec3(v[4], v[5], v[6]);
  if (m.action == CommandAction::kGoto && (m.count == 0 || m.index >= m.count)) return Status::kInvalidArgument;
  return Status::kOk;
}

Status encode(const PlannerStatus& m, CanFrame& f) {
  const double v[] = {double(static_cast<std::uint8_t>(m.mode)), double(m.faults), double(m.plans), m.last_plan_ms * 1e-3,
                      double(m.last_episodes), double(m.deadline_overruns), double(m.waypoint), double(m.command_seq),
                      double(m.rejected_frames), double(m.dropped_scans), double(m.scans), double(m.lost_frames), 0.0};
  return pack_id(kPlannerStatusId, v, f);
}
Status decode(const CanFrame& f, PlannerStatus& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kPlannerStatusId, f, v);
  if (st != Status::kOk) return st;
  m.mode = static_cast<NodeMode>(as<std::uint8_t>(v[0]));
  m.faults = as<std::uint8_t>(v[1]);
  m.plans = as<std::uint16_t>(v[2]);
  m.last_plan_ms = v[3] * 1e3;
  m.last_episodes = as<std::uint16_t>(v[4]);
  m.deadline_overruns = as<std::uint16_t>(v[5]);
  m.waypoint = as<std::uint8_t>(v[6]);
  m.command_seq = as<std::uint8_t>(v[7]);
  m.rejected_frames = static_cast<std::uint32_t>(std::llround(v[8]));
  m.dropped_scans = static_cast<std::uint32_t>(std::llround(v[9]));
  m.scans = as<std::uint16_t>(v[10]);
  m.lost_frames = static_cast<std::uint32_t>(std::llround(v[11]));
  return Status::kOk;
}

Status encode(const Heartbeat& m, CanFrame& f) {
  const double v[] = {m.time_s, double(m.counter), double(static_cast<std::uint8_t>(m.mode)), double(m.clock_origin_s), 0.0};
  return pack_id(kHeartbeatId, v, f);
}
Status decode(const CanFrame& f, Heartbeat& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kHeartbeatId, f, v);
  if (st != Status::kOk) return st;
  m.time_s = v[0];
  m.counter = as<std::uint16_t>(v[1]);
  m.mode = static_cast<NodeMode>(as<std::uint8_t>(v[2]));
  m.clock_origin_s = static_cast<std::uint32_t>(std::llround(v[3]));
  return Status::kOk;
}

Status encode(const ScanMeta& m, CanFrame& f) {
  const double v[] = {double(m.seq),  double(m.segments), double(m.beams), m.range_max,   m.stamp_s,
                      m.origin.x(),   m.origin.y(),       m.origin.z(),    m.yaw,         m.angle_min,
                      m.angle_increment, 0.0};
  return pack_id(kScanMetaId, v, f);
}
Status decode(const CanFrame& f, ScanMeta& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kScanMetaId, f, v);
  if (st != Status::kOk) return st;
  m.seq = as<std::uint16_t>(v[0]);
  m.segments = as<std::uint8_t>(v[1]);
  m.beams = as<std::uint16_t>(v[2]);
  m.range_max = v[3];
  m.stamp_s = v[4];
  m.origin = Vec3(v[5], v[6], v[7]);
  m.yaw = v[8];
  m.angle_min = v[9];
  m.angle_increment = v[10];
  // The segment count must carry exactly the beams.
  if (m.segments != (m.beams + kBeamsPerSegment - 1) / kBeamsPerSegment) return Status::kInvalidArgument;
  return Status::kOk;
}

Status encode(const ScanData& m, CanFrame& f) {
  double v[kMaxValues];
  v[0] = m.seq;
  v[1] = m.index;
  v[2] = m.count;
  for (int i = 0; i < kBeamsPerSegment; ++i) v[3 + i] = m.ranges[i];
  v[3 + kBeamsPerSegment] = 0.0;  // the check
  return pack_id(kScanDataId, v, f);
}
Status decode(const CanFrame& f, ScanData& m) {
  double v[kMaxValues];
  const Status st = unpack_id(kScanDataId, f, v);
  if (st != Status::kOk) return st;
  m.seq = as<std::uint16_t>(v[0]);
  m.index = as<std::uint8_t>(v[1]);
  m.count = as<std::uint8_t>(v[2]);
  for (int i = 0; i < kBeamsPerSegment; ++i) m.ranges[i] = v[3 + i];
  if (m.count == 0 || m.index >= m.count) return Status::kInvalidArgument;
  return Status::kOk;
}

}  // namespace dqp::protocol
