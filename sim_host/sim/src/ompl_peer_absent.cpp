// ompl_peer.hpp in a dqp-sim built without OMPL (DQP_WITH_OMPL=OFF): the
// cross builds, whose sysroot has no OMPL. Every ompl- name is refused.
#include <dqp/host/input_error.hpp>
#include <dqp/sim/ompl_peer.hpp>

namespace dqp::sim {

bool have_ompl() { return false; }

const char* ompl_planner_names() { return "(no OMPL peers: this dqp-sim was built without OMPL; ./dqp bench builds them in)"; }

bool parse_ompl_planner(const std::string& name, OmplSpec&) {
  if (name.rfind("ompl-", 0) != 0) return false;
  throw host::InputError("--planner '" + name.substr(0, 40) + "': this dqp-sim was built without OMPL (DQP_WITH_OMPL=OFF; ./dqp bench installs libompl-dev and builds them in)");
}

std::shared_ptr<Planner> make_ompl_planner(const OmplSpec&) { return nullptr; }

}  // namespace dqp::sim
