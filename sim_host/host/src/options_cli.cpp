#include <dqp/host/options_cli.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <tuple>

#include <dqp/host/input_error.hpp>

namespace dqp::host {

Vec3 parse_point(const std::string& text, const std::string& option) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    std::size_t used = 0;
    double d = 0;
    try {
      d = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || !std::isfinite(d))
      throw InputError(option + " '" + text + "': expected X,Y or X,Y,Z in metres");
    v.push_back(d);
  }
  if (!text.empty() && text.back() == ',') v.clear();
  if (v.size() != 2 && v.size() != 3) throw InputError(option + " '" + text + "': expected X,Y or X,Y,Z in metres");
  return {v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

CLI::Validator in_range(const Range& range, bool integer) {
  char text[64];
  range.format(text, sizeof text, integer);
  return CLI::Validator(
      [range, integer](std::string& value) -> std::string {
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(value, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        char why[160];
        if (used == 0 || used != value.size()) return "'" + value.substr(0, 40) + "' is not a number";
        if (!range.contains(v)) {
          char r[64];
          range.format(r, sizeof r, integer);
          std::snprintf(why, sizeof why, "%s is out of range %s", value.substr(0, 40).c_str(), r);
          return why;
        }
        return {};
      },
      text);
}

namespace {

// The five declaration methods of OptionParser, over CLI11.
struct Cli11Options {
  CLI::App& app;
  void number(const char* name, double& field, const char* help, const Range& range,
              const char* shown_default = nullptr) {
    CLI::Option* option = app.add_option(name, field, help);
    if (shown_default != nullptr) option->default_str(shown_default);
    else option->capture_default_str();
    option->check(in_range(range));
  }
  template <class Int>
  void integer(const char* name, Int& field, const char* help, const Range& range, const char* shown_default = nullptr) {
    CLI::Option* option = app.add_option(name, field, help);
    if (shown_default != nullptr) option->default_str(shown_default);
    else option->capture_default_str();
    option->check(in_range(range, true));
  }
  void integer(const char* name, std::uint64_t& field, const char* help) {
    app.add_option(name, field, help)->capture_default_str();
  }
  void flag(const char* name, bool& field, const char* help) { app.add_flag(name, field, help); }
  template <std::size_t N>
  void text(const char* name, FixedText<N>& field, const char* help) {
    app.add_option_function<std::string>(
           name,
           [&field, name](const std::string& v) {
             if (!field.assign(v.c_str()))
               throw CLI::ValidationError(name, "longer than " + std::to_string(N - 1) + " characters");
           },
           help)
        ->default_str(field.c_str());
  }
};

}  // namespace

void add_planner_options(CLI::App& cmd, PlannerOptions& o) {
  Cli11Options cli{cmd};
  declare_planner_options(cli, o);
}

void add_flight_options(CLI::App& cmd, FlightOptions& f) {
  Cli11Options cli{cmd};
  declare_flight_options(cli, f);
}

void add_node_setup_options(CLI::App& cmd, node::NodeSetupOptions& o) {
  Cli11Options cli{cmd};
  node::declare_node_setup_options(cli, o);
}

Planner& PlannerSetup::planner() { return external ? *external : set->select(spec); }

void configure_planners(const PlannerOptions& o, PlannerSetup& setup) {
  char why[256];
  if (!choose_planner(o, setup, why, sizeof why)) throw InputError(why);
  setup.set->q.params() = setup.q;
}

void check_flight_options(const FlightOptions& f) {
  char why[256];
  if (!flight_options_valid(f, why, sizeof why)) throw InputError(why);
}

std::vector<std::string> option_args(const PlannerOptions& o, const FlightOptions& f) {
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(15);  // the value as typed: 0.4, not 0.40000000000000002
    s << v;
    return s.str();
  };
  std::vector<std::string> a = {"--planner", o.planner.c_str(), "--resolution", num(o.resolution), "--seed", std::to_string(o.seed),
                                "--robot-radius", num(o.robot_radius), "--risk-zone", num(o.risk_zone), "--risk-weight",
                                num(o.risk_weight), "--max-episodes", std::to_string(o.max_episodes), "--speed",
                                num(f.speed), "--height", num(f.flight_height), "--margin", num(f.margin)};
  // 0 (no deadline) is what simulated time needs; the node then keeps its own default.
  if (f.plan_deadline_ms > 0) a.insert(a.end(), {"--plan-deadline-ms", num(f.plan_deadline_ms)});
  if (o.paper) a.push_back("--paper");
  for (const auto& [name, value] : {std::pair{"--q-init", &o.q_init}, {"--warm-start", &o.warm_start}, {"--episode-replay", &o.replay},
                                            {"--sweeping", &o.sweeping}, {"--risk-discount", &o.risk_discount},
                                            {"--prune-margin", &o.prune_margin},
                                            {"--extra-knots", &o.extra_knots}, {"--tighten", &o.tighten},
                                            {"--spline-repair", &o.spline_repair}, {"--spline", &o.spline}})
    if (!value->empty()) a.insert(a.end(), {name, value->c_str()});
  if (o.moves != 0) a.insert(a.end(), {"--moves", std::to_string(o.moves)});
  if (f.charge_plan_time) a.push_back("--charge-plan-time");
  return a;
}

std::string flight_options_changed(const FlightOptions& f) {
  const FlightOptions d;
  std::string out;
  char buf[64];
  for (const auto& [name, v, dv] : {std::tuple{"speed", f.speed, d.speed}, {"height", f.flight_height, d.flight_height},
                                    {"margin", f.margin, d.margin}, {"plan-deadline-ms", f.plan_deadline_ms, d.plan_deadline_ms}}) {
    if (v == dv) continue;
    std::snprintf(buf, sizeof buf, " %s=%g", name, v);
    out += buf;
  }
  if (f.charge_plan_time) out += " charge-plan-time";
  return out;
}

}  // namespace dqp::host
