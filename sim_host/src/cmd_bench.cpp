// dqp-sim bench: the same plan or mission over many seeds, one summary line.
// The numbers in docs/results.md come from this command.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "commands.hpp"
#include "error.hpp"
#include "outputs.hpp"

namespace dqp::sim {

namespace {

struct BenchArgs {
  std::string mode = "plan";
  int seeds = 20;
  std::uint64_t first_seed = 1;
  double reference = 0.0;
  std::string json;
  bool quiet = false;
  PlanArgs plan;
  FlyArgs fly;
};

constexpr Range kSeedsRange = Range::closed(1, 100000);
constexpr Range kReferenceRange = Range::closed(0, 1e6);

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double mean(const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
double min_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

int run_bench(BenchArgs a) {
  if (a.mode != "plan" && a.mode != "fly") throw InputError("--mode must be plan or fly");
  char why[160];
  if (!kSeedsRange.contains(a.seeds) && !refuse_out_of_range("--seeds", a.seeds, kSeedsRange, true, why, sizeof why))
    throw InputError(why);
  if (!kReferenceRange.contains(a.reference) &&
      !refuse_out_of_range("--reference", a.reference, kReferenceRange, false, why, sizeof why))
    throw InputError(why);
  check_writable(a.json);
  const bool fly = a.mode == "fly";
  const std::string world = fly ? a.fly.world : a.plan.world;
  PlannerOptions& po = fly ? a.fly.planner : a.plan.planner;
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  std::vector<double> lengths, plan_ms, plan_ms_max, episodes, replans, clearance;
  int successes = 0, collisions = 0, fallbacks = 0;
  nlohmann::json runs = nlohmann::json::array();
  for (int i = 0; i < a.seeds; ++i) {
    po.seed = a.first_seed + static_cast<std::uint64_t>(i);
    nlohmann::json r;
    const int code = fly ? run_fly(a.fly, r, false) : run_plan(a.plan, r, false);
    r["exit_code"] = code;
    const bool ok = code == 0;
    successes += ok;
    if (fly) {
      collisions += r["collisions"].get<int>();
      plan_ms.push_back(r["plan_ms"]["mean"].get<double>());
      plan_ms_max.push_back(r["plan_ms"]["max"].get<double>());
      replans.push_back(r["replans"].get<int>());
      if (ok) {
        lengths.push_back(r["flown_length_m"].get<double>());
        clearance.push_back(r["min_clearance_m"].get<double>());
      }
    } else {
      plan_ms.push_back(r["plan_ms"].get<double>());
      episodes.push_back(r["episodes"].get<int>());
      if (ok) {
        lengths.push_back(r["path_length_m"].get<double>());
        clearance.push_back(r["min_clearance_m"].get<double>());
        fallbacks += r["from_best_episode"].get<bool>();
      }
    }
    r.erase("rewards");  // bulky; one plan's report has them
    runs.push_back(r);
    if (tty) std::fprintf(stderr, "\rseed %d/%d ...", i + 1, a.seeds);
  }
  if (tty) std::fprintf(stderr, "\r%*s\r", 30, "");
  const double worst = max_of(lengths);
  // What this run changed from the defaults (Q-learning mode, vehicle, sensor).
  std::string changed;
  if (po.paper) changed += " paper";
  if (!po.q_init.empty()) changed += std::string(" q-init=") + po.q_init.c_str();
  if (!po.warm_start.empty()) changed += std::string(" warm-start=") + po.warm_start.c_str();
  if (!po.replay.empty()) changed += std::string(" replay=") + po.replay.c_str();
  if (po.moves != 0) changed += " moves=" + std::to_string(po.moves);
  if (fly) changed += vehicle_options_changed(a.fly);
  std::printf("%s %s %s%s res=%.2f: success %d/%d", a.mode.c_str(), world.c_str(), po.planner.c_str(), changed.c_str(),
              po.resolution, successes, a.seeds);
  if (!lengths.empty()) {
    std::printf(", length mean %.2f best %.2f worst %.2f m", mean(lengths), min_of(lengths), worst);
    if (a.reference > 0) std::printf(" (worst %+.1f%% of %.2f)", (worst / a.reference - 1.0) * 100.0, a.reference);
  }
  if (fly) {
    std::printf(", plan ms mean-of-means %.1f max %.1f, replans mean %.1f, collisions %d", mean(plan_ms), max_of(plan_ms_max),
                mean(replans), collisions);
  } else {
    std::printf(", plan ms median %.1f max %.1f, episodes mean %.0f", median(plan_ms), max_of(plan_ms), mean(episodes));
    if (fallbacks > 0) std::printf(", best-episode paths %d", fallbacks);
  }
  if (!clearance.empty()) std::printf(", min clearance %.2f m", min_of(clearance));
  std::printf("\n");
  if (!a.json.empty()) {
    nlohmann::json doc;
    doc["mode"] = a.mode;
    doc["world"] = world;
    doc["planner"] = po.planner.c_str();
    doc["resolution"] = po.resolution;
    doc["seeds"] = a.seeds;
    doc["first_seed"] = a.first_seed;
    doc["successes"] = successes;
    doc["length_m"] = {{"mean", mean(lengths)}, {"best", min_of(lengths)}, {"worst", worst}};
    doc["plan_ms"] = {{"median", median(plan_ms)}, {"mean", mean(plan_ms)}, {"max", fly ? max_of(plan_ms_max) : max_of(plan_ms)}};
    doc["runs"] = runs;
    write_json(a.json, doc);
  }
  return 0;
}

}  // namespace

void register_bench(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<BenchArgs>();
  args->fly.planner.resolution = 0.5;
  args->fly.quiet = true;
  CLI::App* cmd = app.add_subcommand("bench", "run plan or fly over many seeds and summarise (success, length, time)");
  cmd->add_option("--mode", args->mode, "plan (known map) or fly (unknown world)")->capture_default_str();
  cmd->add_option("--seeds", args->seeds, "number of seeds")->capture_default_str()->check(in_range(kSeedsRange, true));
  cmd->add_option("--first-seed", args->first_seed, "first seed")->capture_default_str();
  cmd->add_option("--reference", args->reference, "shortest length to compare the worst length with, m (0: none)")
      ->check(in_range(kReferenceRange));
  cmd->add_option("--json", args->json, "write every run's report and the summary (JSON)");
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  // The options of plan and fly, applied to whichever --mode runs.
  auto world = [args](const std::string& w) { args->plan.world = args->fly.world = w; };
  auto start = [args](const std::string& s) { args->plan.start = args->fly.start = s; };
  auto goal = [args](const std::string& g) { args->plan.goal = args->fly.goal = g; };
  cmd->add_option_function<std::string>("--world", world, "indoor, outdoor, or a map file")->default_str("indoor");
  cmd->add_option_function<std::string>("--start", start, "start X,Y");
  cmd->add_option_function<std::string>("--goal", goal, "goal X,Y");
  PlannerOptions* shared = &args->plan.planner;
  add_planner_options(*cmd, *shared);
  add_vehicle_options(*cmd, args->fly);  // used by --mode fly
  auto* resolution_given = cmd->get_option("--resolution");
  cmd->callback([args, &exit_code, resolution_given]() {
    // One set of planner options on the command line serves both modes; fly's
    // default resolution (0.5 m) applies unless --resolution was given.
    const double fly_res = args->fly.planner.resolution;
    args->fly.planner = args->plan.planner;
    if (resolution_given->count() == 0) args->fly.planner.resolution = fly_res;
    exit_code = run_bench(*args);
  });
}

}  // namespace dqp::sim
