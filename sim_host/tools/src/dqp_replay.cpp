// dqp-replay: a flight's bus log through dqp-node's node loop, without a bus
// (dqp/tools/replay.hpp, docs/node.md "Replaying a flight"). A host tool: it
// takes the flight's node options (node-args.txt of a HIL run) with the same
// declarations and start-up as dqp-node, and may allocate.
#include <memory>
#include <string>

#include <dqp/board.hpp>
#include <dqp/hal/key_file.hpp>
#include <dqp/config/node_setup.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/host/input_file.hpp>
#include <dqp/host/options_cli.hpp>
#include <dqp/host/program.hpp>
#include <dqp/tools/replay.hpp>

namespace {

using namespace dqp;

struct ReplayCommand {
  node::NodeSetupOptions setup;
  std::string log, out, report, can, key;
  bool quiet = false, insecure = false;
  double clock_skew_ms = 100.0;
};

int run_replay(const ReplayCommand& c) {
  if (c.log.empty()) throw host::InputError("--replay LOG is required (try --help)");
  if (!c.can.empty()) throw host::InputError("a replay runs without a bus: leave out --can");
  if (!c.key.empty() && c.insecure) throw host::InputError("--key and --insecure: give one");
  tools::ReplayOptions o;
  if (!c.key.empty()) {
    protocol::BusKey key;
    char why[400];
    if (!hal::read_key_file(c.key.c_str(), "--key", key, why, sizeof why)) throw host::InputError(why);
    o.key = key;
  }
  o.clock_skew_ms = c.clock_skew_ms;
  // The outputs before the work: a replay's findings are never lost at its end.
  host::check_output_files({{"--replay-out", c.out}, {"--report", c.report}}, {c.log});
  if (c.setup.area.empty())
    throw host::InputError("--replay needs the flight's options too: --area and the planner options (node-args.txt of a HIL run)");
  auto storage = std::make_unique<NodeStorage>();
  auto planners = std::make_unique<PlannerSet>();
  NodeParams params;
  Planner* planner = nullptr;
  char prepare_why[320];
  if (!node::prepare(c.setup, *storage, *planners, planner, params, prepare_why, sizeof prepare_why))
    throw host::InputError(prepare_why);
  o.log = c.log;
  o.out = c.out;
  o.report = c.report;
  o.quiet = c.quiet;
  return tools::replay(o, board::kName, *storage, *planner, planners->refiner, params);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dqp-replay: feeds a flight's bus log (candump -L) through dqp-node's node loop at its recorded times, with the "
      "flight's node options, and compares the setpoints with the recorded ones (exit 0 identical, 1 different, 2 bad "
      "input).\n\nusage: dqp-replay --replay LOG --area X0,Y0,X1,Y1 [the flight's planner and flight options]"};
  ReplayCommand c;
  c.setup.flight.plan_deadline_ms = static_cast<double>(board::kPLAN_DEADLINE_MS);  // as dqp-node flew
  app.add_option("--replay", c.log, "the flight's candump -L log (the bus log of a HIL run)");
  host::add_node_setup_options(app, c.setup);
  app.add_option("--replay-out", c.out, "write the replayed node's frames here (candump -L)");
  app.add_option("--report", c.report, "write the replay's findings here (JSON)");
  app.add_flag("--quiet", c.quiet, "no summary on stderr");
  app.add_option("--key", c.key, "the flight's bus key file: inputs verified and setpoints sealed as in flight");
  app.add_flag("--insecure", c.insecure, "the flight had no key (dqp-node --insecure): the default without --key");
  app.add_option("--clock-skew-ms", c.clock_skew_ms, "the flight's --clock-skew-ms")->capture_default_str()->check(host::in_range(Range::closed(1, 60000)));
  app.add_option("--can", c.can, "(refused: a replay runs without a bus)");
  int exit_code = 0;
  app.callback([&] { exit_code = run_replay(c); });
  return dqp::host::run_program("dqp-replay", app, argc, argv, exit_code);
}
