#pragma once
// Helpers for integration tests: temporary folders and running the CLIs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>
#include <sys/wait.h>

namespace dqp::test {

// A new, empty folder of its own for each call (mkdtemp): a name made of the
// pid alone is met again once pids wrap, with a dead run's files in it (a
// fifo that exists already, an old report). Removed when the test process
// ends with its tests passed; kept for a look when one failed.
inline std::filesystem::path temp_dir(const std::string& tag) {
  static std::vector<std::filesystem::path> made;
  if (made.empty())
    std::atexit([] {
      if (!::testing::UnitTest::GetInstance()->Passed()) return;
      std::error_code ignored;
      for (const auto& dir : made) std::filesystem::remove_all(dir, ignored);
    });
  std::string name = (std::filesystem::temp_directory_path() / ("dqp-test-" + tag + "-XXXXXX")).string();
  if (::mkdtemp(name.data()) == nullptr) ADD_FAILURE() << "mkdtemp " << name << " failed";
  made.emplace_back(name);
  return made.back();
}

inline void write_file(const std::filesystem::path& p, const std::string& content) {
  std::ofstream out(p, std::ios::binary);
  out << content;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `args` (already shell-quoted where needed) and captures both streams.
inline RunResult run(const std::string& args) {
  static int counter = 0;
  const auto dir = temp_dir("run");
  const auto out = dir / ("out" + std::to_string(counter));
  const auto err = dir / ("err" + std::to_string(counter++));
  const std::string cmd = args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

inline int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// The CLI contract for bad input: exit 2 and one line on stderr that says why.
inline void expect_one_line_refusal(const std::string& cmd, const std::string& needle) {
  const auto r = run(cmd);
  EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << cmd << "\n" << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << cmd << "\n" << r.err;
}

}  // namespace dqp::test
