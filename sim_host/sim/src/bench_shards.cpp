#include <dqp/sim/bench_shards.hpp>

#include <algorithm>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/map_io.hpp>

namespace dqp::sim {

namespace {

// Shards of one campaign ran with the same options (but --shard and where
// their results went): anything else would summarise two experiments as one.
void refuse_other_campaign(const std::string& name, const nlohmann::json& first, const nlohmann::json& other) {
  for (const auto& [key, value] : first.items()) {
    const std::string theirs = other.contains(key) ? other[key].dump() : "(not set)";
    if (theirs != value.dump())
      throw host::InputError("--merge " + name + ": ran with --" + key + " " + theirs + ", the first shard with " + value.dump() +
                       ": shards of one campaign must share every option but --shard");
  }
  for (const auto& [key, value] : other.items())
    if (!first.contains(key))
      throw host::InputError("--merge " + name + ": ran with --" + key + " " + value.dump() +
                       ", the first shard without it: shards of one campaign must share every option but --shard");
}

bool is_run(const nlohmann::json& r) {
  return r.is_object() && r.contains("seed") && r["seed"].is_number_unsigned() && r.contains("exit_code") &&
         r["exit_code"].is_number_integer() && r.contains("result") && r["result"].is_object();
}

void add_summary(BenchShards& shards, const std::string& name, const nlohmann::json& summary) {
  auto is_text = [&](const char* key) { return summary.contains(key) && summary[key].is_string(); };
  if (!summary.is_object() || !summary.contains("runs") || !summary["runs"].is_array() || !is_text("planner") ||
      !is_text("mode") || !is_text("world"))
    throw host::InputError("--merge " + name + ": not a bench result (no planner, mode, world and runs)");
  if (shards.mode.empty()) {
    shards.mode = summary["mode"].get<std::string>(), shards.world = summary["world"].get<std::string>();
    if (is_text("options")) shards.options = summary["options"].get<std::string>();
  }
  const std::string planner = summary["planner"].get<std::string>();
  const auto it = std::find(shards.planners.begin(), shards.planners.end(), planner);
  const std::size_t k = static_cast<std::size_t>(it - shards.planners.begin());
  if (it == shards.planners.end()) shards.planners.push_back(planner), shards.runs.emplace_back();
  for (const nlohmann::json& r : summary["runs"]) {
    if (!is_run(r)) throw host::InputError("--merge " + name + ": a run of " + planner.substr(0, 40) + " without a seed, an exit code and a result");
    shards.runs[k].push_back(r);
  }
}

}  // namespace

void add_bench_shard(BenchShards& shards, const std::string& name, const std::string& text) {
  shards.bytes += text.size();
  if (shards.bytes > kMaxMergeBytes)
    throw host::InputError("--merge: the shards hold more than " + std::to_string(kMaxMergeBytes >> 20) +
                     " MiB together, over the limit of one merge (some 25,000 mission runs): merge fewer or smaller shards");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw host::InputError("--merge " + name + ": not a bench result (" + e.what() + ")");
  }
  if (!doc.is_object() || !doc.contains("schema") || doc["schema"] != kBenchSchema || !doc.contains("planners") ||
      !doc["planners"].is_array() || !doc.contains("config") || !doc["config"].is_object())
    throw host::InputError("--merge " + name + ": not a bench result of schema " + kBenchSchema +
                     " (no schema, config and planners; made by another version of dqp-sim?)");
  if (shards.config.is_null()) shards.config = doc["config"];
  else refuse_other_campaign(name, shards.config, doc["config"]);
  for (const nlohmann::json& summary : doc["planners"]) add_summary(shards, name, summary);
}

void finish_bench_shards(BenchShards& shards) {
  if (shards.planners.empty()) throw host::InputError("--merge: the shards hold no planner's runs");
  for (std::size_t p = 0; p < shards.planners.size(); ++p) {
    auto& runs = shards.runs[p];
    std::sort(runs.begin(), runs.end(), [](const nlohmann::json& x, const nlohmann::json& y) {
      return x["seed"].get<std::uint64_t>() < y["seed"].get<std::uint64_t>();
    });
    for (std::size_t k = 1; k < runs.size(); ++k)
      if (runs[k]["seed"] == runs[k - 1]["seed"])
        throw host::InputError("--merge: " + shards.planners[p].substr(0, 40) + " seed " + runs[k]["seed"].dump() + " is in two shards");
  }
}

BenchShards read_bench_shards(const std::vector<std::string>& files) {
  BenchShards shards;
  for (const std::string& file : files) add_bench_shard(shards, file, host::read_input_file(file, kMaxMergeBytes));
  finish_bench_shards(shards);
  return shards;
}

}  // namespace dqp::sim
