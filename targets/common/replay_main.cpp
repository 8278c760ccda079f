// dqp-replay: a flight's bus log through dqp-node's node loop, without a bus
// (replay.hpp, docs/node.md "Replaying a flight"). A host tool: it takes the
// flight's node options (node-args.txt of a HIL run) with the same
// declarations and start-up as dqp-node, and may allocate.
#include <cstdio>
#include <exception>
#include <memory>

#include "cli_report.hpp"
#include "dqp/board.hpp"
#include "dqp/hal/input_file.hpp"
#include "input_error.hpp"
#include "node_setup.hpp"
#include "option_parser.hpp"
#include "replay.hpp"

int main(int argc, char** argv) {
  using namespace dqp;
  using namespace dqp::node;
  NodeSetupOptions setup;
  setup.flight.plan_deadline_ms = static_cast<double>(board::kPLAN_DEADLINE_MS);  // as dqp-node flew
  FixedText<512> log, out, report;
  FixedText<32> can;
  bool quiet = false;
  OptionParser cmd;
  cmd.text("--replay", log, "the flight's candump -L log (the bus log of a HIL run)");
  declare_node_setup_options(cmd, setup);
  cmd.text("--replay-out", out, "write the replayed node's frames here (candump -L)");
  cmd.text("--report", report, "write the replay's findings here (JSON)");
  cmd.flag("--quiet", quiet, "no summary on stderr");
  cmd.text("--can", can, "(refused: a replay runs without a bus)");
  char why[320];
  switch (cmd.parse(argc, argv, why, sizeof why)) {
    case OptionParser::Result::kHelp:
      cmd.print_help(stdout,
                     "dqp-replay: feeds a flight's bus log (candump -L) through dqp-node's node loop at its recorded "
                     "times, with the flight's node options, and compares the setpoints with the recorded ones (exit 0 "
                     "identical, 1 different, 2 bad input).\n\nusage: dqp-replay --replay LOG --area X0,Y0,X1,Y1 "
                     "[the flight's planner and flight options]");
      return finish_stdout("dqp-replay");
    case OptionParser::Result::kError: print_refusal("dqp-replay", why, " (try --help)"); return 2;
    case OptionParser::Result::kOk: break;
  }
  auto refuse = [](const char* text) {
    print_refusal("dqp-replay", text);
    return 2;
  };
  if (log.empty()) return refuse("--replay LOG is required (try --help)");
  if (!can.empty()) return refuse("a replay runs without a bus: leave out --can");
  // The outputs before the work: a replay's findings are never lost at its end.
  std::string output_why;
  if (!hal::check_output_files({{"--replay-out", out.c_str()}, {"--report", report.c_str()}}, {log.c_str()}, output_why))
    return refuse(output_why.c_str());
  if (setup.area.empty())
    return refuse("--replay needs the flight's options too: --area and the planner options (node-args.txt of a HIL run)");
  auto storage = std::make_unique<NodeStorage>();
  auto planners = std::make_unique<PlannerSet>();
  NodeParams params;
  Planner* planner = nullptr;
  if (!prepare(setup, *storage, *planners, planner, params, why, sizeof why)) return refuse(why);
  ReplayOptions o;
  o.log = log.c_str();
  o.out = out.c_str();
  o.report = report.c_str();
  o.quiet = quiet;
  try {
    return replay(o, board::kName, *storage, *planner, planners->refiner, params);
  } catch (const InputError& e) {
    return refuse(e.what());
  } catch (const std::exception& e) {
    print_refusal("dqp-replay: internal error", e.what());
    return 3;
  }
}
