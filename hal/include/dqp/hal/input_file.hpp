#pragma once
// Whether a path names a file a host tool may read whole: it exists, is a
// regular file (a FIFO would block, a device such as /dev/zero never ends, a
// directory has no bytes) and is at most `max_bytes` long. Checked before the
// file is opened. Host tools only (allocates its message).
#include <cstddef>
#include <string>

namespace dqp::hal {

// True with `size` set, or false with `why` = "PATH: reason".
bool check_input_file(const std::string& path, std::size_t max_bytes, std::size_t& size, std::string& why);

}  // namespace dqp::hal
