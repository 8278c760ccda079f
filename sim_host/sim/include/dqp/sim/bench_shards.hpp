#pragma once
// bench --merge's reader: the --json files of a campaign's shards, checked
// to be bench results of one campaign and gathered per planner. Its own
// file (library dqp_bench_shards) so that the fuzz build fuzzes this very
// reader (tests/fuzz/fuzz_merge.cpp). Host only: throws InputError.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dqp::sim {

// bench --json's one layout, whatever the planner count.
inline constexpr const char* kBenchSchema = "dqp-bench/2";
// A parsed result takes some 19 times its text in memory: 32 MiB of shards
// (about 25,000 mission runs) stay within a few hundred MB.
inline constexpr std::size_t kMaxMergeBytes = std::size_t{32} << 20;

struct BenchShards {
  nlohmann::json config;       // the campaign's options (bench --json "config"), shared by every shard
  std::string mode, world;     // of the first shard (config holds them too)
  std::string options;         // what the runs changed from the defaults, as bench's summary line names it
  std::vector<std::string> planners;
  std::vector<std::vector<nlohmann::json>> runs;  // per planner; every run an object with "seed" and "exit_code"
  std::size_t bytes = 0;       // of all shards read so far
};

// Adds one shard's text (`name` for messages). Throws InputError when it is
// not a bench result of schema kBenchSchema, belongs to another campaign
// (any option but --shard and the outputs differs), or the shards together
// pass kMaxMergeBytes.
void add_bench_shard(BenchShards& shards, const std::string& name, const std::string& text);

// Sorts each planner's runs by seed; throws InputError on a seed that is in
// two shards or a merge of nothing.
void finish_bench_shards(BenchShards& shards);

// The files, each checked (host::check_input_file) and held to kMaxMergeBytes.
BenchShards read_bench_shards(const std::vector<std::string>& files);

}  // namespace dqp::sim
