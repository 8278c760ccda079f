#include <dqp/tools/replay.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/host/candump.hpp>
#include <dqp/host/input_error.hpp>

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

bool is_node_output(std::uint32_t id) { return id == kSetpointId || id == kHeartbeatId || id == kPlannerStatusId; }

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

template <typename NodeTime>
void check_no_silence(const std::string& log, std::int64_t from_us, std::int64_t to_us, NodeTime node_time) {
  if (static_cast<double>(to_us - from_us) * 1e-6 <= kMaxNodeSilenceS) return;
  throw host::InputError("--replay " + log + ": the node sent nothing from " + fmt("%.3f", node_time(from_us)) + " s to " +
                   fmt("%.3f", node_time(to_us)) + " s (it sends a heartbeat every 0.1 s): not the whole log of a flight");
}

}  // namespace

int replay(const ReplayOptions& o, const char* board, NodeStorage& storage, Planner& planner, PathRefiner& refiner,
           const NodeParams& params) {
  LogPort port;
  struct Recorded {
    CanFrame frame;
    SetpointMsg msg;
  };
  // By node time, ms; in the order sent: a failsafe hold may go out in the
  // same millisecond as the grid's setpoint.
  std::map<long, std::vector<Recorded>> setpoints;
  std::vector<std::pair<double, PlannerStatus>> statuses;
  std::uint32_t origin_s = 0;
  double start_s = -1.0;
  std::int64_t end_us = std::numeric_limits<std::int64_t>::max(), restart_us = -1, last_us = 0;
  std::vector<CanFrame> frames, outputs;  // outputs: the node's recorded frames, decoded once the session is known
  long unparsed = 0;
  std::string read_error;
  if (!host::read_candump_file(o.log, frames, unparsed, read_error)) throw host::InputError("--replay " + read_error);
  for (const CanFrame& f : frames) {
    last_us = f.timestamp_us;
    if (!is_node_output(f.id)) {
      port.inputs.push_back(f);
      continue;
    }
    Heartbeat hb;
    if (f.id == kHeartbeatId && decode(f, hb) == Status::kOk) {
      if (start_s < 0) {
        origin_s = hb.clock_origin_s;
        start_s = hb.time_s;
        // The node stamps its heartbeat with its own time: one that disagrees
        // with when the bus saw it leaves nothing to line the replay up with.
        const double seen_s = static_cast<double>(f.timestamp_us) * 1e-6 - static_cast<double>(origin_s);
        if (std::abs(seen_s - start_s) > 1.0)
          throw host::InputError("--replay " + o.log + ": the node's first heartbeat says " + fmt("%.3f", start_s) +
                           " s of node time but was logged at " + fmt("%.3f", seen_s) +
                           " s after its clock origin: the log's timestamps or the heartbeat are broken");
      } else if (hb.clock_origin_s != origin_s && restart_us < 0) {
        restart_us = f.timestamp_us;  // another run of the node: replay the first
      }
    }
    outputs.push_back(f);
  }
  if (port.inputs.empty()) throw host::InputError("--replay " + o.log + ": no vehicle frames in the log");
  if (start_s < 0) {
    // No heartbeat: the node's start is taken to be the first frame's second.
    origin_s = static_cast<std::uint32_t>(port.inputs.front().timestamp_us / 1'000'000);
    start_s = static_cast<double>(port.inputs.front().timestamp_us % 1'000'000) * 1e-6;
  }
  if (restart_us >= 0) end_us = restart_us;
  end_us = std::min(end_us, last_us);
  const std::int64_t origin_us = static_cast<std::int64_t>(origin_s) * 1'000'000;
  auto node_time = [&](std::int64_t us) { return static_cast<double>(us - origin_us) * 1e-6; };
  std::int64_t last_output_us = -1;
  for (const CanFrame& f : outputs) {
    if (f.timestamp_us > end_us) break;
    SetpointMsg sp;
    PlannerStatus st;
    if (f.id == kSetpointId && decode(f, sp) == Status::kOk) setpoints[ms_key(sp.time_s)].push_back({f, sp});
    else if (f.id == kPlannerStatusId && decode(f, st) == Status::kOk) statuses.emplace_back(node_time(f.timestamp_us), st);
    check_no_silence(o.log, last_output_us < 0 ? origin_us + std::llround(start_s * 1e6) : last_output_us, f.timestamp_us,
                     node_time);
    last_output_us = f.timestamp_us;
  }
  // The replay ends with the node's last recorded frame: what the vehicle sent
  // after it has no recorded answer to compare with. A log of the vehicle's
  // frames alone is replayed whole (to see what the node would send), and
  // compares nothing.
  if (last_output_us >= 0) end_us = last_output_us;
  hal::CanVehicleLink link(port);
  link.set_time_origin_us(origin_us);
  ReplayExecutor executor;
  NodeLoop node;
  node.configure(storage, planner, refiner, executor, nullptr, params);
  node.set_clock_origin(origin_s);
  const double end_s = node_time(end_us);
  // The node loop steps through every output period from start to end.
  if (end_s - start_s > kMaxReplaySpanS)
    throw host::InputError("--replay " + o.log + ": the node's time in this log runs from " + fmt("%.0f", start_s) + " s to " +
                     fmt("%.0f", end_s) + " s, longer than a flight (" + fmt("%.0f", kMaxReplaySpanS / 3600) +
                     " h): its timestamps or clock origin are broken");
  double now = start_s;
  while (now <= end_s + 1e-6) {  // the last recorded output is due at end_s, give or take a rounding
    // The setpoint about to be computed: the flight's node had taken this many
    // plans by then. (Between setpoints the count stays what it was.)
    if (node.next_event_s() <= now + 1e-6)
      if (const auto it = setpoints.find(ms_key(node.next_event_s())); it != setpoints.end())
        executor.taken_by_now(it->second.front().msg.plans_taken);
    port.release_us = origin_us + std::llround(now * 1e6);
    port.now_us = port.release_us;
    link.pump(0);
    node.step(now, link);
    const double next_input = port.next < port.inputs.size() ? node_time(port.inputs[port.next].timestamp_us)
                                                             : std::numeric_limits<double>::infinity();
    now = std::max(now, std::min(next_input, node.next_event_s()));
    if (!std::isfinite(now)) break;
  }

  // Compare what the node sent in flight with what it sends now.
  long identical = 0, different = 0, not_in_log = 0;
  double first_difference = -1.0;
  std::vector<std::string> differing;
  std::set<long> differs_at;
  std::map<long, std::size_t> compared;  // per millisecond: how many of its recorded setpoints were compared
  for (const CanFrame& f : port.sent) {
    SetpointMsg sp;
    if (f.id != kSetpointId || decode(f, sp) != Status::kOk) continue;
    const long key = ms_key(sp.time_s);
    const auto found = setpoints.find(key);
    const std::size_t nth = compared[key]++;
    if (found == setpoints.end() || nth >= found->second.size()) {
      ++not_in_log;
      continue;
    }
    const Recorded* it = &found->second[nth];
    const bool same = it->frame.len == f.len && std::memcmp(it->frame.data, f.data, f.len) == 0;
    if (same) {
      ++identical;
      continue;
    }
    ++different;
    differs_at.insert(ms_key(sp.time_s));
    if (first_difference < 0) first_difference = sp.time_s;
    if (differing.size() < 5)
      differing.push_back(fmt("%.3f", sp.time_s) + " s (plans taken: flight " + std::to_string(it->msg.plans_taken) +
                          ", replay " + std::to_string(sp.plans_taken) + ")");
  }
  // Where a deadline cut a plan in flight, the replay (which runs every plan
  // to its end) cannot follow: those plans are named.
  // The first plan a deadline cut in flight, as the plans the node had taken
  // when its status reported the cut: every setpoint computed from it or a
  // later plan may differ, none before it may.
  std::vector<std::string> cut, plan_ms;
  std::uint16_t overruns = 0, plans_seen = 0;
  int first_cut_job = -1;
  for (const auto& [t, st] : statuses) {
    // The flight's plan times, as its status reported them (the newest plan's, every 200 ms).
    if (st.plans != plans_seen) plan_ms.push_back(fmt("%.1f", st.last_plan_ms));
    plans_seen = st.plans;
    if (st.deadline_overruns != overruns) {
      if (cut.size() < 10)
        cut.push_back(fmt("%.2f", t) + " s (plan " + std::to_string(st.plans) + ", " + std::to_string(st.last_episodes) + " episodes)");
      if (first_cut_job < 0) {
        auto it = setpoints.upper_bound(ms_key(t));
        first_cut_job = it == setpoints.begin() ? 0 : std::prev(it)->second.back().msg.plans_taken;
      }
    }
    overruns = st.deadline_overruns;
  }
  // Every recorded setpoint is compared: one the replay did not send is a difference too.
  bool explained = first_cut_job >= 0 && not_in_log == 0;
  long recorded = 0, missing = 0;
  for (const auto& [key, sent] : setpoints) {
    recorded += static_cast<long>(sent.size());
    const std::size_t matched = compared.count(key) ? std::min(compared[key], sent.size()) : 0;
    for (std::size_t k = 0; k < sent.size(); ++k) {
      missing += k >= matched;
      // A differing or missing setpoint from before the first cut plan was taken: not the deadline's doing.
      if ((differs_at.count(key) || k >= matched) && static_cast<int>(sent[k].msg.plans_taken) < first_cut_job) explained = false;
    }
  }
  const bool identical_run = recorded > 0 && different == 0 && not_in_log == 0 && missing == 0;
  std::string why;
  if (identical_run) why = "every recorded setpoint was replayed and equals the recorded one";
  else if (explained)
    why = "setpoints differ only after the first plan a deadline cut in flight (see deadline_cuts): the replay runs "
          "plans to the end, so what follows that plan differs; everything before it is identical";
  else if (recorded == 0)
    why = "the log holds no setpoint of the node: nothing was compared (the replayed frames are in --replay-out)";
  else if (identical + different == 0)
    why = "the replay sent none of the recorded setpoints: a log that is not the node's full input, or other node options";
  else why = "the replay left the flight's path with no deadline cut to explain it: a bug, or a log that is not the node's full input";
  char head[2048];
  std::snprintf(head, sizeof head,
                "{\"board\": \"%s\", \"log\": \"%s\", \"clock_origin_s\": %u, \"start_s\": %.3f, \"end_s\": %.3f, \"node_restart_at_s\": %s,\n"
                " \"input_frames\": %zu, \"unparsed_lines\": %ld, \"plans\": %u, \"mode\": \"%s\",\n"
                " \"setpoints\": {\"recorded\": %ld, \"replayed\": %ld, \"identical\": %ld, \"different\": %ld, \"not_in_log\": %ld, \"missing\": %ld},\n"
                " \"first_difference_s\": %s, \"explained_by_deadline_cuts\": %s,",
                board, o.log.c_str(), origin_s, start_s, end_s,
                restart_us >= 0 ? fmt("%.3f", node_time(restart_us)).c_str() : "null", port.inputs.size(), unparsed,
                executor.started(), to_string(node.mode()), recorded, identical + different + not_in_log, identical, different,
                not_in_log, missing, first_difference >= 0 ? fmt("%.3f", first_difference).c_str() : "null",
                identical_run ? "false" : (explained ? "true" : "false"));
  std::string json = head;
  auto list = [](const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", \"" : "\"") + v[i] + "\"";
    return s + "]";
  };
  std::string times = "[";
  for (std::size_t i = 0; i < plan_ms.size(); ++i) times += (i ? ", " : "") + plan_ms[i];
  json += " \"differing\": " + list(differing) + ", \"deadline_cuts\": " + list(cut) + ",\n \"flight_plan_ms\": " + times +
          "],\n \"verdict\": \"" + why + "\"}\n";
  if (!o.quiet) std::fputs(json.c_str(), stderr);
  auto write = [&](const std::string& path, const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (f == nullptr || std::fputs(text.c_str(), f) < 0 || std::fclose(f) != 0)
      throw host::InputError(path + ": cannot write file: " + std::strerror(errno));
  };
  if (!o.report.empty()) write(o.report, json);
  if (!o.out.empty()) {
    std::string text;
    char buf[192];
    for (const CanFrame& f : port.sent)
      if (host::format_candump_line(f, "replay", buf, sizeof buf) > 0) text += std::string(buf) + "\n";
    write(o.out, text);
  }
  return identical_run ? 0 : 1;
}

}  // namespace dqp::tools
