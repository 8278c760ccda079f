#pragma once
// One line of a candump log (`candump -L` / `-l`), both ways:
//   (1734280000.123456) vcan0 100##1DEADBEEF...   CAN FD, flags digit (1 = BRS)
//   (1734280000.123456) vcan0 123#0102            classic CAN
// The timestamp is kept as whole microseconds (what candump prints, from the
// kernel's receive time), so a log replays on exactly the time line the node
// saw. Allocation-free: string views in, a caller's buffer out.
#include <cstddef>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include <dqp/protocol/can_frame.hpp>

namespace dqp::host {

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

// The longest line of a candump log is under 200 bytes (a 20-digit timestamp,
// a 15-byte interface name, an extended id, 64 data bytes in hex).
inline constexpr std::size_t kMaxCandumpLineBytes = 512;

// The lines of a log from any stream, a file or standard input, in bounded
// memory and time: a line longer than kMaxCandumpLineBytes is consumed to its
// end and returned cut (it does not parse), and reading stops after
// `max_bytes` (then over_limit() is true: the input is refused, not cut).
class CandumpLineReader {
 public:
  explicit CandumpLineReader(std::istream& in, std::size_t max_bytes = kMaxCandumpFileBytes) : in_(in), max_bytes_(max_bytes) {}
  // The next non-empty line; false at the end of the input or the limit.
  bool next(std::string& line);
  long line_number() const { return line_number_; }
  bool over_limit() const { return over_limit_; }

 private:
  std::istream& in_;
  std::size_t max_bytes_;
  std::size_t bytes_ = 0;
  long line_number_ = 0;
  bool over_limit_ = false;
};

// A whole log file (a regular file of at most kMaxCandumpFileBytes), for the
// host tools (dqp-replay, dqp-sim draw-log); allocates, so not for the flight
// path. Error frames are left out, lines that do not parse after the first are
// skipped and counted in `unparsed`.
struct CandumpLog {
  std::vector<CanFrame> frames;
  long unparsed = 0;
};
// Throws InputError ("[OPTION ]PATH: reason") when the file cannot be read,
// its first line is not a candump line, or it holds no frame.
CandumpLog read_candump_file(const std::string& path, const std::string& option = "");

}  // namespace dqp::host
