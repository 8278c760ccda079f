// dqp-sim: the host-side simulator and planning CLI.
#include <dqp/sim/commands.hpp>
#include <dqp/host/program.hpp>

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
  return dqp::host::run_program("dqp-sim", app, argc, argv, exit_code);
}
