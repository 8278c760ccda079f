#include <dqp/sim/plan_instructions.hpp>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <regex>
#include <sstream>
#include <vector>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/ompl_peer.hpp>

namespace dqp::sim {

namespace {

constexpr double kTimeLimitScale = 100.0;  // RRTConnect's limit under valgrind (see the header)
constexpr const char* kFlyPlan = "dqp::run_plan_job(dqp::PlanJob&)";  // a mission's plan jobs
constexpr const char* kKnownMapPlan = "dqp::plan_path(*";             // bench --mode plan's one plan

// The name the counted run plans with: an OMPL peer's limit raised.
std::string counted_name(const std::string& planner) {
  OmplSpec spec;
  if (!parse_ompl_planner(planner, spec)) return planner;
  const double ms = std::min(60000.0, spec.time_limit_ms * kTimeLimitScale);
  return planner.substr(0, planner.find(':')) + ":" + std::to_string(static_cast<long>(ms));
}

// This process's own command line, as it was started (/proc/self/cmdline:
// NUL-separated; a forked child has its parent's).
std::vector<std::string> own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (std::size_t at = 0; at < all.size();) {
    const std::size_t end = all.find('\0', at);
    args.push_back(all.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return args;
}

std::string tail_of(const std::string& path, std::size_t chars) {
  std::ifstream in(path);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return all.size() > chars ? all.substr(all.size() - chars) : all;
}

// Runs `args` with `task` in its environment, output to `log`; its exit status.
int run_with_task(const std::vector<std::string>& args, const std::string& task, const std::string& log) {
  // Everything the child needs is built before the fork: between fork and
  // exec only async-signal-safe calls.
  std::vector<char*> argv;
  for (const std::string& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  const std::string assignment = std::string(kTaskVariable) + "=" + task;
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e)
    if (std::strncmp(*e, kTaskVariable, std::strlen(kTaskVariable)) != 0) envp.push_back(*e);
  envp.push_back(const_cast<char*>(assignment.c_str()));
  envp.push_back(nullptr);
  const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) throw host::InputError("bench --instructions: cannot write " + log + ": " + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(out);
    throw host::InputError(std::string("bench --instructions: fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::dup2(out, STDOUT_FILENO);
    ::dup2(out, STDERR_FILENO);
    ::execvpe(argv[0], argv.data(), envp.data());
    ::_exit(127);  // no valgrind
  }
  ::close(out);
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) throw host::InputError("bench --instructions: lost the valgrind process");
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// Each plan's count, in order: callgrind's dumps after each plan
// (cg.<pid>.<n>), or with `one_plan` the count at exit (cg.<pid>): valgrind
// takes no wildcard in --dump-after, and plan_path's signature is long.
std::vector<long long> counts_in(const std::filesystem::path& dir, bool one_plan) {
  std::vector<std::pair<int, long long>> numbered;
  const std::regex name(one_plan ? R"(cg\.\d+())" : R"(cg\.\d+\.(\d+))"), summary(R"((?:^|\n)summary: (\d+))");
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::smatch m;
    const std::string file = entry.path().filename().string();
    if (!std::regex_match(file, m, name)) continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::smatch s;
    if (std::regex_search(text, s, summary) && std::stoll(s[1]) > 0)
      numbered.push_back({one_plan ? 0 : std::stoi(m[1]), std::stoll(s[1])});
  }
  std::sort(numbered.begin(), numbered.end());
  std::vector<long long> counts;
  for (const auto& [k, c] : numbered) counts.push_back(c);
  return counts;
}

}  // namespace

bool instructions_countable(const std::string& planner) {
  OmplSpec spec;
  return !parse_ompl_planner(planner, spec) || spec.algorithm == OmplAlgorithm::kRrtConnect;
}

nlohmann::json count_plan_instructions(const std::string& planner, std::uint64_t seed, bool fly) {
  char pattern[] = "/tmp/dqp-instructions-XXXXXX";
  if (::mkdtemp(pattern) == nullptr)
    throw host::InputError(std::string("bench --instructions: no temporary folder: ") + std::strerror(errno));
  const std::filesystem::path dir = pattern;
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  } cleanup{dir};
  const std::string function = fly ? kFlyPlan : kKnownMapPlan;
  std::vector<std::string> args = {"valgrind", "--tool=callgrind", "--collect-atstart=no", "--toggle-collect=" + function,
                                   "--callgrind-out-file=" + (dir / "cg.%p").string()};
  if (fly) args.push_back("--dump-after=" + function);
  args.push_back(std::filesystem::read_symlink("/proc/self/exe").string());
  const std::vector<std::string> own = own_command_line();
  args.insert(args.end(), own.begin() + 1, own.end());
  const std::string report = (dir / "report.json").string(), log = (dir / "valgrind.log").string();
  const int status = run_with_task(args, counted_name(planner) + "\t" + std::to_string(seed) + "\t" + report, log);
  if (status == 127) throw host::InputError("bench --instructions needs valgrind (./dqp setup installs it)");
  std::ifstream in(report);
  if (status != 0 || !in)
    throw host::InputError("bench --instructions: " + planner + " seed " + std::to_string(seed) + " under valgrind failed (exit " +
                     std::to_string(status) + "): " + tail_of(log, 300));
  const nlohmann::json r = nlohmann::json::parse(in);
  const std::vector<long long> counts = counts_in(dir, !fly);
  // A mission's plan jobs (its "plans" list has an entry per attempt).
  const std::size_t plans = fly ? r.at("plan_cpu_ms").at("jobs").get<std::size_t>() : 1;
  if (counts.size() != plans)  // callgrind saw other calls than the run's plans: a bug here, not a result
    throw host::InputError("bench --instructions: callgrind counted " + std::to_string(counts.size()) + " plans of " + planner +
                     " seed " + std::to_string(seed) + ", the run under valgrind reports " + std::to_string(plans));
  const double total = std::accumulate(counts.begin(), counts.end(), 0.0);
  // What the counted run reached, for the caller to compare with its own run:
  // the count is that run's only if both planned the same.
  const char* length = fly ? "flown_length_m" : "path_length_m";
  return {{"per_plan", counts},
          {"mean", total / static_cast<double>(counts.size())},
          {"plans", counts.size()},
          {"length_m", r.contains(length) ? r[length] : nlohmann::json()}};
}

std::optional<CountTask> counting_task() {
  const char* text = std::getenv(kTaskVariable);
  if (text == nullptr) return std::nullopt;
  std::istringstream in(text);
  CountTask task;
  std::string seed;
  if (!std::getline(in, task.planner, '\t') || !std::getline(in, seed, '\t') || !std::getline(in, task.report_path))
    throw host::InputError(std::string(kTaskVariable) + " is set but is not PLANNER<tab>SEED<tab>REPORT");
  const auto parsed = std::from_chars(seed.data(), seed.data() + seed.size(), task.seed);
  if (parsed.ec != std::errc{} || parsed.ptr != seed.data() + seed.size())
    throw host::InputError(std::string(kTaskVariable) + ": the seed '" + seed + "' is not a number");
  return task;
}

}  // namespace dqp::sim
