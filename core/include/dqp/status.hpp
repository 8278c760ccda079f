#pragma once
// Every fallible core call returns a Status; core never throws. The type
// itself is [[nodiscard]]: no call that returns one can be ignored silently
// (the one error idiom of onboard code; a deliberate discard says (void)).

namespace dqp {

enum class [[nodiscard]] Status {
  kOk = 0,
  kNoPath,             // planner ran to its caps without a collision-free path
  kCapacityExceeded,   // a map, path or tree larger than the compile-time capacity
  kInvalidArgument,    // malformed parameters (non-positive sizes, NaN, ...)
  kStartInvalid,       // start outside the map or inside the inflated obstacles
  kGoalInvalid,        // goal outside the map or inside the inflated obstacles
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kNoPath: return "no path within the planner's caps";
    case Status::kCapacityExceeded: return "capacity exceeded";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kStartInvalid: return "start is outside the map or inside an (inflated) obstacle";
    case Status::kGoalInvalid: return "goal is outside the map or inside an (inflated) obstacle";
  }
  return "unknown status";
}

}  // namespace dqp
