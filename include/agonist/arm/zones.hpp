// agonist control tree: keep-out and keep-in zones for the whole arm (docs/theory.md, "Zones"):
// the arm's links as capsules, the zones as boxes, spheres and cylinders, and a passive, bounded
// barrier on the nearest points that any composition takes like any other task.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agonist/validation.hpp"
#include "agonist/zone.hpp"
#include "agonist/arm/tasks.hpp"

namespace agonist {

/// A link as a capsule: the segment from `start` to `end` [m], in the coordinates of the model's
/// frame `frame`, swept by a sphere of `radius` [m].
struct LinkCapsule {
  std::string frame;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// The barrier's law on a clearance d [m] (capsule surface to zone surface, positive where the
/// capsule is where it should be): within the margin delta a force f(d) = min(k (delta - d),
/// F_max) pushes the capsule's nearest point along the clearance's gradient n, with the potential
/// V(d) = integral_d^delta f(s) ds, and a damper -b s(d) d' along n with s = min(1, (delta -
/// d) / delta) (0 at the margin) takes energy out. The force is bounded by F_max everywhere,
/// also past the surface (where V grows linearly).
struct ZoneBarrierOptions {
  double margin = 0.05;     ///< delta [m], > 0
  double max_force = 50.0;  ///< F_max [N], > 0
  double stiffness = 0.0;   ///< k [N/m], > 0; 0 selects F_max / delta (F_max at contact)
  double damping = -1.0;    ///< b [N s/m], >= 0; negative selects 0.05 s x k
};

/// Zones against the capsules of an arm: every (capsule, zone) pair is a barrier (ZoneBarrierOptions)
/// on the pair's clearance. Keep-out: d = min over the segment of the zone's signed distance,
/// minus the radius; the signed distance of a convex zone is convex along the segment, so the
/// nearest point is found by golden-section search. Keep-in: d = -(max over the segment of the
/// signed distance) - radius, at an end of the segment (a convex function's maximum on a
/// segment). The torque is the sum of J_p^T n f over the active pairs, J_p the translation
/// Jacobian of the capsule's nearest point; the stored energy is the sum of V. Per-tick calls
/// allocate nothing.
class ZoneBarrier : public Task {
 public:
  /// Golden-section steps along a segment: the bracket shrinks to 0.618^40 (4e-9) of its length.
  static constexpr int kSearchSteps = 40;
  /// b = this time [s] x k when no damping is given.
  static constexpr double kDampingTime = 0.05;

  ZoneBarrier(const RobotModel& model, std::vector<LinkCapsule> capsules, std::vector<Zone> zones,
              const ZoneBarrierOptions& options = ZoneBarrierOptions(), std::string name = "zones")
      : Task(std::move(name), 0, model.nv()), capsules_(std::move(capsules)), zones_(std::move(zones)), options_(options) {
    const std::string owner = "ZoneBarrier";
    detail::require_positive(owner, "margin [m]", options_.margin);
    detail::require_positive(owner, "max_force [N]", options_.max_force);
    if (options_.stiffness == 0.0) options_.stiffness = options_.max_force / options_.margin;
    detail::require_positive(owner, "stiffness [N/m]", options_.stiffness);
    if (options_.damping < 0.0) options_.damping = kDampingTime * options_.stiffness;
    detail::require_non_negative(owner, "damping [N s/m]", options_.damping);
    if (capsules_.empty()) throw ConfigError(owner + ": capsules must name at least one link, got none");
    for (std::size_t i = 0; i < capsules_.size(); ++i) {
      const LinkCapsule& capsule = capsules_[i];
      const std::string field = "capsules[" + std::to_string(i) + "]";
      frames_.push_back(model.frame_id(capsule.frame));
      if (!capsule.start.allFinite() || !capsule.end.allFinite())
        throw ConfigError(owner + ": " + field + " ('" + capsule.frame + "'): start and end [m] must be finite");
      detail::require_non_negative(owner, field + ".radius [m]", capsule.radius);
    }
    for (std::size_t j = 0; j < zones_.size(); ++j)
      zones_[j].validate(owner, "zones[" + std::to_string(j) + "] ('" + zones_[j].name + "')");
    const Eigen::Index pairs = static_cast<Eigen::Index>(capsules_.size() * zones_.size());
    clearance_ = Eigen::VectorXd::Constant(pairs, std::numeric_limits<double>::infinity());
    force_ = Eigen::VectorXd::Zero(pairs);
    point_jacobian_ = RobotModel::Matrix6X::Zero(6, model.nv());
  }

  void update(const TickContext& context) noexcept override {
    const RobotModel& model = context.model;
    torque_.setZero();
    energy_ = 0.0;
    force_.setZero();
    Eigen::Index pair = 0;
    for (std::size_t i = 0; i < capsules_.size(); ++i) {
      const LinkCapsule& capsule = capsules_[i];
      const Eigen::Index frame = frames_[i];
      Eigen::Vector3d origin;
      Eigen::Matrix3d rotation;
      model.frame_pose(frame, Eigen::Vector3d::Zero(), origin, rotation);
      const Eigen::Vector3d start = origin + rotation * capsule.start;
      const Eigen::Vector3d axis = rotation * (capsule.end - capsule.start);
      for (const Zone& zone : zones_) {
        double along = 0.0;
        Eigen::Vector3d normal;
        const double clearance = zone.keep_in ? inner_clearance(zone, start, axis, along, normal)
                                              : outer_clearance(zone, start, axis, along, normal);
        clearance_[pair] = clearance - capsule.radius;
        if (clearance_[pair] < options_.margin) {
          const Eigen::Vector3d offset = capsule.start + along * (capsule.end - capsule.start);
          model.frame_jacobian(frame, offset, point_jacobian_);
          const double rate = normal.dot(point_jacobian_.topRows<3>() * model.dq());
          const double depth = options_.margin - clearance_[pair];
          const double shape = std::min(1.0, depth / options_.margin);
          force_[pair] = spring_force(clearance_[pair]) - options_.damping * shape * rate;
          torque_.noalias() += point_jacobian_.topRows<3>().transpose() * (force_[pair] * normal);
          energy_ += potential(clearance_[pair]);
        }
        ++pair;
      }
    }
  }

  FaultReason fault() const noexcept override { return FaultReason::none; }
  void reset() noexcept override {
    torque_.setZero();
    force_.setZero();
    energy_ = 0.0;
  }
  /// The sum of V over the pairs [J].
  double stored_energy() const noexcept override { return energy_; }

  std::vector<TelemetryField> telemetry_fields() const override {
    const Eigen::Index pairs = clearance_.size();
    return {{"clearance", pairs}, {"force", pairs}, {"energy", 1, false, true}};
  }
  void write_telemetry(double* out) const noexcept override {
    const Eigen::Index pairs = clearance_.size();
    Eigen::VectorXd::Map(out, pairs) = clearance_;
    Eigen::VectorXd::Map(out + pairs, pairs) = force_;
    out[2 * pairs] = energy_;
  }

  /// f(d) [N] of the spring alone, for a clearance d [m] (0 beyond the margin).
  double spring_force(double clearance) const noexcept {
    if (clearance >= options_.margin) return 0.0;
    return std::min(options_.stiffness * (options_.margin - clearance), options_.max_force);
  }
  /// V(d) [J] = integral_d^delta f(s) ds.
  double potential(double clearance) const noexcept {
    if (clearance >= options_.margin) return 0.0;
    const double depth = options_.margin - clearance, saturated_depth = options_.max_force / options_.stiffness;
    if (depth <= saturated_depth) return 0.5 * options_.stiffness * depth * depth;
    return 0.5 * options_.max_force * saturated_depth + options_.max_force * (depth - saturated_depth);
  }

  const std::vector<LinkCapsule>& capsules() const noexcept { return capsules_; }
  const std::vector<Zone>& zones() const noexcept { return zones_; }
  const ZoneBarrierOptions& options() const noexcept { return options_; }
  /// Each pair's clearance at the last tick [m], capsule-major (capsule i, zone j at i * zones + j).
  const Eigen::VectorXd& clearance() const noexcept { return clearance_; }
  /// Each pair's force along its normal at the last tick [N] (spring and damper; 0 when inactive).
  const Eigen::VectorXd& force() const noexcept { return force_; }

 private:
  /// min over t in [0, 1] of the zone's signed distance at start + t axis; `along` = t, `normal` its gradient.
  static double outer_clearance(const Zone& zone, const Eigen::Vector3d& start, const Eigen::Vector3d& axis,
                                double& along, Eigen::Vector3d& normal) noexcept {
    constexpr double kRatio = 0.6180339887498949;  // (sqrt(5) - 1) / 2
    double low = 0.0, high = 1.0;
    double left = high - kRatio * (high - low), right = low + kRatio * (high - low);
    Eigen::Vector3d gradient;
    double at_left = zone.signed_distance(start + left * axis, gradient);
    double at_right = zone.signed_distance(start + right * axis, gradient);
    for (int step = 0; step < kSearchSteps; ++step) {
      if (at_left <= at_right) {
        high = right;
        right = left;
        at_right = at_left;
        left = high - kRatio * (high - low);
        at_left = zone.signed_distance(start + left * axis, gradient);
      } else {
        low = left;
        left = right;
        at_left = at_right;
        right = low + kRatio * (high - low);
        at_right = zone.signed_distance(start + right * axis, gradient);
      }
    }
    along = 0.5 * (low + high);
    double best = zone.signed_distance(start + along * axis, normal);
    for (const double end : {0.0, 1.0}) {  // a minimum at an end of the segment
      const double at_end = zone.signed_distance(start + end * axis, gradient);
      if (at_end < best) {
        best = at_end;
        along = end;
        normal = gradient;
      }
    }
    return best;
  }

  /// -(max over the segment's ends of the zone's signed distance); `normal` = -its gradient.
  static double inner_clearance(const Zone& zone, const Eigen::Vector3d& start, const Eigen::Vector3d& axis,
                                double& along, Eigen::Vector3d& normal) noexcept {
    Eigen::Vector3d at_start_gradient, at_end_gradient;
    const double at_start = zone.signed_distance(start, at_start_gradient);
    const double at_end = zone.signed_distance(start + axis, at_end_gradient);
    along = at_end > at_start ? 1.0 : 0.0;
    normal = -(at_end > at_start ? at_end_gradient : at_start_gradient);
    return -std::max(at_start, at_end);
  }

  std::vector<LinkCapsule> capsules_;
  std::vector<Zone> zones_;
  ZoneBarrierOptions options_;
  std::vector<Eigen::Index> frames_;
  Eigen::VectorXd clearance_, force_;
  RobotModel::Matrix6X point_jacobian_;
  double energy_ = 0.0;
};

}  // namespace agonist
