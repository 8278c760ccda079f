#include <dqp/sim/moving_world.hpp>

#include <algorithm>

namespace dqp::sim {

double WorldCaster::cast(double x, double y, double angle, double max_range) const {
  const double to_wall = truth_.raycast(x, y, angle, max_range);
  return poses_.empty() ? to_wall : movers_ray(poses_, Vec2(x, y), angle, to_wall);
}

void MoverContacts::check(const std::vector<Mover>& movers, double t, const Vec3& p, const Vec3& v, double robot_radius) {
  touching_.resize(movers.size(), false);
  const Vec2 uav = p.head<2>();
  for (std::size_t i = 0; i < movers.size(); ++i) {
    const MoverPose pose = movers[i].pose_at(t);
    const bool touches = pose.distance(uav) < robot_radius;
    if (touches && !touching_[i]) {
      const Vec2 towards = pose.centre - uav;
      MoverContact c;
      c.t_s = t;
      c.mover = static_cast<int>(i);
      c.kind = movers[i].kind;
      c.where = p;
      c.closing_mps = towards.norm() > 0.0 ? v.head<2>().dot(towards.normalized()) : v.head<2>().norm();
      c.uav_fault = c.closing_mps > kFaultSpeed;
      contacts_.push_back(c);
    }
    touching_[i] = touches;
  }
}

int MoverContacts::uav_fault() const {
  return static_cast<int>(std::count_if(contacts_.begin(), contacts_.end(), [](const MoverContact& c) { return c.uav_fault; }));
}

nlohmann::json MoverContacts::to_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const MoverContact& c : contacts_)
    list.push_back({{"t_s", c.t_s}, {"mover", c.mover}, {"kind", c.kind}, {"x", c.where.x()}, {"y", c.where.y()},
                    {"closing_mps", c.closing_mps}, {"fault", c.uav_fault ? "uav" : "mover"}});
  return {{"uav_fault", uav_fault()}, {"mover_fault", mover_fault()}, {"contacts", list}};
}

}  // namespace dqp::sim
