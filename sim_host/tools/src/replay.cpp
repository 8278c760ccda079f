#include <dqp/tools/replay.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/host/candump.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/protocol/dispatch.hpp>

namespace dqp::tools {


namespace {

using namespace dqp::protocol;

// The bus as the log recorded it: what the node received comes out of
// receive() up to the time the replay has reached; what it sends is kept.
class LogPort final : public hal::CanPort {
 public:
  std::vector<CanFrame> inputs;
  std::size_t next = 0;
  std::int64_t release_us = 0;  // frames received up to here are in
  std::int64_t now_us = 0;      // stamped on what the node sends
  std::vector<CanFrame> sent;

  hal::CanResult send(const CanFrame& f) override {
    sent.push_back(f);
    sent.back().timestamp_us = now_us;
    ++stats_.tx_frames;
    return hal::CanResult::kOk;
  }
  hal::CanResult receive(CanFrame& f, std::int64_t) override {
    if (next == inputs.size() || inputs[next].timestamp_us > release_us) return hal::CanResult::kTimeout;
    f = inputs[next++];
    ++stats_.rx_frames;
    return hal::CanResult::kOk;
  }
  hal::BusState state() const override { return hal::BusState::kActive; }
  const hal::CanStats& stats() const override { return stats_; }

 private:
  hal::CanStats stats_{};
};

// Plans run at once, on this thread; the node loop is told a plan has
// finished at the setpoint where the flight's node had taken it (the one
// decision wall time made in flight: when the planner thread was done).
class ReplayExecutor final : public PlanExecutor {
 public:
  void start(PlanJob& job) override {
    ++started_;
    run_plan_job(job);
  }
  bool finished() override { return started_ == 0 || static_cast<std::uint8_t>(taken_ - started_) < 128; }
  void taken_by_now(std::uint8_t recorded) { taken_ = recorded; }
  std::uint32_t started() const { return started_; }

 private:
  std::uint32_t started_ = 0;
  std::uint8_t taken_ = 0;
};

long ms_key(double t) { return std::lround(t * 1000.0); }

// A flight is replayed whole, every output period stepped: a log longer
// than a flight (a battery lasts well under two hours) is not one.
constexpr double kMaxReplaySpanS = 2 * 3600.0;
// The node sends a heartbeat every 100 ms whatever its mode: a log where it
// is silent for longer than this lost the node's frames (or was cut and
// pasted) and cannot be compared.
constexpr double kMaxNodeSilenceS = 5.0;

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// `v` to `decimals` places, for a report a reader compares by eye.
double rounded(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

struct RecordedSetpoint {
  CanFrame frame;
  SetpointMsg msg;
};

// The flight as its log recorded it: the node's inputs, and what it sent.
struct RecordedFlight {
  std::string log;
  std::vector<CanFrame> inputs;
  long unparsed = 0;
  std::uint32_t origin_s = 0;  // the node's clock origin (its first heartbeat's)
  double start_s = -1.0, end_s = 0.0;
  std::int64_t origin_us = 0, end_us = std::numeric_limits<std::int64_t>::max(), restart_us = -1;
  // By node time, ms; in the order sent: a failsafe hold may go out in the
  // same millisecond as the grid's setpoint.
  std::map<long, std::vector<RecordedSetpoint>> setpoints;
  std::vector<std::pair<double, PlannerStatus>> statuses;

  double node_time(std::int64_t us) const { return static_cast<double>(us - origin_us) * 1e-6; }
  // Setpoints and status of the first session of the node, in arrival order:
  // the dispatcher's handler.
  std::int64_t frame_us = 0;
  void on(const SetpointMsg& m) { setpoints[ms_key(m.time_s)].push_back({current, m}); }
  void on(const PlannerStatus& m) { statuses.emplace_back(node_time(frame_us), m); }
  CanFrame current;
};

// The heartbeats fix the node's clock origin and start, and where another
// run of the node (a restart) begins; every other frame of the node's is kept
// in `outputs`, the vehicle's go to `flight.inputs`.
void split_log(const std::vector<CanFrame>& frames, RecordedFlight& flight, std::vector<CanFrame>& outputs) {
  struct Sessions {
    RecordedFlight& flight;
    const CanFrame* frame = nullptr;
    void on(const Heartbeat& hb) {
      if (flight.start_s < 0) {
        flight.origin_s = hb.clock_origin_s;
        flight.start_s = hb.time_s;
        // The node stamps its heartbeat with its own time: one that disagrees
        // with when the bus saw it leaves nothing to line the replay up with.
        const double seen_s = static_cast<double>(frame->timestamp_us) * 1e-6 - static_cast<double>(hb.clock_origin_s);
        if (std::abs(seen_s - hb.time_s) > 1.0)
          throw host::InputError("--replay " + flight.log + ": the node's first heartbeat says " + fmt("%.3f", hb.time_s) +
                                 " s of node time but was logged at " + fmt("%.3f", seen_s) +
                                 " s after its clock origin: the log's timestamps or the heartbeat are broken");
      } else if (hb.clock_origin_s != flight.origin_s && flight.restart_us < 0) {
        flight.restart_us = frame->timestamp_us;  // another run of the node: replay the first
      }
    }
  } sessions{flight};
  for (const CanFrame& f : frames) {
    const MessageDef* def = find_message(f.id);
    if (def == nullptr || std::strcmp(def->sender, "NODE") != 0) {
      flight.inputs.push_back(f);  // the vehicle's, and whatever else the node received
      continue;
    }
    sessions.frame = &f;
    (void)dispatch(f, sessions);  // a heartbeat that does not decode says nothing of the session
    outputs.push_back(f);
  }
}

// Reads the log and finds the flight in it; throws InputError on a log that
// holds none.
RecordedFlight read_flight(const std::string& log) {
  RecordedFlight flight;
  flight.log = log;
  host::CandumpLog recorded = host::read_candump_file(log, "--replay");
  const std::vector<CanFrame>& frames = recorded.frames;
  flight.unparsed = recorded.unparsed;
  std::vector<CanFrame> outputs;  // the node's recorded frames, decoded once the session is known
  split_log(frames, flight, outputs);
  if (flight.inputs.empty()) throw host::InputError("--replay " + log + ": no vehicle frames in the log");
  if (flight.start_s < 0) {
    // No heartbeat: the node's start is taken to be the first frame's second.
    flight.origin_s = static_cast<std::uint32_t>(flight.inputs.front().timestamp_us / 1'000'000);
    flight.start_s = static_cast<double>(flight.inputs.front().timestamp_us % 1'000'000) * 1e-6;
  }
  if (flight.restart_us >= 0) flight.end_us = flight.restart_us;
  flight.end_us = std::min(flight.end_us, frames.empty() ? 0 : frames.back().timestamp_us);
  flight.origin_us = static_cast<std::int64_t>(flight.origin_s) * 1'000'000;
  std::int64_t last_output_us = -1;
  for (const CanFrame& f : outputs) {
    if (f.timestamp_us > flight.end_us) break;
    flight.current = f;
    flight.frame_us = f.timestamp_us;
    (void)dispatch(f, flight);  // what does not decode is not compared
    const std::int64_t from_us =
        last_output_us < 0 ? flight.origin_us + std::llround(flight.start_s * 1e6) : last_output_us;
    if (static_cast<double>(f.timestamp_us - from_us) * 1e-6 > kMaxNodeSilenceS)
      throw host::InputError("--replay " + log + ": the node sent nothing from " + fmt("%.3f", flight.node_time(from_us)) +
                             " s to " + fmt("%.3f", flight.node_time(f.timestamp_us)) +
                             " s (it sends a heartbeat every 0.1 s): not the whole log of a flight");
    last_output_us = f.timestamp_us;
  }
  // The replay ends with the node's last recorded frame: what the vehicle sent
  // after it has no recorded answer to compare with. A log of the vehicle's
  // frames alone is replayed whole (to see what the node would send), and
  // compares nothing.
  if (last_output_us >= 0) flight.end_us = last_output_us;
  flight.end_s = flight.node_time(flight.end_us);
  // The node loop steps through every output period from start to end.
  if (flight.end_s - flight.start_s > kMaxReplaySpanS)
    throw host::InputError("--replay " + log + ": the node's time in this log runs from " + fmt("%.0f", flight.start_s) +
                           " s to " + fmt("%.0f", flight.end_s) + " s, longer than a flight (" +
                           fmt("%.0f", kMaxReplaySpanS / 3600) + " h): its timestamps or clock origin are broken");
  return flight;
}

struct ReplayedNode {
  std::vector<CanFrame> sent;
  std::uint32_t plans = 0;
  NodeMode mode = NodeMode::kIdle;
};

// The node loop over the recorded inputs at their receive times, each output
// period stepped.
ReplayedNode run_node(const RecordedFlight& flight, const ReplayOptions& o, NodeStorage& storage, Planner& planner,
                      PathRefiner& refiner, const NodeParams& params) {
  LogPort port;
  port.inputs = flight.inputs;
  hal::CanVehicleLink link(port);
  link.set_time_origin_us(flight.origin_us);
  const BusKey key = o.key.value_or(BusKey{});
  FrameSealer sealer(key, Direction::kNodeToVehicle);
  // Started at the node's clock origin, as in flight (targets/node/src/node.cpp).
  FrameVerifier verifier(key, Direction::kVehicleToNode, flight.origin_us, std::llround(o.clock_skew_ms * 1e3));
  if (o.key) link.set_authentication(sealer, verifier);
  ReplayExecutor executor;
  NodeLoop node;
  node.configure(storage, planner, refiner, executor, nullptr, params);
  node.set_clock_origin(flight.origin_s);
  double now = flight.start_s;
  while (now <= flight.end_s + 1e-6) {  // the last recorded output is due at end_s, give or take a rounding
    // The setpoint about to be computed: the flight's node had taken this many
    // plans by then. (Between setpoints the count stays what it was.)
    if (node.next_event_s() <= now + 1e-6)
      if (const auto it = flight.setpoints.find(ms_key(node.next_event_s())); it != flight.setpoints.end())
        executor.taken_by_now(it->second.front().msg.plans_taken);
    port.release_us = flight.origin_us + std::llround(now * 1e6);
    port.now_us = port.release_us;
    link.pump(0);
    node.step(now, link);
    const double next_input = port.next < port.inputs.size() ? flight.node_time(port.inputs[port.next].timestamp_us)
                                                             : std::numeric_limits<double>::infinity();
    now = std::max(now, std::min(next_input, node.next_event_s()));
    if (!std::isfinite(now)) break;
  }
  return {std::move(port.sent), executor.started(), node.mode()};
}

// The replayed setpoints against the recorded ones, millisecond by millisecond.
struct Comparison {
  long identical = 0, different = 0, not_in_log = 0, recorded = 0, missing = 0;
  double first_difference = -1.0;
  std::vector<std::string> differing;
  std::set<long> differs_at;
  std::map<long, std::size_t> compared;  // per millisecond: how many of its recorded setpoints were compared
};

Comparison compare_setpoints(const RecordedFlight& flight, const std::vector<CanFrame>& sent) {
  Comparison c;
  for (const CanFrame& f : sent) {
    SetpointMsg sp;
    if (f.id != kSetpointId || decode(f, sp) != Status::kOk) continue;
    const long key = ms_key(sp.time_s);
    const auto found = flight.setpoints.find(key);
    const std::size_t nth = c.compared[key]++;
    if (found == flight.setpoints.end() || nth >= found->second.size()) {
      ++c.not_in_log;
      continue;
    }
    const RecordedSetpoint& it = found->second[nth];
    if (it.frame.len == f.len && std::memcmp(it.frame.data, f.data, f.len) == 0) {
      ++c.identical;
      continue;
    }
    ++c.different;
    c.differs_at.insert(key);
    if (c.first_difference < 0) c.first_difference = sp.time_s;
    if (c.differing.size() < 5)
      c.differing.push_back(fmt("%.3f", sp.time_s) + " s (plans taken: flight " + std::to_string(it.msg.plans_taken) +
                            ", replay " + std::to_string(sp.plans_taken) + ")");
  }
  // Every recorded setpoint is compared: one the replay did not send is a difference too.
  for (const auto& [key, recorded] : flight.setpoints) {
    c.recorded += static_cast<long>(recorded.size());
    c.missing += static_cast<long>(recorded.size() - (c.compared.count(key) ? std::min(c.compared.at(key), recorded.size()) : 0));
  }
  return c;
}

// Where a deadline cut a plan in flight, the replay (which runs every plan to
// its end) cannot follow: the cuts, the flight's plan times as its status
// reported them, and the first cut plan as the plans the node had taken when
// its status reported the cut.
struct DeadlineCuts {
  std::vector<std::string> cuts;
  std::vector<double> plan_ms;
  int first_cut_job = -1;
};

DeadlineCuts deadline_cuts(const RecordedFlight& flight) {
  DeadlineCuts d;
  std::uint16_t overruns = 0, plans_seen = 0;
  for (const auto& [t, st] : flight.statuses) {
    if (st.plans != plans_seen) d.plan_ms.push_back(rounded(st.last_plan_ms, 1));
    plans_seen = st.plans;
    if (st.deadline_overruns != overruns) {
      if (d.cuts.size() < 10)
        d.cuts.push_back(fmt("%.2f", t) + " s (plan " + std::to_string(st.plans) + ", " + std::to_string(st.last_episodes) +
                         " episodes)");
      if (d.first_cut_job < 0) {
        auto it = flight.setpoints.upper_bound(ms_key(t));
        d.first_cut_job = it == flight.setpoints.begin() ? 0 : std::prev(it)->second.back().msg.plans_taken;
      }
    }
    overruns = st.deadline_overruns;
  }
  return d;
}

// Every setpoint that differs or is missing comes from the first cut plan or
// a later one: what a deadline cut explains.
bool explained_by_cuts(const RecordedFlight& flight, const Comparison& c, const DeadlineCuts& d) {
  if (d.first_cut_job < 0 || c.not_in_log != 0) return false;
  for (const auto& [key, recorded] : flight.setpoints) {
    const std::size_t matched = c.compared.count(key) ? std::min(c.compared.at(key), recorded.size()) : 0;
    for (std::size_t k = 0; k < recorded.size(); ++k)
      if ((c.differs_at.count(key) || k >= matched) && static_cast<int>(recorded[k].msg.plans_taken) < d.first_cut_job)
        return false;
  }
  return true;
}

std::string verdict(const Comparison& c, bool identical_run, bool explained) {
  if (identical_run) return "every recorded setpoint was replayed and equals the recorded one";
  if (explained)
    return "setpoints differ only after the first plan a deadline cut in flight (see deadline_cuts): the replay runs "
           "plans to the end, so what follows that plan differs; everything before it is identical";
  if (c.recorded == 0) return "the log holds no setpoint of the node: nothing was compared (the replayed frames are in --replay-out)";
  if (c.identical + c.different == 0)
    return "the replay sent none of the recorded setpoints: a log that is not the node's full input, or other node options";
  return "the replay left the flight's path with no deadline cut to explain it: a bug, or a log that is not the node's full input";
}

nlohmann::json replay_report(const char* board, const RecordedFlight& flight, const ReplayedNode& node,
                             const Comparison& c, const DeadlineCuts& d, bool identical_run, bool explained) {
  auto seconds = [](double s) { return rounded(s, 3); };
  nlohmann::json r = {
      {"board", board}, {"log", flight.log}, {"clock_origin_s", flight.origin_s}, {"start_s", seconds(flight.start_s)},
      {"end_s", seconds(flight.end_s)},
      {"node_restart_at_s", flight.restart_us >= 0 ? nlohmann::json(seconds(flight.node_time(flight.restart_us))) : nullptr},
      {"input_frames", flight.inputs.size()}, {"unparsed_lines", flight.unparsed}, {"plans", node.plans},
      {"mode", to_string(node.mode)},
      {"setpoints", {{"recorded", c.recorded}, {"replayed", c.identical + c.different + c.not_in_log},
                     {"identical", c.identical}, {"different", c.different}, {"not_in_log", c.not_in_log},
                     {"missing", c.missing}}},
      {"first_difference_s", c.first_difference >= 0 ? nlohmann::json(seconds(c.first_difference)) : nullptr},
      {"explained_by_deadline_cuts", !identical_run && explained}, {"differing", c.differing},
      {"deadline_cuts", d.cuts}, {"flight_plan_ms", d.plan_ms}, {"verdict", verdict(c, identical_run, explained)}};
  return r;
}

void write_text(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr || std::fputs(text.c_str(), f) < 0 || std::fclose(f) != 0)
    throw host::InputError(path + ": cannot write file: " + std::strerror(errno));
}

}  // namespace

// True when the vehicle's frames in the log carry MACs: a flight with a key.
bool sealed_log(const RecordedFlight& flight) {
  for (const CanFrame& f : flight.inputs) {
    const MessageDef* def = find_message(f.id);
    if (def == nullptr || !def->authenticated() || f.len != def->length) continue;
    const std::uint8_t* mac = f.data + def->signal_of(SignalRole::kMac)->start_byte;
    if (std::any_of(mac, mac + kMacBytes, [](std::uint8_t b) { return b != 0; })) return true;
  }
  return false;
}

int replay(const ReplayOptions& o, const char* board, NodeStorage& storage, Planner& planner, PathRefiner& refiner,
           const NodeParams& params) {
  const RecordedFlight flight = read_flight(o.log);
  if (!o.key && sealed_log(flight))
    throw host::InputError("--replay " + o.log + ": the flight's frames are authenticated: give its --key (the bus key file)");
  const ReplayedNode node = run_node(flight, o, storage, planner, refiner, params);
  // Compare what the node sent in flight with what it sends now.
  const Comparison c = compare_setpoints(flight, node.sent);
  const DeadlineCuts d = deadline_cuts(flight);
  const bool explained = explained_by_cuts(flight, c, d);
  const bool identical_run = c.recorded > 0 && c.different == 0 && c.not_in_log == 0 && c.missing == 0;
  const std::string json = replay_report(board, flight, node, c, d, identical_run, explained).dump(1) + "\n";
  if (!o.quiet) std::fputs(json.c_str(), stderr);
  if (!o.report.empty()) write_text(o.report, json);
  if (!o.out.empty()) {
    std::string text;
    char buf[192];
    for (const CanFrame& f : node.sent)
      if (host::format_candump_line(f, "replay", buf, sizeof buf) > 0) text += std::string(buf) + "\n";
    write_text(o.out, text);
  }
  return identical_run ? 0 : 1;
}

}  // namespace dqp::tools
