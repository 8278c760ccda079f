#pragma once
// One line of a candump log (`candump -L` / `-l`), both ways:
//   (1734280000.123456) vcan0 100##1DEADBEEF...   CAN FD, flags digit (1 = BRS)
//   (1734280000.123456) vcan0 123#0102            classic CAN
// The timestamp is kept as whole microseconds (what candump prints, from the
// kernel's receive time), so a log replays on exactly the time line the node
// saw. Allocation-free: string views in, a caller's buffer out.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "dqp/protocol/can_frame.hpp"

namespace dqp::hal {

struct CandumpLine {
  CanFrame frame;               // timestamp_us set from the line
  std::string_view interface;   // points into the parsed line
  bool error_frame = false;     // the CAN_ERR_FLAG bit was set in the id
};

// Parses one line; on failure returns false and sets `why` to a short reason
// ("not a candump log line", "bad timestamp", "bad id", "bad data", ...).
bool parse_candump_line(std::string_view line, CandumpLine& out, const char*& why);

// Writes `frame` as a candump -L line (no newline) into `buf`; returns the
// length, or 0 when `buf` is too small (128 bytes always suffice for an
// interface name of up to 15 characters).
std::size_t format_candump_line(const CanFrame& frame, std::string_view interface, char* buf, std::size_t size);

// A log of 15 minutes of a busy bus (some 1,000 frames/s) is ~60 MB.
inline constexpr std::size_t kMaxCandumpFileBytes = 256u << 20;

// A whole log file (a regular file of at most kMaxCandumpFileBytes), for the host tools (dqp-node --replay, dqp-sim draw-log);
// allocates, so not for the flight path. Error frames are left out, lines that
// do not parse after the first are skipped and counted in `unparsed`. Returns
// false with `why` set when the file cannot be read, its first line is not a
// candump line, or it holds no frame.
bool read_candump_file(const std::string& path, std::vector<CanFrame>& frames, long& unparsed, std::string& why);

}  // namespace dqp::hal
