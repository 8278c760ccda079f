#include <dqp/host/options_cli.hpp>

#include <algorithm>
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

namespace {

// The value as typed: 0.4, not 0.40000000000000002.
std::string number_text(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

// The five declaration methods once more, writing each declared option with
// the value it holds: the options as a command line. Empty texts and unset
// flags are left out (they mean the default).
struct ArgsWriter {
  std::vector<std::string>& args;
  void number(const char* name, double& field, const char*, const Range&, const char* = nullptr) {
    args.insert(args.end(), {name, number_text(field)});
  }
  template <class Int>
  void integer(const char* name, Int& field, const char*, const Range&, const char* = nullptr) {
    args.insert(args.end(), {name, std::to_string(field)});
  }
  void integer(const char* name, std::uint64_t& field, const char*) { args.insert(args.end(), {name, std::to_string(field)}); }
  void flag(const char* name, bool& field, const char*) {
    if (field) args.push_back(name);
  }
  template <std::size_t N>
  void text(const char* name, FixedText<N>& field, const char*) {
    if (!field.empty()) args.insert(args.end(), {name, field.c_str()});
  }
};

}  // namespace

std::vector<std::string> option_args(const PlannerOptions& o, const FlightOptions& f) {
  std::vector<std::string> args;
  ArgsWriter writer{args};
  PlannerOptions planner = o;  // the declarations bind fields they could change
  FlightOptions flight = f;
  declare_planner_options(writer, planner);
  declare_flight_options(writer, flight);
  // 0 (no deadline) is what simulated time needs; the node then keeps its own default.
  const auto deadline = std::find(args.begin(), args.end(), "--plan-deadline-ms");
  if (f.plan_deadline_ms <= 0 && deadline != args.end()) args.erase(deadline, deadline + 2);
  return args;
}

std::string flight_options_changed(const FlightOptions& f) {
  const FlightOptions d;
  std::string out;
  char buf[64];
  for (const auto& [name, v, dv] : {std::tuple{"speed", f.speed, d.speed}, {"height", f.flight_height, d.flight_height},
                                    {"margin", f.margin, d.margin}, {"plan-deadline-ms", f.plan_deadline_ms, d.plan_deadline_ms},
                                    {"blocked-wait", f.blocked_wait_s, d.blocked_wait_s}, {"reflex-gap", f.reflex_gap, d.reflex_gap}}) {
    if (v == dv) continue;
    std::snprintf(buf, sizeof buf, " %s=%g", name, v);
    out += buf;
  }
  if (f.charge_plan_time) out += " charge-plan-time";
  return out;
}

}  // namespace dqp::host
