// dqp-sim bench: the same plan or mission over many seeds, for one planner or
// a list, one summary line each; spread over worker processes. The numbers in
// docs/results.md come from this command.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

#include <dqp/sim/bench_shards.hpp>
#include <dqp/sim/commands.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/map_io.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/sim/plan_instructions.hpp>
#include <dqp/sim/sim_planners.hpp>
#include <dqp/sim/svg.hpp>

namespace dqp::sim {

namespace {

struct BenchArgs {
  std::string mode = "plan";
  std::string planners;  // comma separated; empty: --planner
  int jobs = 0;          // worker processes; 0: one per core
  std::string markdown;  // a table of the summaries
  std::string svg;       // the distributions of length and plan time, per planner
  std::string shard;     // "i/K": this process runs the seeds whose index is i-1 modulo K
  std::vector<std::string> merge;  // shard results (--json) to summarise instead of running
  std::string merged_options;      // what the merged shards' runs changed from the defaults
  int seeds = 20;
  std::uint64_t first_seed = 1;
  double reference = 0.0;
  std::string json;
  bool quiet = false;
  bool efficiency = false;  // plan mode, Q-learning planners: PlanArgs::efficiency
  int instructions = 0;     // the first this many seeds of each planner also counted under callgrind
  PlanArgs plan;
  FlyArgs fly;
  // Every option's value but where the results go and how the work is
  // spread: what a campaign's shards must agree on to be merged.
  nlohmann::json config = nlohmann::json::object();
};

// The options that do not change a run's result.
bool spreads_or_stores(const std::string& key) {
  for (const char* k : {"shard", "merge", "json", "out", "markdown", "svg", "jobs", "quiet", "help"})
    if (key == k) return true;
  return false;
}

// CLI11's view of every option ("name=value" lines, defaults included) as an object.
nlohmann::json campaign_config(const CLI::App& cmd) {
  nlohmann::json config = nlohmann::json::object();
  std::istringstream lines(cmd.config_to_str(true, false));
  for (std::string line; std::getline(lines, line);) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq);
    if (!spreads_or_stores(key)) config[key] = line.substr(eq + 1);
  }
  return config;
}

constexpr Range kSeedsRange = Range::closed(1, 100000);
constexpr Range kJobsRange = Range::closed(0, 256);
constexpr Range kReferenceRange = Range::closed(0, 1e6);
constexpr Range kInstructionsRange = Range::closed(0, 1000);

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double mean(const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
double min_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double sq = 0.0;
  for (double x : v) sq += (x - m) * (x - m);
  return std::sqrt(sq / static_cast<double>(v.size() - 1));
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// The process's peak resident set (VmHWM) in kB, and its reset to the
// current resident set (clear_refs 5, Linux 4.0+): a run's process is forked
// from its worker, whose own peak it would otherwise inherit. -1 where /proc
// does not offer them.
long peak_rss_kb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// One run: a planner and a seed.
nlohmann::json run_one(BenchArgs& a, const std::string& planner, std::uint64_t seed) {
  const bool fly = a.mode == "fly";
  PlannerOptions& po = fly ? a.fly.planner : a.plan.planner;
  (void)po.planner.assign(planner.c_str());
  po.seed = seed;
  PlannerSpec spec;  // the OMPL peers' names do not parse: they do not learn
  a.plan.efficiency = a.efficiency && parse_planner(planner.c_str(), spec) && is_q_learning(spec.kind);
  nlohmann::json r;
  RunResult result;
  reset_peak_rss();
  // Bad input throws host::InputError.
  r["exit_code"] = fly ? run_fly(a.fly, r, result, false) : run_plan(a.plan, r, result, false);
  // The whole dqp-sim process: the simulator, every planner's storage (one
  // PlannerSet) and what the run allocated (OMPL's trees, the report).
  if (const long kb = peak_rss_kb(); kb > 0) r["peak_rss_kb"] = result.peak_rss_kb = kb;
  r["planner"] = planner;
  r["seed"] = seed;
  r.erase("rewards");  // bulky; one plan's report has them
  if (seed < a.first_seed + static_cast<std::uint64_t>(a.instructions) && instructions_countable(planner)) {
    nlohmann::json counted = count_plan_instructions(planner, seed, fly);
    // The count belongs to this run only if the run under valgrind did the
    // same (plan_instructions.hpp says when it does not).
    const int plans = fly ? result.plan_jobs : 1;
    counted["same_result"] = result.planned && counted["length_m"].get<double>() == result.length_m &&
                             counted["plans"].get<int>() == plans;
    result.instructions = {true, counted["per_plan"].get<std::vector<double>>(), counted["same_result"].get<bool>()};
    r["instructions"] = counted;
  }
  r["result"] = result;
  return r;
}

// One run in a forked child: its result, or the reason it refused its input,
// as one line on `fd`. The child's exit code: 0, 2 (refused) or 3 (pipe lost).
int run_in_child(BenchArgs& a, const std::string& planner, std::uint64_t seed, std::size_t task, int fd) {
  auto send = [fd](const std::string& line) {
    for (std::size_t off = 0; off < line.size();) {
      const ssize_t k = ::write(fd, line.data() + off, line.size() - off);
      if (k <= 0) return false;
      off += static_cast<std::size_t>(k);
    }
    return true;
  };
  try {
    return send(std::to_string(task) + " " + run_one(a, planner, seed).dump() + "\n") ? 0 : 3;
  } catch (const std::exception& e) {  // bad input: the reason goes to the parent, which refuses it
    std::string why = e.what();
    std::replace(why.begin(), why.end(), '\n', ' ');
    return send("E " + why + "\n") ? 2 : 3;
  }
}

std::string eta_text(double seconds) {
  char b[32];
  if (seconds >= 3600) std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(seconds / 3600), static_cast<int>(seconds / 60) % 60);
  else std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(seconds / 60), static_cast<int>(seconds) % 60);
  return b;
}

// The tasks of a bench: every planner with every seed, task t being planner
// t / seeds and seed t % seeds.
struct Tasks {
  const std::vector<std::string>& planners;
  const std::vector<std::uint64_t>& seeds;
  std::size_t size() const { return planners.size() * seeds.size(); }
  const std::string& planner(std::size_t t) const { return planners[t / seeds.size()]; }
  std::uint64_t seed(std::size_t t) const { return seeds[t % seeds.size()]; }
};

struct Worker {
  pid_t pid;
  int fd;
  std::string buffer;
};

// The progress bar on a terminal: runs done, time, an estimate of the rest.
struct Progress {
  bool tty;
  std::size_t n, done = 0;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  void step() {
    ++done;
    if (!tty) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int width = 30, filled = static_cast<int>(width * done / n);
    std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu runs, %s elapsed, ETA %s   ", filled,
                 "##############################", width - filled, "", done, n, eta_text(elapsed).c_str(),
                 done ? eta_text(elapsed / done * (n - done)).c_str() : "?");
  }
  void clear() const {
    if (tty) std::fprintf(stderr, "\r%*s\r", 90, "");
  }
};

// Forks `jobs` workers; worker w runs tasks w, w + jobs, ..., each in a
// process of its own forked from the worker (which never plans): its peak RSS
// is its own, whatever ran before it, and nothing one run leaves in the heap
// reaches the next. Nothing but results goes on a worker's pipe.
std::vector<Worker> start_workers(BenchArgs& a, const Tasks& tasks, int jobs) {
  const std::size_t n = tasks.size();
  std::fflush(nullptr);
  std::vector<Worker> workers;
  for (int w = 0; w < jobs; ++w) {
    int fds[2];
    if (::pipe(fds) != 0) throw host::InputError(std::string("bench: pipe failed: ") + std::strerror(errno));
    const pid_t pid = ::fork();
    if (pid < 0) throw host::InputError(std::string("bench: fork failed: ") + std::strerror(errno));
    if (pid == 0) {
      ::close(fds[0]);
      for (const Worker& other : workers) ::close(other.fd);
      for (std::size_t t = static_cast<std::size_t>(w); t < n; t += static_cast<std::size_t>(jobs)) {
        const pid_t run = ::fork();
        if (run < 0) ::_exit(3);
        if (run == 0) ::_exit(run_in_child(a, tasks.planner(t), tasks.seed(t), t, fds[1]));
        int status = 0;
        if (::waitpid(run, &status, 0) != run || !WIFEXITED(status)) ::_exit(3);
        if (WEXITSTATUS(status) != 0) ::_exit(WEXITSTATUS(status));
      }
      ::_exit(0);
    }
    ::close(fds[1]);
    workers.push_back({pid, fds[0], {}});
  }
  return workers;
}

// Takes the complete lines in a worker's buffer: "TASK JSON", or "E REASON"
// when the run refused its input (the first reason is kept).
void take_lines(Worker& worker, std::vector<nlohmann::json>& results, std::string& refusal, Progress& progress) {
  for (std::size_t nl; (nl = worker.buffer.find('\n')) != std::string::npos;) {
    const std::string line = worker.buffer.substr(0, nl);
    worker.buffer.erase(0, nl + 1);
    if (line.rfind("E ", 0) == 0) {
      if (refusal.empty()) refusal = line.substr(2);
      continue;
    }
    const std::size_t space = line.find(' ');
    results[std::stoul(line.substr(0, space))] = nlohmann::json::parse(line.substr(space + 1));
    progress.step();
  }
}

// Reads every worker's pipe until all are closed.
void read_results(std::vector<Worker>& workers, std::vector<nlohmann::json>& results, std::string& refusal,
                  Progress& progress) {
  std::size_t open = workers.size();
  std::vector<pollfd> pfds(workers.size());
  char chunk[65536];
  while (open > 0) {
    for (std::size_t w = 0; w < workers.size(); ++w) pfds[w] = {workers[w].fd, POLLIN, 0};
    if (::poll(pfds.data(), pfds.size(), -1) < 0 && errno != EINTR) throw host::InputError("bench: poll failed");
    if (!refusal.empty())  // every worker would refuse the same options: stop them
      for (const Worker& w : workers) ::kill(w.pid, SIGTERM);
    for (std::size_t w = 0; w < workers.size(); ++w) {
      if (workers[w].fd < 0 || !(pfds[w].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t k = ::read(workers[w].fd, chunk, sizeof chunk);
      if (k <= 0) {
        ::close(workers[w].fd);
        workers[w].fd = -1;
        --open;
        continue;
      }
      workers[w].buffer.append(chunk, static_cast<std::size_t>(k));
      take_lines(workers[w], results, refusal, progress);
    }
  }
}

// Runs every (planner, seed) task on `jobs` forked workers (one for --jobs 1),
// each run in a process of its own; results in task order. Each run sends its
// result as one JSON line on its worker's pipe.
std::vector<nlohmann::json> run_tasks(BenchArgs& a, const std::vector<std::string>& planners,
                                      const std::vector<std::uint64_t>& seeds, int jobs, bool tty) {
  const Tasks tasks{planners, seeds};
  const std::size_t n = tasks.size();
  std::vector<nlohmann::json> results(n);
  Progress progress{tty, n};
  jobs = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(jobs), n)));
  std::vector<Worker> workers = start_workers(a, tasks, jobs);
  std::string refusal;  // the first worker's reason for refusing its input
  read_results(workers, results, refusal, progress);
  for (const Worker& w : workers) {
    int status = 0;
    ::waitpid(w.pid, &status, 0);
    if (!refusal.empty()) continue;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      throw host::InputError("bench: a worker process failed (exit status " + std::to_string(status) + "); its runs are lost");
  }
  if (!refusal.empty()) {
    progress.clear();
    throw host::InputError(refusal);
  }
  for (std::size_t t = 0; t < n; ++t)
    if (results[t].is_null()) throw host::InputError("bench: run " + std::to_string(t) + " sent no result");
  progress.clear();
  return results;
}

// One planner's runs, column by column: what the summary line and the
// summary's JSON are made of.
struct RunColumns {
  std::vector<double> lengths, plan_ms, plan_ms_max, every_plan_ms, episodes, replans, clearance, bytes, rss_kb;
  std::vector<double> efficiency, enough;  // --efficiency: episodes used / enough, and enough
  std::vector<double> cpu_ms;              // fly: planner thread CPU per plan, per run
  std::vector<double> instructions;        // --instructions: every counted plan's
  int counted_elsewhere = 0;               // counted runs whose run under valgrind ended elsewhere
  int no_greedy_path = 0;
  std::vector<double> mission_s;           // fly: of the successful runs
  int successes = 0, collisions = 0, fallbacks = 0;
  int mover_collisions_uav = 0, mover_collisions_mover = 0;  // fly

  void add(const RunResult& r);
};

void RunColumns::add(const RunResult& r) {
  const bool ok = r.exit_code == 0;
  successes += ok;
  if (!r.planned) return;  // refused before it ran (reason in end_reason)
  bytes.push_back(r.static_bytes);
  if (r.instructions.counted) {
    instructions.insert(instructions.end(), r.instructions.per_plan.begin(), r.instructions.per_plan.end());
    counted_elsewhere += !r.instructions.same_result;
  }
  if (r.peak_rss_kb > 0) rss_kb.push_back(static_cast<double>(r.peak_rss_kb));
  if (r.efficiency.measured && r.efficiency.greedy_path) {
    efficiency.push_back(r.efficiency.ratio());
    enough.push_back(r.efficiency.enough);
  } else if (r.efficiency.measured) {
    ++no_greedy_path;
  }
  collisions += r.collisions;
  mover_collisions_uav += r.mover_collisions_uav;
  mover_collisions_mover += r.mover_collisions_mover;
  plan_ms.push_back(r.plan_ms_mean);
  plan_ms_max.push_back(r.plan_ms_max);
  replans.push_back(r.replans);
  if (r.plan_jobs > 0) cpu_ms.push_back(r.cpu_ms_per_plan);
  for (const PlanSample& p : r.plans) {
    every_plan_ms.push_back(p.plan_ms);
    episodes.push_back(p.episodes);
  }
  if (!ok) return;
  lengths.push_back(r.length_m);
  mission_s.push_back(r.mission_s);
  clearance.push_back(r.min_clearance_m);
  fallbacks += r.from_best_episode;
}

// What this run changed from the defaults (Q-learning mode, vehicle, sensor).
std::string options_changed(const BenchArgs& a, const PlannerOptions& po) {
  std::string changed;
  if (po.paper) changed += " paper";
  if (!po.q_init.empty()) changed += std::string(" q-init=") + po.q_init.c_str();
  if (!po.warm_start.empty()) changed += std::string(" warm-start=") + po.warm_start.c_str();
  if (!po.replay.empty()) changed += std::string(" replay=") + po.replay.c_str();
  for (const auto& [name, value] : {std::pair{" sweeping=", &po.sweeping}, {" risk-discount=", &po.risk_discount},
                                    {" prune-margin=", &po.prune_margin}, {" extra-knots=", &po.extra_knots},
                                    {" tighten=", &po.tighten}, {" spline-repair=", &po.spline_repair}, {" spline=", &po.spline}})
    if (!value->empty()) changed += std::string(name) + value->c_str();
  if (po.moves != 0) changed += " moves=" + std::to_string(po.moves);
  if (a.mode == "fly") changed += vehicle_options_changed(a.fly);
  if (!a.merge.empty()) changed = a.merged_options;  // the shards', not this command line's
  return changed;
}

void print_summary_line(const BenchArgs& a, const std::string& world, const std::string& planner, const std::string& changed,
                        double resolution, int n, const RunColumns& c) {
  const bool fly = a.mode == "fly";
  std::printf("%s %s %s%s res=%.2f: success %d/%d", a.mode.c_str(), world.c_str(), planner.c_str(), changed.c_str(),
              resolution, c.successes, n);
  if (!c.lengths.empty()) {
    const double worst = max_of(c.lengths);
    std::printf(", length mean %.2f best %.2f worst %.2f m", mean(c.lengths), min_of(c.lengths), worst);
    if (a.reference > 0) std::printf(" (worst %+.1f%% of %.2f)", (worst / a.reference - 1.0) * 100.0, a.reference);
  }
  if (fly) {
    std::printf(", mission time mean %.1f s, plan ms mean-of-means %.1f max %.1f, replans mean %.1f, collisions %d",
                mean(c.mission_s), mean(c.plan_ms), max_of(c.plan_ms_max), mean(c.replans), c.collisions);
    if (c.mover_collisions_uav + c.mover_collisions_mover > 0)
      std::printf(", with movers %d (the UAV's doing) + %d (a mover's)", c.mover_collisions_uav, c.mover_collisions_mover);
  } else {
    std::printf(", plan ms median %.1f max %.1f, episodes mean %.0f", median(c.plan_ms), max_of(c.plan_ms), mean(c.episodes));
    if (c.fallbacks > 0) std::printf(", best-episode paths %d", c.fallbacks);
    if (!c.efficiency.empty())
      std::printf(", iteration efficiency %.2f (enough %.0f episodes)", mean(c.efficiency), mean(c.enough));
  }
  if (!c.clearance.empty()) std::printf(", min clearance %.2f m", min_of(c.clearance));
  if (!c.instructions.empty())
    std::printf(", %.2f M instructions per plan (%zu plans%s)", mean(c.instructions) / 1e6, c.instructions.size(),
                c.counted_elsewhere ? ", counted runs that differ from the timed ones: see runs_counted_elsewhere" : "");
  std::printf("\n");
}

nlohmann::json summary_json(const BenchArgs& a, const std::string& world, const std::string& planner,
                            const std::string& changed, double resolution, int n, const RunColumns& c) {
  const bool fly = a.mode == "fly";
  nlohmann::json doc;
  doc["mode"] = a.mode;
  doc["world"] = world;
  doc["planner"] = planner;
  doc["options"] = changed;
  doc["resolution"] = resolution;
  doc["seeds"] = n;
  doc["first_seed"] = a.first_seed;
  doc["successes"] = c.successes;
  doc["collisions"] = c.collisions;
  doc["length_m"] = {{"mean", mean(c.lengths)}, {"sd", stddev(c.lengths)}, {"best", min_of(c.lengths)}, {"worst", max_of(c.lengths)}};
  doc["plan_ms"] = {{"median", median(c.plan_ms)},
                    {"mean", mean(c.plan_ms)},
                    {"max", fly ? max_of(c.plan_ms_max) : max_of(c.plan_ms)},
                    {"every_plan", {{"mean", mean(c.every_plan_ms)}, {"sd", stddev(c.every_plan_ms)}, {"best", min_of(c.every_plan_ms)}}}};
  doc["episodes_per_plan"] = mean(c.episodes);
  if (fly) {
    doc["replans_mean"] = mean(c.replans);
    doc["mission_s"] = {{"mean", mean(c.mission_s)}, {"sd", stddev(c.mission_s)}, {"worst", max_of(c.mission_s)}};
    doc["mover_collisions"] = {{"uav_fault", c.mover_collisions_uav}, {"mover_fault", c.mover_collisions_mover}};
  }
  if (!c.cpu_ms.empty()) doc["plan_cpu_ms"] = {{"mean", mean(c.cpu_ms)}, {"sd", stddev(c.cpu_ms)}};
  if (!c.instructions.empty())
    doc["instructions_per_plan"] = {{"mean", mean(c.instructions)}, {"sd", stddev(c.instructions)},
                                    {"plans", c.instructions.size()}, {"runs_counted_elsewhere", c.counted_elsewhere}};
  doc["min_clearance_m"] = min_of(c.clearance);
  if (!c.bytes.empty()) doc["planner_static_bytes"] = max_of(c.bytes);
  if (!c.rss_kb.empty()) doc["peak_rss_kb"] = max_of(c.rss_kb);
  if (!c.efficiency.empty() || c.no_greedy_path > 0)
    doc["iteration_efficiency"] = {{"mean", mean(c.efficiency)}, {"best", min_of(c.efficiency)}, {"worst", max_of(c.efficiency)},
                                   {"enough_mean", mean(c.enough)}, {"runs_without_greedy_path", c.no_greedy_path}};
  return doc;
}

// The summary of one planner's runs: printed as one line, returned as JSON.
nlohmann::json summarise(const BenchArgs& a, const std::string& planner, const std::vector<nlohmann::json>& runs) {
  const bool fly = a.mode == "fly";
  const std::string world = fly ? a.fly.world : a.plan.world;
  const PlannerOptions& po = fly ? a.fly.planner : a.plan.planner;
  RunColumns columns;
  for (const nlohmann::json& r : runs) columns.add(r["result"].get<RunResult>());
  const std::string changed = options_changed(a, po);
  const int n = static_cast<int>(runs.size());
  print_summary_line(a, world, planner, changed, po.resolution, n, columns);
  nlohmann::json doc = summary_json(a, world, planner, changed, po.resolution, n, columns);
  doc["runs"] = runs;
  return doc;
}

std::string fmt2(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// The commit's first 12 digits, and whether the tree had changes.
std::string short_commit() {
  const std::string c = source_commit();
  const bool dirty = c.size() > 6 && c.compare(c.size() - 6, 6, "-dirty") == 0;
  return c.substr(0, 12) + (dirty ? "-dirty" : "");
}

// The paper's columns, one row per planner.
void write_markdown(const std::string& path, const BenchArgs& a, const std::vector<nlohmann::json>& summaries) {
  std::ostringstream md;
  const bool fly = a.mode == "fly";
  // The instructions column when anything was counted (the anytime OMPL peers never are).
  const bool counted = std::any_of(summaries.begin(), summaries.end(),
                                   [](const nlohmann::json& s) { return s.contains("instructions_per_plan"); });
  // The caption: what ran, so that a table pasted elsewhere still says it.
  const nlohmann::json& first = summaries.front();
  md << "**" << (fly ? "Missions" : "Plans") << " on " << first["world"].get<std::string>() << ", "
     << first["seeds"].get<int>() << " seeds from " << first["first_seed"].get<std::uint64_t>() << ", "
     << fmt2(first["resolution"].get<double>()) << " m cells"
     << (first["options"].get<std::string>().empty() ? std::string() : ", options:" + first["options"].get<std::string>())
     << "** (dqp-sim bench, commit " << short_commit() << "). Lengths in m, times in ms, memory in MiB (the planner "
     << "and its map; the peak resident set of the run's process).\n\n";
  md << "| planner | complete | " << (fly ? "flown" : "path") << " m (mean +- sd) | worst m | plan ms per "
     << (fly ? "(re)plan" : "plan") << " (mean +- sd) | best ms | " << (fly ? "replans | " : "")
     << "episodes per plan | " << (fly ? "" : "iteration efficiency | ")
     << (fly ? "CPU ms per plan | " : "") << (counted ? "M instructions per plan | " : "")
     << "min clearance m | planner + map MiB | peak RSS MiB |\n|---|---|---|---|---|---|" << (fly ? "---|---|" : "---|")
     << (counted ? "---|" : "") << "---|---|---|---|\n";
  char b[512];
  for (const nlohmann::json& s : summaries) {
    const auto& L = s["length_m"];
    const auto& P = s["plan_ms"]["every_plan"];
    const double complete = 100.0 * s["successes"].get<int>() / std::max(1, s["seeds"].get<int>());
    const bool any = s["successes"].get<int>() > 0;  // lengths and clearance are of the successful runs
    std::snprintf(b, sizeof b, "| %s | %.0f %% | ", s["planner"].get<std::string>().c_str(), complete);
    md << b;
    if (any) std::snprintf(b, sizeof b, "%.2f +- %.2f | %.2f | ", L["mean"].get<double>(), L["sd"].get<double>(), L["worst"].get<double>());
    else std::snprintf(b, sizeof b, "- | - | ");
    md << b;
    std::snprintf(b, sizeof b, "%.2f +- %.2f | %.2f | ", P["mean"].get<double>(), P["sd"].get<double>(), P["best"].get<double>());
    md << b;
    if (fly) {
      std::snprintf(b, sizeof b, "%.1f | ", s["replans_mean"].get<double>());
      md << b;
    }
    std::snprintf(b, sizeof b, "%.0f | ", s["episodes_per_plan"].get<double>());
    md << b;
    if (!fly) {
      // Episodes used / the fewest that were enough (1.00: none wasted).
      const bool measured = s.contains("iteration_efficiency") && s["iteration_efficiency"]["enough_mean"].get<double>() > 0;
      md << (measured ? fmt2(s["iteration_efficiency"]["mean"].get<double>()) : std::string("-")) << " | ";
    }
    if (fly) md << (s.contains("plan_cpu_ms") ? fmt2(s["plan_cpu_ms"]["mean"].get<double>()) : std::string("-")) << " | ";
    if (counted) {  // "*": counted on runs that planned otherwise under valgrind
      const bool has = s.contains("instructions_per_plan");
      const bool elsewhere = has && s["instructions_per_plan"]["runs_counted_elsewhere"].get<int>() > 0;
      md << (has ? fmt2(s["instructions_per_plan"]["mean"].get<double>() / 1e6) : std::string("-")) << (elsewhere ? "*" : "")
         << " | ";
    }
    const std::string clearance = any ? fmt2(s["min_clearance_m"].get<double>()) : "-";
    const std::string rss = s.contains("peak_rss_kb") ? fmt2(s["peak_rss_kb"].get<double>() / 1024.0) : "-";
    const std::string mib = s.contains("planner_static_bytes") ? fmt2(s["planner_static_bytes"].get<double>() / 1048576.0) : "-";
    std::snprintf(b, sizeof b, "%s | %s | %s |\n", clearance.c_str(), mib.c_str(), rss.c_str());
    md << b;
  }
  std::ofstream out(path);
  out << md.str();
  finish_output(out, path);
}

void write_outputs(const BenchArgs& a, const std::vector<nlohmann::json>& summaries);
std::vector<host::OutputFile> outputs_of(const BenchArgs& a) {
  return {{"--json", a.json}, {"--markdown", a.markdown}, {"--svg", a.svg}};
}
int merge_shards(BenchArgs a);

int run_bench(BenchArgs a) {
  if (!a.merge.empty()) {
    try {
      return merge_shards(a);
    } catch (const nlohmann::json::exception& e) {  // a file of the right shape with a wrong field
      throw host::InputError(std::string("--merge: these files are not bench results (") + e.what() + ")");
    }
  }
  if (a.mode != "plan" && a.mode != "fly") throw host::InputError("--mode must be plan or fly");
  char why[160];
  if (!kSeedsRange.contains(a.seeds) && !refuse_out_of_range("--seeds", a.seeds, kSeedsRange, true, why, sizeof why))
    throw host::InputError(why);
  if (!kReferenceRange.contains(a.reference) &&
      !refuse_out_of_range("--reference", a.reference, kReferenceRange, false, why, sizeof why))
    throw host::InputError(why);
  if (!kJobsRange.contains(a.jobs) && !refuse_out_of_range("--jobs", a.jobs, kJobsRange, true, why, sizeof why))
    throw host::InputError(why);
  if (a.efficiency && a.mode == "fly")
    throw host::InputError("--efficiency retrains known-map plans: it needs --mode plan (a mission's replans start warm)");
  if (!kInstructionsRange.contains(a.instructions) &&
      !refuse_out_of_range("--instructions", a.instructions, kInstructionsRange, true, why, sizeof why))
    throw host::InputError(why);
  if (const std::optional<CountTask> task = counting_task()) {
    // This process is bench --instructions' run under valgrind: one plan or
    // mission in process, its report for the bench that started it.
    a.efficiency = false;
    a.instructions = 0;
    write_json(task->report_path, run_one(a, task->planner, task->seed));
    return 0;
  }
  host::check_output_files(outputs_of(a), {a.mode == "fly" ? a.fly.world : a.plan.world});
  const bool fly = a.mode == "fly";
  const PlannerOptions& po = fly ? a.fly.planner : a.plan.planner;
  const std::vector<std::string> planners = a.planners.empty() ? std::vector<std::string>{po.planner.c_str()} : split_list(a.planners);
  if (planners.empty()) throw host::InputError("--planners: give at least one planner");
  for (const std::string& p : planners) check_planner_name(p, "--planners");
  int shard = 1, shards = 1;
  if (!a.shard.empty()) {
    // from_chars: no locale, and an out-of-range number is an error, not undefined.
    const char* text = a.shard.data();
    const char* end = text + a.shard.size();
    const auto first = std::from_chars(text, end, shard);
    const bool slash = first.ec == std::errc{} && first.ptr < end && *first.ptr == '/';
    const auto second = slash ? std::from_chars(first.ptr + 1, end, shards) : first;
    if (!slash || second.ec != std::errc{} || second.ptr != end || shards < 1 || shards > 100000 || shard < 1 ||
        shard > shards)
      throw host::InputError("--shard: expected i/K with 1 <= i <= K (for example 3/10), got '" + a.shard + "'");
  }
  std::vector<std::uint64_t> seeds;
  for (int k = shard - 1; k < a.seeds; k += shards) seeds.push_back(a.first_seed + static_cast<std::uint64_t>(k));
  if (seeds.empty()) throw host::InputError("--shard " + a.shard + ": no seed of " + std::to_string(a.seeds) + " falls in it");
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  const int jobs = a.jobs > 0 ? a.jobs : static_cast<int>(std::max(1L, cores));
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  const std::vector<nlohmann::json> results = run_tasks(a, planners, seeds, jobs, tty);
  std::vector<nlohmann::json> summaries;
  for (std::size_t p = 0; p < planners.size(); ++p) {
    const auto first = results.begin() + static_cast<std::ptrdiff_t>(p * seeds.size());
    summaries.push_back(summarise(a, planners[p], std::vector<nlohmann::json>(first, first + static_cast<std::ptrdiff_t>(seeds.size()))));
    if (!a.shard.empty()) summaries.back()["shard"] = a.shard;
  }
  write_outputs(a, summaries);
  return 0;
}

// Reads the --json files of shards and summarises their runs as one campaign.
int merge_shards(BenchArgs a) {
  host::check_output_files(outputs_of(a), a.merge);
  const BenchShards shards = read_bench_shards(a.merge);
  a.config = shards.config;
  a.merged_options = shards.options;
  a.mode = shards.mode;
  a.plan.world = a.fly.world = shards.world;
  std::vector<nlohmann::json> summaries;
  for (std::size_t p = 0; p < shards.planners.size(); ++p) {
    const std::vector<nlohmann::json>& runs = shards.runs[p];
    PlannerOptions& po = a.mode == "fly" ? a.fly.planner : a.plan.planner;
    if (!runs.empty() && runs[0].contains("resolution")) po.resolution = runs[0]["resolution"].get<double>();
    a.first_seed = runs.empty() ? 1 : runs[0]["seed"].get<std::uint64_t>();
    summaries.push_back(summarise(a, shards.planners[p], runs));
  }
  write_outputs(a, summaries);
  return 0;
}

// Per planner, every run's length and every (re)plan's time (log scale): a
// strip of dots with the mean as a bar, one row per planner.
void write_plots(const std::string& path, const BenchArgs& a, const std::vector<nlohmann::json>& summaries) {
  const bool fly = a.mode == "fly";
  std::vector<std::vector<double>> lengths(summaries.size()), times(summaries.size());
  double lo = 1e300, hi = 0, tlo = 1e300, thi = 0;
  for (std::size_t p = 0; p < summaries.size(); ++p)
    for (const nlohmann::json& run : summaries[p]["runs"]) {
      const RunResult r = run["result"].get<RunResult>();
      if (r.exit_code == 0 && r.planned) {
        lengths[p].push_back(r.length_m);
        lo = std::min(lo, r.length_m);
        hi = std::max(hi, r.length_m);
      }
      for (const PlanSample& e : r.plans) times[p].push_back(std::max(1e-3, e.plan_ms));
    }
  for (const auto& planner_times : times)
    for (double t : planner_times) tlo = std::min(tlo, t), thi = std::max(thi, t);
  if (lo > hi) lo = 0, hi = 1;  // no run succeeded
  if (hi - lo < 1e-9) lo -= 0.5, hi += 0.5;
  if (tlo > thi) tlo = 1, thi = 10;
  if (thi < tlo * 10) thi = tlo * 10;
  const double row = 26, left = 130, panel = 380, gap = 60, top = 70;
  const double height = top + row * summaries.size() + 50;
  Svg svg(left + 2 * panel + gap + 20, height);
  svg.rect(0, 0, left + 2 * panel + gap + 20, height, "white");
  const nlohmann::json& first = summaries.front();
  svg.text(8, 20, std::string(fly ? "Missions" : "Plans") + " on " + first["world"].get<std::string>() + ": " +
                      std::to_string(first["seeds"].get<int>()) + " seeds, " + fmt2(first["resolution"].get<double>()) +
                      " m cells" + first["options"].get<std::string>() + " (dqp-sim bench)", 15);
  svg.text(left, 46, std::string(fly ? "flown length" : "path length") + " per run, m (bar: mean)", 13);
  svg.text(left + panel + gap, 46, std::string("plan time per ") + (fly ? "(re)plan" : "plan") + ", ms, log scale (bar: mean)", 13);
  auto x_len = [&](double v) { return left + (v - lo) / (hi - lo) * panel; };
  auto x_time = [&](double v) { return left + panel + gap + (std::log10(v) - std::log10(tlo)) / (std::log10(thi) - std::log10(tlo)) * panel; };
  char b[96];
  for (std::size_t p = 0; p < summaries.size(); ++p) {
    const double y = top + row * (p + 0.5);
    svg.text(8, y + 4, summaries[p]["planner"].get<std::string>(), 12);
    svg.rect(left, y - row / 2 + 2, panel, row - 4, p % 2 ? "#f4f4f4" : "#ebebeb");
    svg.rect(left + panel + gap, y - row / 2 + 2, panel, row - 4, p % 2 ? "#f4f4f4" : "#ebebeb");
    for (std::size_t k = 0; k < lengths[p].size(); ++k) {
      std::snprintf(b, sizeof b, "<circle cx='%.1f' cy='%.1f' r='2.5' fill='#1f5fd0' fill-opacity='0.8'/>", x_len(lengths[p][k]),
                    y - 6 + 12.0 * ((k * 37) % 11) / 10.0);
      svg.raw(b);
    }
    for (std::size_t k = 0; k < times[p].size(); ++k) {
      std::snprintf(b, sizeof b, "<circle cx='%.1f' cy='%.1f' r='2' fill='#c01818' fill-opacity='0.7'/>", x_time(times[p][k]),
                    y - 6 + 12.0 * ((k * 37) % 11) / 10.0);
      svg.raw(b);
    }
    if (!lengths[p].empty()) svg.rect(x_len(mean(lengths[p])) - 1, y - row / 2 + 2, 2, row - 4, "black");
    if (!times[p].empty()) svg.rect(x_time(mean(times[p])) - 1, y - row / 2 + 2, 2, row - 4, "black");
  }
  const double axis = top + row * summaries.size() + 16;
  for (int k = 0; k <= 4; ++k) {
    std::snprintf(b, sizeof b, "%.2f", lo + (hi - lo) * k / 4);
    svg.text(left + panel * k / 4 - 14, axis, b, 10);
  }
  for (double t = std::pow(10.0, std::floor(std::log10(tlo))); t <= thi * 1.0001; t *= 10)
    if (t >= tlo * 0.9999) {
      std::snprintf(b, sizeof b, "%g", t);
      svg.text(x_time(t) - 8, axis, b, 10);
    }
  svg.write(path);
}

void write_outputs(const BenchArgs& a, const std::vector<nlohmann::json>& summaries) {
  // Every output is tried even when one fails, the runs' data first: a full
  // disk under the plots must not cost a campaign its JSON. The first
  // failure is reported once all were tried.
  std::string failure;
  auto attempt = [&failure](const std::string& path, const auto& write) {
    if (path.empty()) return;
    try {
      write();
    } catch (const host::InputError& e) {
      if (failure.empty()) failure = e.what();
    }
  };
  attempt(a.json, [&] {
    nlohmann::json doc;
    doc["schema"] = kBenchSchema;
    doc["mode"] = a.mode;
    doc["world"] = summaries.front()["world"];
    doc["command_line"] = command_line();
    doc["commit"] = source_commit();
    doc["machine"] = machine_description();
    doc["config"] = a.config;
    doc["planners"] = summaries;
    write_json(a.json, doc);
  });
  attempt(a.markdown, [&] { write_markdown(a.markdown, a, summaries); });
  attempt(a.svg, [&] { write_plots(a.svg, a, summaries); });
  if (!failure.empty()) throw host::InputError(failure);
}

}  // namespace

void register_bench(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<BenchArgs>();
  args->fly.planner.resolution = 0.5;
  args->fly.quiet = true;
  CLI::App* cmd = app.add_subcommand("bench", "run plan or fly over many seeds and summarise (success, length, time)");
  cmd->footer(kClearanceAndDeterminismHelp);
  cmd->add_option("--mode", args->mode, "plan (known map) or fly (unknown world)")->capture_default_str();
  cmd->add_option("--seeds,--reps", args->seeds, "number of seeds (runs per planner)")
      ->capture_default_str()
      ->check(host::in_range(kSeedsRange, true));
  cmd->add_option("--planners", args->planners, "planners to compare, comma separated (default: --planner)");
  cmd->add_option("--jobs", args->jobs, "worker processes (0: one per core; plan times are measured beside the others)")
      ->capture_default_str()
      ->check(host::in_range(kJobsRange, true));
  cmd->add_option("--markdown", args->markdown, "write the summaries as a table (Markdown)");
  cmd->add_option("--svg", args->svg, "write plots: each planner's lengths and plan times (SVG)");
  cmd->add_option("--shard", args->shard, "i/K: run only the seeds whose index is i-1 modulo K (one job of an array)");
  cmd->add_option("--merge", args->merge, "summarise the --json files of shards instead of running (with --json, --markdown)");
  cmd->add_option("--first-seed", args->first_seed, "first seed")->capture_default_str();
  cmd->add_option("--reference", args->reference, "shortest length to compare the worst length with, m (0: none)")
      ->check(host::in_range(kReferenceRange));
  cmd->add_option("--json,--out", args->json, "write every run's report and the summary (JSON)");
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->add_option("--instructions", args->instructions,
                  "count each plan's instructions under callgrind (valgrind) for the first K seeds of each planner "
                  "(slow: a run under valgrind each; the anytime OMPL peers are not counted, RRTConnect's limit is "
                  "raised 100x for it)")
      ->capture_default_str()
      ->check(host::in_range(kInstructionsRange, true));
  cmd->add_flag("--efficiency", args->efficiency,
                "--mode plan, Q-learning planners: iteration efficiency by checkpointed retraining (slow)");
  // The options of plan and fly, applied to whichever --mode runs.
  auto world = [args](const std::string& w) { args->plan.world = args->fly.world = w; };
  auto start = [args](const std::string& s) { args->plan.start = args->fly.start = s; };
  auto goal = [args](const std::string& g) { args->plan.goal = args->fly.goal = g; };
  cmd->add_option_function<std::string>("--world", world, "indoor, outdoor, or a map file")->default_str("indoor");
  cmd->add_option_function<std::string>("--start", start, "start X,Y");
  cmd->add_option_function<std::string>("--goal", goal, "goal X,Y");
  PlannerOptions* shared = &args->plan.planner;
  add_sim_planner_options(*cmd, *shared);
  add_vehicle_options(*cmd, args->fly);  // used by --mode fly
  auto* resolution_given = cmd->get_option("--resolution");
  cmd->callback([args, &exit_code, resolution_given, cmd]() {
    args->config = campaign_config(*cmd);
    // One set of planner options on the command line serves both modes; fly's
    // default resolution (0.5 m) applies unless --resolution was given.
    const double fly_res = args->fly.planner.resolution;
    args->fly.planner = args->plan.planner;
    if (resolution_given->count() == 0) args->fly.planner.resolution = fly_res;
    exit_code = run_bench(*args);
  });
}

}  // namespace dqp::sim
