#pragma once
// The worlds compiled into dqp-sim (sim_host/worlds/*.json, embedded at build time).
#include <vector>

namespace dqp::sim {

struct BuiltinWorld {
  const char* name;  // file name without .json: "indoor", "outdoor"
  const char* json;
};

const std::vector<BuiltinWorld>& builtin_worlds();

}  // namespace dqp::sim
