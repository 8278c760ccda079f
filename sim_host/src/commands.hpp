#pragma once
// The dqp-sim subcommands; each stores its exit status in exit_code.
#include <CLI/CLI.hpp>

namespace dqp::sim {

void register_plan(CLI::App& app, int& exit_code);
void register_fly(CLI::App& app, int& exit_code);

}  // namespace dqp::sim
