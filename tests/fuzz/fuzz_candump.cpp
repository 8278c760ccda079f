// libFuzzer target: candump log lines (`candump -L` / `-l`), as the host tools
// read them from a bus log (dqp-replay, dqp-can, dqp-sim draw-log). Every
// line that parses (but an error frame, which a CanFrame cannot hold) must
// format back to a line that parses to the same frame.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include <dqp/host/candump.hpp>
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dqp;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t at = 0;
  while (at <= text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    host::CandumpLine parsed;
    const char* why = "";
    if (!host::parse_candump_line(line, parsed, why)) {
      if (why == nullptr || *why == '\0') fuzz::broken("fuzz_candump", "a refusal without a reason");
      continue;
    }
    if (parsed.frame.len > CanFrame::kMaxData) fuzz::broken("fuzz_candump", "a frame longer than 64 bytes");
    if (parsed.error_frame) continue;  // a CanFrame has no error flag: the tools leave error frames out
    char buf[256];
    const std::size_t n = host::format_candump_line(parsed.frame, parsed.interface, buf, sizeof buf);
    if (n == 0) continue;  // an interface name too long to format: refused there, not a finding
    host::CandumpLine again;
    if (!host::parse_candump_line(std::string_view(buf, n), again, why))
      fuzz::broken("fuzz_candump", "a formatted line does not parse");
    if (again.frame.id != parsed.frame.id || again.frame.len != parsed.frame.len ||
        again.frame.timestamp_us != parsed.frame.timestamp_us || again.frame.flags != parsed.frame.flags ||
        std::memcmp(again.frame.data, parsed.frame.data, parsed.frame.len) != 0 || again.interface != parsed.interface)
      fuzz::broken("fuzz_candump", "parse, format, parse changed the frame");
  }
  return 0;
}
