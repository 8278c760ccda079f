#pragma once
// The world as the simulated vehicle meets it: the static truth and the
// movers. What the LIDAR sees of it at a scan's time, and the contacts
// between the UAV and the movers.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <dqp/geometry.hpp>
#include <dqp/sim/lidar.hpp>
#include <dqp/sim/movers.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

// Rays against the truth and the movers where they are at the scan's time.
class WorldCaster final : public RayCaster {
 public:
  WorldCaster(const TruthMap& truth, const std::vector<Mover>& movers) : truth_(truth), movers_(movers) {}
  void set_time(double t) override { poses_ = poses_at(movers_, t); }
  double cast(double x, double y, double angle, double max_range) const override;

 private:
  const TruthMap& truth_;
  const std::vector<Mover>& movers_;
  std::vector<MoverPose> poses_;
};

// One contact: the UAV came closer to a mover than its own radius (a disc
// mover: closer than the two radii). The UAV's doing when it was moving
// toward the mover at that moment; else the mover ran into it.
struct MoverContact {
  double t_s = 0.0;
  int mover = 0;          // index in the world's movers
  std::string kind;
  Vec3 where = Vec3::Zero();  // the UAV's position
  double closing_mps = 0.0;   // the UAV's speed toward the mover
  bool uav_fault = false;
};

// Contacts, each counted once from touching to parting. A contact does not
// end the flight: a walker bumped or a drone grazed is counted, and the
// mission goes on (collisions with the static world end it).
class MoverContacts {
 public:
  // The UAV moving faster than this toward a mover at contact caused it.
  static constexpr double kFaultSpeed = 0.1;  // m/s: above a hover's drift

  // Called every physics step with the UAV's position and velocity.
  void check(const std::vector<Mover>& movers, double t, const Vec3& p, const Vec3& v, double robot_radius);
  const std::vector<MoverContact>& list() const { return contacts_; }
  int uav_fault() const;
  int mover_fault() const { return static_cast<int>(contacts_.size()) - uav_fault(); }
  nlohmann::json to_json() const;

 private:
  std::vector<MoverContact> contacts_;
  std::vector<bool> touching_;
};

}  // namespace dqp::sim
