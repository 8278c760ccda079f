#pragma once
// How every host program (dqp-sim, dqp-can, dqp-replay) turns its work into
// an exit code: the one place where an exception becomes one line on stderr.
// 0 done, what the work set in `exit_code` otherwise (1: a result that differs),
// 2 bad input (a command line CLI11 refuses, or InputError), 3 out of memory
// or an internal error; standard output is flushed and checked last (a lost
// result is never a success).
#include <CLI/CLI.hpp>

namespace dqp::host {

// Parses argv into `app`, whose callbacks do the work and may set
// `exit_code`.
[[nodiscard]] int run_program(const char* program, CLI::App& app, int argc, char** argv, const int& exit_code);

}  // namespace dqp::host
