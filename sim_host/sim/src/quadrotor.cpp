#include <dqp/sim/quadrotor.hpp>

#include <algorithm>
#include <cmath>

namespace dqp::sim {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::Vector4d;

double QuadState::yaw() const {
  const Matrix3d r = q.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

void Quadrotor::hover_at(const Vector3d& p) {
  state_ = QuadState{};
  state_.p = p;
  state_.act = Vector4d(params_.mass * params_.gravity, 0, 0, 0);
}

Quadrotor::Vec17 Quadrotor::pack(const QuadState& s) const {
  Vec17 x;
  x << s.p, s.v, s.q.w(), s.q.x(), s.q.y(), s.q.z(), s.w, s.act;
  return x;
}

QuadState Quadrotor::unpack(const Vec17& x) const {
  QuadState s;
  s.p = x.segment<3>(0);
  s.v = x.segment<3>(3);
  s.q = Quaterniond(x(6), x(7), x(8), x(9)).normalized();
  s.w = x.segment<3>(10);
  s.act = x.segment<4>(13);
  return s;
}

Quadrotor::Vec17 Quadrotor::derivative(const Vec17& x, const Vector4d& command, const Vector3d& force) const {
  const QuadState s = unpack(x);
  const QuadParams& P = params_;
  // Actuators: first-order lag towards the saturated command; what acts on
  // the body is the (saturated) actual value.
  Vector4d limited = command;
  limited(0) = std::clamp(command(0), P.min_thrust, P.max_thrust);
  for (int i = 0; i < 3; ++i) limited(i + 1) = std::clamp(command(i + 1), -P.max_torque(i), P.max_torque(i));
  const Vector4d act_dot = (limited - s.act) / P.motor_tau;
  const double thrust = std::clamp(s.act(0), P.min_thrust, P.max_thrust);
  const Vector3d torque = s.act.tail<3>();

  const Matrix3d r = s.q.toRotationMatrix();
  const Vector3d accel = (r * Vector3d(0, 0, thrust) - P.drag * s.v + force) / P.mass - Vector3d(0, 0, P.gravity);
  const Vector3d jw = P.inertia.cwiseProduct(s.w);
  const Vector3d w_dot = (torque - s.w.cross(jw)).cwiseQuotient(P.inertia);
  const Quaterniond omega(0, s.w.x(), s.w.y(), s.w.z());
  const Quaterniond q_dot_half = s.q * omega;  // q_dot = 0.5 q (x) (0, w)

  Vec17 dx;
  dx << s.v, accel, 0.5 * q_dot_half.w(), 0.5 * q_dot_half.x(), 0.5 * q_dot_half.y(), 0.5 * q_dot_half.z(), w_dot,
      act_dot;
  return dx;
}

void Quadrotor::step(double dt, const Vector4d& command, const Vector3d& external_force) {
  const Vec17 x = pack(state_);
  const Vec17 k1 = derivative(x, command, external_force);
  const Vec17 k2 = derivative(x + 0.5 * dt * k1, command, external_force);
  const Vec17 k3 = derivative(x + 0.5 * dt * k2, command, external_force);
  const Vec17 k4 = derivative(x + dt * k3, command, external_force);
  state_ = unpack(x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
}

Vector4d Controller::command(const QuadState& s, const QuadParams& p, const Setpoint& sp) const {
  // Outer loop: acceleration from position and velocity errors.
  // As a cascade: the velocity that closes the position error, held to the
  // speed limit, then the acceleration that reaches it (unlimited, this is
  // kp * position error + kv * velocity error).
  Vector3d v_ref = sp.velocity + (gains_.kp / gains_.kv) * (sp.position - s.p);
  const double speed = std::hypot(v_ref.x(), v_ref.y());
  if (speed > gains_.max_speed) v_ref.head<2>() *= gains_.max_speed / speed;
  Vector3d a = gains_.kv * (v_ref - s.v);
  const double horizontal = std::hypot(a.x(), a.y());
  if (horizontal > gains_.max_accel) a.head<2>() *= gains_.max_accel / horizontal;
  a.z() = std::clamp(a.z(), -0.5 * p.gravity, p.gravity);
  // Thrust vector, compensating gravity and drag.
  const Vector3d f = p.mass * (a + Vector3d(0, 0, p.gravity)) + p.drag * s.v;
  const Matrix3d r = s.q.toRotationMatrix();
  const double thrust = f.dot(r.col(2));
  // Desired attitude: body z along f, body x towards the desired yaw, but at
  // most max_yaw_step from the current yaw: near a 180-degree attitude error the
  // SO(3) error below vanishes, and with it the tilt correction (a replan that
  // reverses direction would otherwise leave the vehicle coasting on).
  const Vector3d b3 = f.normalized();
  const double yaw_now = std::atan2(r(1, 0), r(0, 0));
  const double yaw_error = std::remainder(sp.yaw - yaw_now, 2.0 * M_PI);
  const double yaw_ref = yaw_now + std::clamp(yaw_error, -gains_.max_yaw_step, gains_.max_yaw_step);
  const Vector3d heading(std::cos(yaw_ref), std::sin(yaw_ref), 0.0);
  Vector3d b2 = b3.cross(heading);
  if (b2.norm() < 1e-6) b2 = b3.cross(Vector3d::UnitX());
  b2.normalize();
  Matrix3d rd;
  rd.col(0) = b2.cross(b3);
  rd.col(1) = b2;
  rd.col(2) = b3;
  // Attitude error on SO(3): e_R = 0.5 vee(Rd^T R - R^T Rd).
  const Matrix3d e = 0.5 * (rd.transpose() * r - r.transpose() * rd);
  const Vector3d e_r(e(2, 1), e(0, 2), e(1, 0));
  const Vector3d torque =
      -gains_.k_attitude.cwiseProduct(e_r) - gains_.k_rate.cwiseProduct(s.w) + s.w.cross(p.inertia.cwiseProduct(s.w));
  return Vector4d(thrust, torque.x(), torque.y(), torque.z());
}

Vector3d Wind::force(double t, double dt) {
  if (strength_ <= 0.0) return Vector3d::Zero();
  if (t >= next_change_) {
    const double angle = rng_.uniform(0.0, 2.0 * M_PI);
    const double magnitude = strength_ * rng_.uniform(0.5, 1.5);
    target_ = Vector3d(std::cos(angle), std::sin(angle), 0.0) * magnitude;
    next_change_ = t + rng_.uniform(1.0, 4.0);
  }
  current_ += (target_ - current_) * std::min(1.0, dt / 0.5);  // 0.5 s smoothing
  return current_;
}

}  // namespace dqp::sim
