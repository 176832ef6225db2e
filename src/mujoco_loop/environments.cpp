// The world's environments (see environments.hpp).
#include "environments.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "agonist/validation.hpp"

namespace agonist::sim {

namespace {

void check_model(const mjModel* model, const char* owner) {
  if (model == nullptr) throw ConfigError(std::string(owner) + ": model must not be null");
}

}  // namespace

JointSpringDamper::JointSpringDamper(const mjModel* model, int dof, int qpos, double stiffness, double damping,
                                     double contact_angle, bool unilateral)
    : dof_(dof),
      qpos_(qpos),
      stiffness_(stiffness),
      damping_(damping),
      contact_angle_(contact_angle),
      unilateral_(unilateral) {
  const char* owner = "sim.JointSpringDamper";
  check_model(model, owner);
  if (dof < 0 || dof >= model->nv) detail::throw_config_error(owner, "dof", "an index of qvel", dof);
  if (qpos < 0 || qpos >= model->nq) detail::throw_config_error(owner, "qpos", "an index of qpos", qpos);
  detail::require_non_negative(owner, "stiffness (K_env) [N m/rad]", stiffness);
  detail::require_non_negative(owner, "damping (D_env) [N m s/rad]", damping);
  detail::require_finite(owner, "contact_angle (theta_c) [rad]", contact_angle);
}

double JointSpringDamper::spring_torque(const mjData* data) const {
  const double penetration = data->qpos[qpos_] - contact_angle_;
  if (unilateral_ && penetration <= 0.0) return 0.0;
  const double torque = stiffness_ * penetration + damping_ * data->qvel[dof_];
  return unilateral_ ? std::max(torque, 0.0) : torque;
}

void JointSpringDamper::apply(const mjModel*, mjData* data) { data->qfrc_applied[dof_] -= spring_torque(data); }

double JointSpringDamper::reading(const mjModel*, const mjData* data) { return spring_torque(data); }

RadialSpringDamper::RadialSpringDamper(const mjModel* model, int body, const Eigen::Vector3d& offset,
                                       const Eigen::Vector3d& center, double radius, double stiffness, double damping)
    : body_(body), offset_(offset), center_(center), radius_(radius), stiffness_(stiffness), damping_(damping) {
  const char* owner = "sim.RadialSpringDamper";
  check_model(model, owner);
  if (body < 0 || body >= model->nbody) detail::throw_config_error(owner, "body", "a body id of the world", body);
  detail::require_finite_entries(owner, "offset [m]", offset);
  detail::require_finite_entries(owner, "center [m]", center);
  detail::require_positive(owner, "radius (R) [m]", radius);
  detail::require_non_negative(owner, "stiffness (K) [N/m]", stiffness);
  detail::require_non_negative(owner, "damping (D) [N s/m]", damping);
  jacobian_.resize(3, model->nv);
}

RadialSpringDamper::Radial RadialSpringDamper::radial(const mjModel* model, const mjData* data) {
  Radial at;
  mju_mulMatVec3(at.point.data(), data->xmat + 9 * body_, offset_.data());
  mju_addTo3(at.point.data(), data->xpos + 3 * body_);
  mj_jac(model, data, jacobian_.data(), nullptr, at.point.data(), body_);
  Eigen::Vector3d velocity;
  mju_mulMatVec(velocity.data(), jacobian_.data(), data->qvel, 3, model->nv);
  const double dx = at.point[0] - center_[0], dy = at.point[1] - center_[1];
  at.radius = std::hypot(dx, dy);
  at.direction.setZero();
  if (at.radius > 1e-12) at.direction.head<2>() << dx / at.radius, dy / at.radius;
  at.rate = mju_dot3(velocity.data(), at.direction.data());
  return at;
}

void RadialSpringDamper::apply(const mjModel* model, mjData* data) {
  const Radial at = radial(model, data);
  const Eigen::Vector3d force = -normal_force(at) * at.direction;
  const double torque[3] = {0.0, 0.0, 0.0};
  mj_applyFT(model, data, force.data(), torque, at.point.data(), body_, data->qfrc_applied);
}

double RadialSpringDamper::reading(const mjModel* model, const mjData* data) { return normal_force(radial(model, data)); }

}  // namespace agonist::sim
