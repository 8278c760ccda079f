#pragma once
// Quadrotor rigid body and its cascaded controller, with Eigen.
// State: position, velocity (world), attitude quaternion (body to world),
// body rates, and the actuators' actual collective thrust and body torques,
// which follow their commands with a first-order motor lag and saturate.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <dqp/mission/mission.hpp>
#include <dqp/rng.hpp>

namespace dqp::sim {

struct QuadParams {
  double mass = 1.5;                                  // kg
  Eigen::Vector3d inertia{0.029, 0.029, 0.055};       // kg m^2 (diagonal)
  double max_thrust = 30.0;                           // N, collective (2x hover)
  double min_thrust = 0.5;                            // N
  Eigen::Vector3d max_torque{1.2, 1.2, 0.3};          // N m
  double drag = 0.25;                                 // N per m/s, linear
  double motor_tau = 0.03;                            // s, first-order lag of thrust and torques
  double gravity = 9.81;
};

struct QuadState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector4d act = Eigen::Vector4d::Zero();      // thrust, torque x, y, z (actual)
  double yaw() const;
};

class Quadrotor {
 public:
  explicit Quadrotor(const QuadParams& params = {}) : params_(params) {}
  const QuadParams& params() const { return params_; }
  QuadState& state() { return state_; }
  const QuadState& state() const { return state_; }
  // Hovering at p: thrust equal to the weight.
  void hover_at(const Eigen::Vector3d& p);
  // One fixed RK4 step of dt with command (thrust, torques) and an external force.
  void step(double dt, const Eigen::Vector4d& command, const Eigen::Vector3d& external_force);

 private:
  using Vec17 = Eigen::Matrix<double, 17, 1>;
  Vec17 pack(const QuadState& s) const;
  QuadState unpack(const Vec17& x) const;
  Vec17 derivative(const Vec17& x, const Eigen::Vector4d& command, const Eigen::Vector3d& force) const;
  QuadParams params_;
  QuadState state_;
};

struct ControllerGains {
  double kp = 6.0;                                 // 1/s^2, position
  double kv = 4.5;                                 // 1/s, velocity
  double max_accel = 6.0;                          // m/s^2, horizontal command limit
  // m/s: the horizontal speed the position loop may ask for, as a flight
  // controller's velocity limit (PX4's MPC_XY_VEL_MAX): the setpoint's pull
  // toward a point ahead adds to its velocity, and this keeps the sum to it.
  double max_speed = 1e9;
  Eigen::Vector3d k_attitude{4.0, 4.0, 1.0};       // N m / rad
  Eigen::Vector3d k_rate{0.4, 0.4, 0.15};          // N m s / rad
  double max_yaw_step = M_PI / 3;                  // rad: yaw asked for beyond the current one
};

// Position/velocity loop -> thrust vector -> attitude and rate loop (geometric
// controller on SO(3)) -> collective thrust and body torques.
class Controller {
 public:
  explicit Controller(const ControllerGains& g = {}) : gains_(g) {}
  Eigen::Vector4d command(const QuadState& s, const QuadParams& p, const Setpoint& sp) const;

 private:
  ControllerGains gains_;
};

// Optional wind: gusts of random direction and strength (mean `strength` N)
// changing every few seconds, smoothed so the force is continuous.
class Wind {
 public:
  Wind(double strength, std::uint64_t seed) : strength_(strength), rng_(seed, 0x3171dULL) {}
  Eigen::Vector3d force(double t, double dt);

 private:
  double strength_;
  Rng rng_;
  double next_change_ = 0.0;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d current_ = Eigen::Vector3d::Zero();
};

}  // namespace dqp::sim
