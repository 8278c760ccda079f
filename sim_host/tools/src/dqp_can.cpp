// dqp-can: the dqp CAN protocol on the host. Prints the DBC and the
// documentation table from the protocol's one definition (core/protocol),
// decodes candump logs to JSON lines with the same codec the node uses, and
// measures a log (frames/s per message, bus load, setpoint gaps).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include <dqp/hal/key_file.hpp>
#include <dqp/host/candump.hpp>
#include <dqp/host/input_file.hpp>
#include <dqp/protocol/authentication.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/scan_transfer.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/host/program.hpp>

namespace {

using namespace dqp;
using namespace dqp::protocol;

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

// The expanded name of value k of signal s ("range07" for an array).
std::string signal_name(const SignalDef& s, int k) {
  if (s.repeat == 1) return s.name;
  char b[48];
  std::snprintf(b, sizeof b, "%s%02d", s.name, k);
  return b;
}

// "0 idle 1 flying" -> {{"0","idle"}, ...}
std::vector<std::pair<std::string, std::string>> value_names(const char* values) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(values ? values : "");
  std::string k, v;
  while (in >> k >> v) out.emplace_back(k, v);
  return out;
}

// Vector's frame-format enumeration: CAN FD frames are index 14.
constexpr const char* kFrameFormats =
    "\"StandardCAN\",\"ExtendedCAN\",\"reserved\",\"J1939PG\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
    "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"StandardCAN_FD\",\"ExtendedCAN_FD\"";

std::string make_dbc() {
  std::ostringstream o;
  o << "VERSION \"dqp 1\"\n\n\nNS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tBA_DEF_DEF_\n\nBS_:\n\nBU_: NODE VEHICLE\n\n";
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    o << "\nBO_ " << d.id << " " << d.name << ": " << int(d.length) << " " << d.sender << "\n";
    for (std::size_t i = 0; i < d.signal_count; ++i) {
      const SignalDef& s = d.signals[i];
      for (int k = 0; k < s.repeat; ++k)
        o << " SG_ " << signal_name(s, k) << " : " << (s.start_byte + k * s.bytes) * 8 << "|" << s.bytes * 8 << "@1"
          << (s.is_signed ? "-" : "+") << " (" << num(s.scale) << "," << num(s.offset) << ") [" << num(s.min) << "|"
          << num(s.max) << "] \"" << s.unit << "\" " << d.receiver << "\n";
    }
  }
  o << "\n\n";
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    o << "CM_ BO_ " << d.id << " \"" << d.comment << "\";\n";
    for (std::size_t i = 0; i < d.signal_count; ++i)
      for (int k = 0; k < d.signals[i].repeat; ++k)
        o << "CM_ SG_ " << d.id << " " << signal_name(d.signals[i], k) << " \"" << d.signals[i].comment << "\";\n";
  }
  o << "BA_DEF_ BO_ \"VFrameFormat\" ENUM " << kFrameFormats << ";\n";
  o << "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n";
  o << "BA_DEF_ \"BusType\" STRING ;\n";
  o << "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n";
  o << "BA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n";
  o << "BA_DEF_DEF_ \"BusType\" \"\";\n";
  o << "BA_ \"BusType\" \"CAN FD\";\n";
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    o << "BA_ \"VFrameFormat\" BO_ " << kMessages[m].id << " 14;\n";
    o << "BA_ \"GenMsgCycleTime\" BO_ " << kMessages[m].id << " " << kMessages[m].period_ms << ";\n";
  }
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    for (std::size_t i = 0; i < d.signal_count; ++i) {
      if (d.signals[i].values == nullptr) continue;
      o << "VAL_ " << d.id << " " << d.signals[i].name;
      for (const auto& [k, v] : value_names(d.signals[i].values)) o << " " << k << " \"" << v << "\"";
      o << " ;\n";
    }
  }
  return o.str();
}

std::string make_table() {
  std::ostringstream o;
  o << "| message | id | bytes | period | from -> to | signal | bytes at | type | scale | range | unit | meaning |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    char id[16];
    std::snprintf(id, sizeof id, "0x%03X", d.id);
    for (std::size_t i = 0; i < d.signal_count; ++i) {
      const SignalDef& s = d.signals[i];
      const bool first = i == 0;
      o << "| " << (first ? d.name : "") << " | " << (first ? id : "") << " | " << (first ? std::to_string(d.length) : "")
        << " | " << (first ? (d.period_ms ? std::to_string(d.period_ms) + " ms" : std::string("on event")) : "") << " | "
        << (first ? std::string(d.sender) + " -> " + d.receiver : "") << " | " << s.name
        << (s.repeat > 1 ? "00.." + signal_name(s, s.repeat - 1).substr(std::string(s.name).size()) : "") << " | "
        << int(s.start_byte);
      if (s.repeat > 1) o << "-" << s.start_byte + s.repeat * s.bytes - 1;
      o << " | " << (s.is_signed ? "int" : "uint") << s.bytes * 8 << (s.repeat > 1 ? " x " + std::to_string(s.repeat) : "")
        << " | " << num(s.scale) << " | " << num(s.min) << " .. " << num(s.max) << " | " << s.unit << " | " << s.comment;
      if (s.values) {
        o << " (";
        bool sep = false;
        for (const auto& [k, v] : value_names(s.values)) o << (sep ? ", " : "") << k << " " << v, sep = true;
        o << ")";
      }
      o << " |\n";
    }
  }
  return o.str();
}

// One line of a candump log, parsed by the HAL's candump codec (the one
// dqp-replay reads logs with).
struct LogFrame {
  double t = 0;
  std::string iface;
  CanFrame frame;
  bool error_frame = false;
};

bool parse_line(const std::string& line, LogFrame& out, std::string& why) {
  host::CandumpLine parsed;
  const char* reason = "";
  if (!host::parse_candump_line(line, parsed, reason)) {
    why = reason;
    return false;
  }
  out.t = static_cast<double>(parsed.frame.timestamp_us) * 1e-6;
  out.iface = std::string(parsed.interface);
  out.frame = parsed.frame;
  out.error_frame = parsed.error_frame;
  return true;
}

std::istream& open_input(const std::string& path, std::ifstream& file) {
  if (path.empty() || path == "-") return std::cin;  // a stream, read line by line
  host::check_input_file(path, host::kMaxCandumpFileBytes);
  file.open(path);
  if (!file) throw host::InputError(path + ": cannot read file");
  return file;
}

std::string input_name(const std::string& path) { return path.empty() || path == "-" ? "standard input" : path; }

// The input ended at its size limit: refused, not cut (a result of part of a log would look like the whole).
void refuse_over_limit(const host::CandumpLineReader& reader, const std::string& path) {
  if (reader.over_limit())
    throw host::InputError(input_name(path) + ": more than " + std::to_string(host::kMaxCandumpFileBytes >> 20) +
                     " MiB, the limit for a bus log (a busy bus for an hour)");
}

// --key: each authenticated frame checked as its receiver checks it, both
// directions, the log's first frame as the receivers' start.
struct LogVerifiers {
  std::optional<FrameVerifier> to_node, to_vehicle;
  long refused = 0;
  void check(const BusKey& key, const CanFrame& f, nlohmann::json& j) {
    if (!to_node) {
      to_node.emplace(key, Direction::kVehicleToNode, f.timestamp_us, 100'000);
      to_vehicle.emplace(key, Direction::kNodeToVehicle, f.timestamp_us, 100'000);
    }
    Verdict v = to_node->verify(f);
    if (v == Verdict::kNotChecked) v = to_vehicle->verify(f);
    j["auth"] = to_string(v);
    if (v != Verdict::kAuthentic && v != Verdict::kNotChecked) ++refused;
  }
};

BusKey read_key(const std::string& path) {
  BusKey key;
  char why[400];
  if (!hal::read_key_file(path.c_str(), "--key", key, why, sizeof why)) throw host::InputError(why);
  return key;
}

int keygen(const std::string& path) {
  char why[400];
  if (!hal::write_new_key_file(path.c_str(), why, sizeof why)) throw host::InputError(why);
  std::fprintf(stderr, "dqp-can: wrote a new bus key to %s (mode 600): give it to dqp-node and to the vehicle (--key)\n",
               path.c_str());
  return 0;
}

int decode_log(const std::string& path, const std::string& key_file) {
  const std::optional<BusKey> key = key_file.empty() ? std::nullopt : std::optional<BusKey>(read_key(key_file));
  LogVerifiers verifiers;
  std::ifstream file;
  std::istream& in = open_input(path, file);
  host::CandumpLineReader reader(in);
  std::string line;
  long n = 0, bad = 0, parsed = 0;
  while (reader.next(line)) {
    ++n;
    nlohmann::json j;
    LogFrame f;
    std::string why;
    if (!parse_line(line, f, why)) {
      j = {{"line", reader.line_number()}, {"error", why}};
      ++bad;
      std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
      continue;
    }
    ++parsed;
    char id[16];
    std::snprintf(id, sizeof id, "0x%03X", f.frame.id);
    j = {{"t", f.t}, {"iface", f.iface}, {"id", id}, {"len", f.frame.len}};
    const MessageDef* d = f.error_frame ? nullptr : find_message(f.frame.id);
    double values[kMaxValues];
    if (f.error_frame) {
      j["error"] = "error frame";
    } else if (d == nullptr) {
      j["error"] = "unknown id";
    } else if (unpack(*d, f.frame, values) != Status::kOk) {
      j["name"] = d->name;
      j["error"] = "does not decode (length or value out of range)";
    } else {
      j["name"] = d->name;
      nlohmann::json sig = nlohmann::json::object();
      std::size_t v = 0;
      for (std::size_t i = 0; i < d->signal_count; ++i)
        for (int k = 0; k < d->signals[i].repeat; ++k) sig[signal_name(d->signals[i], k)] = values[v++];
      j["signals"] = sig;
    }
    if (key && !f.error_frame) verifiers.check(*key, f.frame, j);
    if (j.contains("error")) ++bad;
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  }
  if (!std::cout) throw host::InputError("cannot write the output");
  refuse_over_limit(reader, path);
  if (n == 0) throw host::InputError(input_name(path) + ": empty, no candump line to decode");
  if (parsed == 0) throw host::InputError(input_name(path) + ": none of its " + std::to_string(n) + " lines is a candump line (candump -L or -l)");
  std::fprintf(stderr, "dqp-can: %ld frames, %ld not decoded", n, bad);
  if (key) std::fprintf(stderr, ", %ld refused by authentication", verifiers.refused);
  std::fprintf(stderr, "\n");
  return 0;
}

int log_stats(const std::string& path) {
  std::ifstream file;
  std::istream& in = open_input(path, file);
  std::string line, why;
  struct Count {
    long frames = 0;
    double busy = 0;
  };
  std::map<std::uint32_t, Count> counts;
  double first = -1, last = 0, last_setpoint = -1, gap = 0, busy = 0;
  long setpoints = 0, lines = 0, bad = 0, frames = 0;
  host::CandumpLineReader reader(in);
  while (reader.next(line)) {
    ++lines;
    LogFrame f;
    if (!parse_line(line, f, why)) {
      ++bad;
      continue;
    }
    // Rates and loads are per second of the log: a time line that goes back
    // has no duration to divide by.
    if (frames > 0 && f.t < last)
      throw host::InputError(input_name(path) + ": line " + std::to_string(reader.line_number()) + ": its time " + num(f.t) +
                       " s is before the previous frame's " + num(last) + " s; stats needs a log in time order");
    ++frames;
    if (first < 0) first = f.t;
    last = f.t;
    const double b = frame_time_s(f.frame, 1e6, 5e6);
    counts[f.frame.id].frames++;
    counts[f.frame.id].busy += b;
    busy += b;
    if (f.frame.id == kSetpointId) {
      if (last_setpoint >= 0) gap = std::max(gap, f.t - last_setpoint);
      last_setpoint = f.t;
      ++setpoints;
    }
  }
  refuse_over_limit(reader, path);
  if (frames == 0)
    throw host::InputError(input_name(path) + (lines == 0 ? ": empty" : ": none of its " + std::to_string(lines) + " lines is a candump line") +
                     "; stats needs a candump log");
  if (frames < 2 || last <= first)
    throw host::InputError(input_name(path) + ": " + std::to_string(frames) + (frames == 1 ? " frame" : " frames, all") +
                     " at " + num(first) + " s: stats needs frames at two times or more to measure rates");
  const double span = last - first;
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [id, c] : counts) {
    const MessageDef* d = find_message(id);
    char name[16];
    std::snprintf(name, sizeof name, "0x%03X", id);
    per[d ? d->name : name] = {{"frames", c.frames}, {"per_s", c.frames / span}, {"load_percent", 100.0 * c.busy / span}};
  }
  const nlohmann::json out = {{"duration_s", span},
                              {"lines", lines},
                              {"unparsed_lines", bad},
                              {"messages", per},
                              {"bus_load_percent", 100.0 * busy / span},
                              {"bit_rates", "1 Mbit/s nominal, 5 Mbit/s data (BRS); stuff bits not counted"},
                              {"setpoints", setpoints},
                              {"largest_setpoint_gap_ms", gap * 1e3}};
  std::cout << out.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  if (!std::cout) throw host::InputError("cannot write the output");
  return 0;
}

// One frame of every message at the bottom and the top of every signal's
// range, and one real scan: a log for the DBC test that needs no bus.
int example_log() {
  std::int64_t t_us = 1'000'000;
  auto print = [&](CanFrame f) {
    f.timestamp_us = t_us;
    char line[192];
    host::format_candump_line(f, "vcan0", line, sizeof line);
    std::printf("%s\n", line);
    t_us += 1000;
  };
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    for (int end = 0; end < 3; ++end) {
      double values[kMaxValues];
      std::size_t v = 0;
      for (std::size_t i = 0; i < d.signal_count; ++i)
        for (int k = 0; k < d.signals[i].repeat; ++k) {
          const SignalDef& s = d.signals[i];
          values[v++] = end == 0 ? s.min : end == 1 ? s.max : std::round((s.min + (s.max - s.min) * 0.37) / s.scale) * s.scale;
        }
      CanFrame f;
      if (pack(d, values, f) != Status::kOk) throw std::logic_error(std::string("cannot pack ") + d.name + " at its range");
      print(f);
    }
  }
  auto scan = std::make_unique<Scan>();
  scan->beams = 100;
  scan->origin = Vec3(12.5, -3.25, 3.2);
  scan->angle_min = -M_PI;
  scan->angle_increment = 2 * M_PI / 100;
  scan->range_max = 10;
  for (int i = 0; i < 100; ++i) scan->ranges[i] = static_cast<float>(0.5 + 0.093 * i);
  CanFrame frames[kMaxScanFrames];
  std::size_t n = 0;
  if (scan_to_frames(*scan, 7, frames, kMaxScanFrames, n) != Status::kOk) throw std::logic_error("cannot segment a scan");
  for (std::size_t i = 0; i < n; ++i) print(frames[i]);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dqp-can: the dqp CAN FD protocol on the host (docs/can-protocol.md)"};
  app.require_subcommand(1);
  std::string file, key;
  int code = 0;
  auto* dec = app.add_subcommand("decode", "candump log (-l or -L format) to JSON lines, one per frame, with dqp's codec");
  dec->add_option("file", file, "log file, or - for standard input")->capture_default_str();
  dec->add_option("--key", key, "the bus key file: verify each authenticated frame and mark it (\"auth\")");
  dec->callback([&] { code = decode_log(file, key); });
  auto* gen = app.add_subcommand("keygen", "write a new random bus key to a new file (mode 600)");
  gen->add_option("file", file, "the key file to create")->required();
  gen->callback([&] { code = keygen(file); });
  auto* st = app.add_subcommand("stats", "frames/s per message, bus load and the largest setpoint gap of a candump log (JSON)");
  st->add_option("file", file, "log file, or - for standard input");
  st->callback([&] { code = log_stats(file); });
  app.add_subcommand("dbc", "print the DBC of the protocol (docs/dqp.dbc)")->callback([] { std::fputs(make_dbc().c_str(), stdout); });
  app.add_subcommand("table", "print the message table of docs/can-protocol.md")->callback([] { std::fputs(make_table().c_str(), stdout); });
  app.add_subcommand("example-log", "print a candump log with every message at its range limits and one scan")
      ->callback([&] { code = example_log(); });
  return dqp::host::run_program("dqp-can", app, argc, argv, code);
}
