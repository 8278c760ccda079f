// dqp-sim: the host-side simulator and planning CLI.
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "cli_report.hpp"
#include "error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dqp-sim: host-side simulator for the dqp Dynamic Q-planning path planner"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  int exit_code = 0;
  dqp::sim::set_command_line(argc, argv);
  dqp::sim::register_plan(app, exit_code);
  dqp::sim::register_fly(app, exit_code);
  dqp::sim::register_bench(app, exit_code);
  dqp::sim::register_draw_log(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    dqp::print_refusal("dqp-sim", e.what(), " (try --help)");
    return 2;
  } catch (const dqp::InputError& e) {
    dqp::print_refusal("dqp-sim", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    // Every input is held to a size limit before it is read: running out of
    // memory here is the machine's limit, not bad input.
    dqp::print_refusal("dqp-sim", "out of memory");
    return 3;
  } catch (const std::exception& e) {
    dqp::print_refusal("dqp-sim: internal error", e.what());
    return 3;
  }
  const int output = dqp::finish_stdout("dqp-sim");
  return output != 0 ? output : exit_code;
}
