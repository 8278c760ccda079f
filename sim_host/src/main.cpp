// dqp-sim: the host-side simulator and planning CLI.
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dqp-sim: host-side simulator for the dqp Dynamic Q-planning path planner"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  int exit_code = 0;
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
    std::fprintf(stderr, "dqp-sim: %s (try --help)\n", e.what());
    return 2;
  } catch (const dqp::InputError& e) {
    std::fprintf(stderr, "dqp-sim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dqp-sim: internal error: %s\n", e.what());
    return 3;
  }
  return exit_code;
}
