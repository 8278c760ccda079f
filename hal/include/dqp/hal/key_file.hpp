#pragma once
// The bus key on disk (docs/can-protocol.md, "Keys"): a file of 64
// hexadecimal digits (the 32-byte key) and at most one newline, readable by
// its owner only. Both ends of the bus read the same file; dqp-can keygen
// writes one. Allocation-free (dqp-node reads its key before the bus opens).
#include <cstddef>

#include <dqp/protocol/authentication.hpp>

namespace dqp::hal {

// Reads the key at `path`. False, with one line in `why` ("OPTION PATH: ..."),
// when the file is missing or unreadable, not a regular file, readable or
// writable by group or others, or not exactly a key.
[[nodiscard]] bool read_key_file(const char* path, const char* option, protocol::BusKey& key, char* why, std::size_t n);

// Writes a new key from the OS's random source to a new file `path` (mode
// 0600; an existing file is never overwritten). False, with one line in `why`.
[[nodiscard]] bool write_new_key_file(const char* path, char* why, std::size_t n);

}  // namespace dqp::hal
