#include <dqp/host/candump.hpp>
#include <dqp/host/input_file.hpp>

#include <cstdint>
#include <cstdio>
#include <fstream>

#include <dqp/host/input_error.hpp>

namespace dqp::host {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The next space-separated field of `s`, which advances past it.
std::string_view field(std::string_view& s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  std::size_t n = 0;
  while (n < s.size() && s[n] != ' ' && s[n] != '\t' && s[n] != '\r' && s[n] != '\n') ++n;
  const std::string_view f = s.substr(0, n);
  s.remove_prefix(n);
  return f;
}

bool digits(std::string_view s, std::int64_t& value, std::size_t max_digits) {
  if (s.empty() || s.size() > max_digits) return false;
  value = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  return true;
}

// Each part of a line: nullptr when it is well formed, else why not.

// A Linux interface name: 1..15 printable bytes (IFNAMSIZ), no spaces.
const char* interface_problem(std::string_view name) {
  if (name.size() > 15) return "bad interface name (more than 15 characters)";
  for (const char c : name)
    if (static_cast<unsigned char>(c) <= 0x20 || static_cast<unsigned char>(c) >= 0x7F) return "bad interface name (not printable)";
  return nullptr;
}

// "(SECONDS.MICROSECONDS)": six digits after the point, as candump writes them (up to six taken).
const char* parse_timestamp(std::string_view stamp, std::int64_t& us) {
  const std::string_view t = stamp.substr(1, stamp.size() - 2);
  const std::size_t dot = t.find('.');
  std::int64_t sec = 0, usec = 0;
  if (dot == std::string_view::npos || !digits(t.substr(0, dot), sec, 12) || !digits(t.substr(dot + 1), usec, 6))
    return "bad timestamp (expected (SECONDS.MICROSECONDS))";
  for (std::size_t d = t.size() - dot - 1; d < 6; ++d) usec *= 10;  // fewer than six digits: a hand-written log
  us = sec * 1'000'000 + usec;
  return nullptr;
}

// The identifier before the '#' at `hash`: 3 hex digits (standard) or 8 (extended, with the error flag).
const char* parse_id(std::string_view id_text, CandumpLine& out) {
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return "bad id";
    id = id << 4 | static_cast<std::uint32_t>(v);
  }
  const bool extended = id_text.size() == 8;
  out.error_frame = (id & 0x20000000u) != 0;
  out.frame.id = id & (extended ? 0x1FFFFFFFu : 0x7FFu);
  if (extended) out.frame.flags |= CanFrame::kExtended;
  return nullptr;
}

// After "ID#": "DATA" (classic), "#F DATA" (CAN FD with flags F); remote frames are refused.
const char* parse_data(std::string_view data, CanFrame& frame) {
  if (!data.empty() && data.front() == '#') {
    const int flags = data.size() >= 2 ? hex_value(data[1]) : -1;
    if (flags < 0) return "bad CAN FD flags";
    frame.flags |= CanFrame::kFd;
    if (flags & 1) frame.flags |= CanFrame::kBitRateSwitch;
    data.remove_prefix(2);
  } else if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    return "remote frame";
  }
  std::size_t len = 0;
  int high = -1;
  for (char c : data) {
    if (c == '.') continue;
    const int v = hex_value(c);
    if (v < 0) return "bad data";
    if (high < 0) {
      high = v;
      continue;
    }
    if (len == CanFrame::kMaxData) return "more than 64 data bytes";
    frame.data[len++] = static_cast<std::uint8_t>(high << 4 | v);
    high = -1;
  }
  if (high >= 0 || !valid_fd_length(static_cast<unsigned>(len)) || (!frame.fd() && len > 8)) return "bad data length";
  frame.len = static_cast<std::uint8_t>(len);
  return nullptr;
}

}  // namespace

bool parse_candump_line(std::string_view line, CandumpLine& out, const char*& why) {
  out = CandumpLine{};
  std::string_view rest = line;
  const std::string_view stamp = field(rest);
  out.interface = field(rest);
  std::string_view body = field(rest);
  if (stamp.size() < 3 || stamp.front() != '(' || stamp.back() != ')' || out.interface.empty() || body.empty()) {
    why = "not a candump log line";
    return false;
  }
  const std::size_t hash = body.find('#');
  const char* problem = interface_problem(out.interface);
  if (problem == nullptr) problem = parse_timestamp(stamp, out.frame.timestamp_us);
  if (problem == nullptr && (hash == std::string_view::npos || (hash != 3 && hash != 8)))
    problem = "no ID#DATA (3 or 8 hex digits of id)";
  if (problem == nullptr) problem = parse_id(body.substr(0, hash), out);
  if (problem == nullptr) problem = parse_data(body.substr(hash + 1), out.frame);
  if (problem != nullptr) why = problem;
  return problem == nullptr;
}

std::size_t format_candump_line(const CanFrame& f, std::string_view interface, char* buf, std::size_t size) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const std::int64_t sec = f.timestamp_us / 1'000'000, usec = f.timestamp_us % 1'000'000;
  int n = std::snprintf(buf, size, "(%lld.%06lld) %.*s ", static_cast<long long>(sec), static_cast<long long>(usec),
                        static_cast<int>(interface.size()), interface.data());
  if (n < 0 || static_cast<std::size_t>(n) >= size) return 0;
  std::size_t at = static_cast<std::size_t>(n);
  const bool extended = (f.flags & CanFrame::kExtended) != 0;
  const int m = std::snprintf(buf + at, size - at, extended ? "%08X" : "%03X", static_cast<unsigned>(f.id));
  if (m < 0 || at + static_cast<std::size_t>(m) >= size) return 0;
  at += static_cast<std::size_t>(m);
  const std::size_t need = 3 + 2u * f.len;
  if (at + need >= size) return 0;
  buf[at++] = '#';
  if (f.fd()) {
    buf[at++] = '#';
    buf[at++] = kHex[(f.flags & CanFrame::kBitRateSwitch) ? 1 : 0];
  }
  for (std::size_t i = 0; i < f.len && i < CanFrame::kMaxData; ++i) {
    buf[at++] = kHex[f.data[i] >> 4];
    buf[at++] = kHex[f.data[i] & 15];
  }
  buf[at] = '\0';
  return at;
}

bool CandumpLineReader::next(std::string& line) {
  char buf[kMaxCandumpLineBytes + 1];
  while (!over_limit_ && in_.good()) {
    in_.getline(buf, sizeof buf);
    std::size_t consumed = static_cast<std::size_t>(in_.gcount());
    const bool too_long = in_.fail() && !in_.eof() && consumed == sizeof buf - 1;
    if (!too_long && consumed == 0 && in_.fail()) break;  // nothing left
    std::size_t stored = consumed;
    if (too_long) {  // longer than any candump line: skip its rest, up to the limit
      in_.clear();
      in_.ignore(static_cast<std::streamsize>(max_bytes_ - std::min(max_bytes_, bytes_ + consumed)) + 1, '\n');
      consumed += static_cast<std::size_t>(in_.gcount());
    } else if (!in_.eof()) {
      stored = consumed - 1;  // the newline was consumed, not stored
    }
    bytes_ += consumed;
    if (bytes_ > max_bytes_) {
      over_limit_ = true;
      break;
    }
    ++line_number_;
    line.assign(buf, stored);
    if (!line.empty()) return true;
  }
  return false;
}

CandumpLog read_candump_file(const std::string& path, const std::string& option) {
  const std::string name = option.empty() ? path : option + " " + path;
  check_input_file(path, kMaxCandumpFileBytes, option);
  std::ifstream in(path);
  if (!in) throw InputError(name + ": cannot read file");
  CandumpLog log;
  std::string line;
  CandumpLineReader reader(in);
  while (reader.next(line)) {
    CandumpLine l;
    const char* reason = "";
    if (!parse_candump_line(line, l, reason)) {
      if (reader.line_number() == 1) throw InputError(name + ": line 1: " + reason + " (a candump -L log is expected)");
      ++log.unparsed;
      continue;
    }
    if (!l.error_frame) log.frames.push_back(l.frame);
  }
  if (reader.over_limit())
    throw InputError(name + ": grew past the limit of " + std::to_string(kMaxCandumpFileBytes) + " bytes while being read");
  if (log.frames.empty()) throw InputError(name + ": no frames");
  return log;
}

}  // namespace dqp::host
