#pragma once
// How every program here ends a run on the terminal: the one line that says
// why it stops (exit 2 for bad input), printed so that no byte of a hostile
// file or argument can garble the terminal, and the check that what it wrote
// to standard output arrived. Allocation-free (dqp-node uses it).
#include <cstdio>

namespace dqp::hal {

// "PROGRAM: TEXT[SUFFIX]\n" on stderr. Control bytes and bytes that are not
// well-formed UTF-8 are shown as '?'; the text is cut at 400 bytes.
void print_refusal(const char* program, const char* text, const char* suffix = "");

// Flushes stdout. 0 when everything written reached it; else prints
// "PROGRAM: cannot write to standard output (REASON)" and returns 2 (a full
// disk, a closed pipe: a lost result is never a success).
[[nodiscard]] int finish_stdout(const char* program);

}  // namespace dqp::hal
