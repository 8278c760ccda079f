// libFuzzer target: bench --merge's reader (sim_host/sim/src/bench_shards.cpp)
// on one to three shard texts cut from the input (a NUL byte between them).
// Invariants: only InputError escapes; what it accepts has, per planner,
// runs that are objects with a seed and an exit code, sorted by seed with
// no seed twice, and one config for all shards.
#include <cstddef>
#include <cstdint>
#include <string>

#include <dqp/sim/bench_shards.hpp>
#include "fuzz_input.hpp"
#include <dqp/host/input_error.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dqp;
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::BenchShards shards;
  try {
    std::size_t at = 0;
    for (int k = 0; k < 3 && at <= text.size(); ++k) {
      std::size_t end = text.find('\0', at);
      if (end == std::string::npos) end = text.size();
      sim::add_bench_shard(shards, "shard" + std::to_string(k), text.substr(at, end - at));
      at = end + 1;
    }
    sim::finish_bench_shards(shards);
  } catch (const host::InputError&) {
    return 0;
  }
  if (shards.planners.size() != shards.runs.size()) fuzz::broken("fuzz_merge", "planners and their runs disagree");
  for (const auto& runs : shards.runs)
    for (std::size_t k = 0; k < runs.size(); ++k) {
      if (!runs[k].is_object() || !runs[k]["seed"].is_number_unsigned() || !runs[k]["exit_code"].is_number_integer())
        fuzz::broken("fuzz_merge", "an accepted run without a seed or an exit code");
      if (k > 0 && runs[k - 1]["seed"].get<std::uint64_t>() >= runs[k]["seed"].get<std::uint64_t>())
        fuzz::broken("fuzz_merge", "runs not sorted, or a seed twice");
    }
  if (!shards.config.is_object()) fuzz::broken("fuzz_merge", "accepted without a config");
  return 0;
}
