// agonist: zones in the world (boxes, spheres and cylinders, keep-out or keep-in), their signed
// distance, and a target projected out of keep-out zones and into keep-in ones (docs/theory.md,
// "Zones"). The arm's barrier against them is include/agonist/arm/zones.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "agonist/validation.hpp"

namespace agonist {

enum class ZoneShape : std::uint8_t { box, sphere, cylinder };

/// A zone in the world: its shape, centre [m] and orientation (zone axes in world coordinates),
/// and its size [m]: a box's half-extents (x, y, z); a sphere's radius (size.x); a cylinder's
/// radius (size.x) and half-length along its own z (size.y). A keep-out zone keeps the capsules
/// outside it; a keep-in zone keeps them inside.
struct Zone {
  ZoneShape shape = ZoneShape::box;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  bool keep_in = false;
  std::string name = "zone";

  /// How many entries of `size` the shape reads: a box 3, a sphere 1, a cylinder 2.
  int sizes() const noexcept { return shape == ZoneShape::box ? 3 : shape == ZoneShape::sphere ? 1 : 2; }

  /// Throws ConfigError for `owner` naming `field` (e.g. "zones[0] ('box')") unless the centre is
  /// finite, the rotation a rotation matrix and every size the shape reads > 0.
  void validate(const std::string& owner, const std::string& field) const {
    if (!centre.allFinite()) throw ConfigError(owner + ": " + field + ": centre [m] must be finite");
    const double orthogonality = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
    if (!(orthogonality < 1e-9) || !(rotation.determinant() > 0.0))
      throw ConfigError(owner + ": " + field + ": rotation must be a rotation matrix");
    for (int k = 0; k < sizes(); ++k)
      detail::require_positive(owner, field + ".size[" + std::to_string(k) + "] [m]", size[k]);
  }

  /// The signed distance [m] of a world point to the zone's surface (negative inside) and its
  /// gradient (the outward unit normal; inside a box or a cylinder, that of the nearest face).
  double signed_distance(const Eigen::Vector3d& point, Eigen::Vector3d& gradient) const noexcept {
    Eigen::Vector3d local_gradient;
    const double distance = local_signed_distance(rotation.transpose() * (point - centre), local_gradient);
    gradient = rotation * local_gradient;
    return distance;
  }

  /// The same for a point and its gradient in the zone's own coordinates (about its centre).
  double local_signed_distance(const Eigen::Vector3d& local, Eigen::Vector3d& local_gradient) const noexcept {
    local_gradient = Eigen::Vector3d::UnitZ();
    double distance = 0.0;
    if (shape == ZoneShape::sphere) {
      const double norm = local.norm();
      if (norm > 0.0) local_gradient = local / norm;
      distance = norm - size.x();
    } else if (shape == ZoneShape::box) {
      const Eigen::Vector3d excess = local.cwiseAbs() - size;
      const Eigen::Vector3d outside = excess.cwiseMax(0.0);
      const double outside_norm = outside.norm();
      if (outside_norm > 0.0) {
        local_gradient = outside.cwiseProduct(local.cwiseSign()) / outside_norm;
        distance = outside_norm;
      } else {
        Eigen::Index axis = 0;
        distance = excess.maxCoeff(&axis);
        local_gradient = Eigen::Vector3d::Unit(axis) * (local[axis] < 0.0 ? -1.0 : 1.0);
      }
    } else {
      const double radial = std::hypot(local.x(), local.y());
      const Eigen::Vector2d excess(radial - size.x(), std::abs(local.z()) - size.y());
      const Eigen::Vector3d across = radial > 0.0 ? Eigen::Vector3d(local.x() / radial, local.y() / radial, 0.0)
                                                  : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d along = Eigen::Vector3d::UnitZ() * (local.z() < 0.0 ? -1.0 : 1.0);
      const Eigen::Vector2d outside = excess.cwiseMax(0.0);
      const double outside_norm = outside.norm();
      if (outside_norm > 0.0) {
        local_gradient = (outside.x() * across + outside.y() * along) / outside_norm;
        distance = outside_norm;
      } else {
        distance = excess.maxCoeff();
        local_gradient = excess.x() >= excess.y() ? across : along;
      }
    }
    return distance;
  }
};

/// Moves a target [m] out of keep-out zones and into keep-in zones by a margin m, zone after zone
/// in their order (docs/theory.md, "Zones"):
/// - keep-out, the target within m of the zone (outside it): along the signed distance's gradient
///   onto the surface at distance m, continuous (the offset surface has rounded edges); with a
///   blend w > 0 (w <= m), a target at distance d within w of m is moved to
///   m + (d - m + w)^2 / (4 w) instead, which meets d and m with equal slopes, so that the
///   projected target's velocity is continuous where the target enters and leaves the blend (a
///   hard projection turns it a corner there: its normal component drops to zero in one tick);
/// - keep-out, the target inside: out through a face to distance m from it, the face held with
///   hysteresis: the nearest face is taken only when it is nearer than the held one by more than
///   `hysteresis` (so a target crossing the medial axis, where two faces are equally near, moves to
///   the other face once, and noise there does not make it jump back and forth); a sphere's, and
///   a cylinder's mantle, direction from the axis is held likewise where the target is on it;
/// - keep-in: clamped to at least m inside the surface (continuous).
/// The target's velocity loses its component along the normal of every face it was moved onto
/// (within the blend, the part 1 - (d - m + w) / (2 w) of it, the blend's slope).
/// project() is noexcept and allocates nothing.
class TargetProjection {
 public:
  TargetProjection() = default;

  /// `zones`, the margin m [m] (> 0; below every keep-in zone's smallest size), the hysteresis
  /// [m] (>= 0) and the blend w [m] (0 <= w <= m; 0: the hard projection). Throws ConfigError
  /// naming the field.
  TargetProjection(std::vector<Zone> zones, double margin, double hysteresis, double blend = 0.0)
      : zones_(std::move(zones)), margin_(margin), hysteresis_(hysteresis), blend_(blend) {
    const std::string owner = "TargetProjection";
    detail::require_positive(owner, "margin [m]", margin_);
    detail::require_non_negative(owner, "hysteresis [m]", hysteresis_);
    detail::require_non_negative(owner, "blend [m]", blend_);
    if (!(blend_ <= margin_))
      detail::throw_config_error(owner, "blend [m]", "at most the margin " + detail::format_value(margin_) + " m",
                                 blend_);
    for (std::size_t j = 0; j < zones_.size(); ++j) {
      const Zone& zone = zones_[j];
      zone.validate(owner, "zones[" + std::to_string(j) + "] ('" + zone.name + "')");
      const double smallest = zone.size.head(zone.sizes()).minCoeff();
      if (zone.keep_in && !(margin_ < smallest))
        detail::throw_config_error(owner, "margin [m]", "below keep-in zone '" + zone.name + "''s smallest size " +
                                                             detail::format_value(smallest) + " m", margin_);
    }
    held_face_.assign(zones_.size(), -1);
    held_direction_.assign(zones_.size(), Eigen::Vector3d::UnitX());
  }

  /// The projected target [m] for `target` [m]; `velocity` [m/s] is projected in place.
  Eigen::Vector3d project(const Eigen::Vector3d& target, Eigen::Vector3d& velocity) noexcept {
    Eigen::Vector3d point = target;
    active_ = false;
    for (std::size_t j = 0; j < zones_.size(); ++j) {
      const Zone& zone = zones_[j];
      Eigen::Vector3d local = zone.rotation.transpose() * (point - zone.centre);
      Eigen::Vector3d local_velocity = zone.rotation.transpose() * velocity;
      const bool moved = zone.keep_in ? keep_inside(zone, local, local_velocity)
                                      : keep_outside(zone, j, local, local_velocity);
      if (!moved) continue;
      active_ = true;
      point = zone.centre + zone.rotation * local;
      velocity = zone.rotation * local_velocity;
    }
    return point;
  }

  /// Whether the last project() moved the target.
  bool active() const noexcept { return active_; }
  const std::vector<Zone>& zones() const noexcept { return zones_; }
  double margin() const noexcept { return margin_; }
  double hysteresis() const noexcept { return hysteresis_; }
  double blend() const noexcept { return blend_; }
  /// Forgets the held faces and directions.
  void reset() noexcept {
    std::fill(held_face_.begin(), held_face_.end(), -1);
    active_ = false;
  }

 private:
  /// Removes the component of `velocity` along the unit `normal`.
  static void slide(Eigen::Vector3d& velocity, const Eigen::Vector3d& normal) noexcept {
    velocity -= velocity.dot(normal) * normal;
  }

  /// The face held, or the nearest one if it is nearer by more than the hysteresis: face f of
  /// `depths` (each the distance to leave through it [m]).
  template <int Faces>
  int choose_face(std::size_t zone, const std::array<double, Faces>& depths) noexcept {
    int nearest = 0;
    for (int f = 1; f < Faces; ++f)
      if (depths[static_cast<std::size_t>(f)] < depths[static_cast<std::size_t>(nearest)]) nearest = f;
    const int held = held_face_[zone];
    if (held >= 0 && held < Faces &&
        depths[static_cast<std::size_t>(held)] <= depths[static_cast<std::size_t>(nearest)] + hysteresis_)
      return held;
    return held_face_[zone] = nearest;
  }

  /// A direction in the plane or space of `offset`, or the held one where `offset` is (nearly) zero.
  Eigen::Vector3d direction(std::size_t zone, const Eigen::Vector3d& offset) noexcept {
    const double norm = offset.norm();
    if (norm > 1e-12) held_direction_[zone] = offset / norm;
    return held_direction_[zone];
  }

  bool keep_outside(const Zone& zone, std::size_t j, Eigen::Vector3d& local, Eigen::Vector3d& velocity) noexcept {
    const double m = margin_;
    Eigen::Vector3d normal;
    const double distance = zone.local_signed_distance(local, normal);
    if (distance >= m + blend_) return forget(j);
    // the direction from the centre (a sphere) or the axis (a cylinder), held where it is zero
    const Eigen::Vector3d across =
        zone.shape == ZoneShape::box ? Eigen::Vector3d::Zero()
        : direction(j, zone.shape == ZoneShape::sphere ? local : Eigen::Vector3d(local.x(), local.y(), 0.0));
    if (zone.shape == ZoneShape::sphere) normal = across;
    if (distance > m - blend_) {
      // within the blend: along the gradient to m + (d - m + w)^2 / (4 w), the normal velocity
      // scaled by that curve's slope
      const double reach = distance - m + blend_;
      local += (m + reach * reach / (4.0 * blend_) - distance) * normal;
      velocity -= (1.0 - reach / (2.0 * blend_)) * velocity.dot(normal) * normal;
      held_face_[j] = face_of(zone, normal);
      return true;
    }
    if (distance > 0.0 || zone.shape == ZoneShape::sphere) {
      // along the gradient onto the surface at distance m (rounded at a box's or cylinder's edges)
      local += (m - distance) * normal;
      slide(velocity, normal);
      held_face_[j] = face_of(zone, normal);
      return true;
    }
    if (zone.shape == ZoneShape::box) {
      std::array<double, 6> depths{};
      for (int axis = 0; axis < 3; ++axis) {
        depths[static_cast<std::size_t>(2 * axis)] = zone.size[axis] - local[axis];      // out through +axis
        depths[static_cast<std::size_t>(2 * axis + 1)] = zone.size[axis] + local[axis];  // out through -axis
      }
      const int face = choose_face<6>(j, depths);
      const int axis = face / 2;
      local[axis] = (face % 2 == 0 ? 1.0 : -1.0) * (zone.size[axis] + m);
      velocity[axis] = 0.0;
      return true;
    }
    const double radial = std::hypot(local.x(), local.y());
    const std::array<double, 3> depths{zone.size.x() - radial, zone.size.y() - local.z(), zone.size.y() + local.z()};
    const int face = choose_face<3>(j, depths);
    if (face == 0) {
      const double z = local.z();
      local = (zone.size.x() + m) * across;
      local.z() = z;
      slide(velocity, across);
    } else {
      local.z() = face == 1 ? zone.size.y() + m : -(zone.size.y() + m);
      velocity.z() = 0.0;
    }
    return true;
  }

  /// The face an outward `normal` (zone coordinates) points through: a box's 2 axis + (0 for +,
  /// 1 for -); a cylinder's mantle 0, top 1, bottom 2 (choose_face's numbering); a sphere's 0.
  static int face_of(const Zone& zone, const Eigen::Vector3d& normal) noexcept {
    if (zone.shape == ZoneShape::box) {
      Eigen::Index axis = 0;
      normal.cwiseAbs().maxCoeff(&axis);
      return static_cast<int>(2 * axis + (normal[axis] < 0.0 ? 1 : 0));
    }
    if (zone.shape == ZoneShape::cylinder)
      return std::hypot(normal.x(), normal.y()) >= std::abs(normal.z()) ? 0 : (normal.z() < 0.0 ? 2 : 1);
    return 0;
  }

  bool keep_inside(const Zone& zone, Eigen::Vector3d& local, Eigen::Vector3d& velocity) const noexcept {
    const double m = margin_;
    bool moved = false;
    if (zone.shape == ZoneShape::sphere) {
      const double norm = local.norm(), reach = zone.size.x() - m;
      if (norm <= reach) return false;
      const Eigen::Vector3d out = local / norm;
      local = reach * out;
      slide(velocity, out);
      return true;
    }
    if (zone.shape == ZoneShape::box) {
      for (int axis = 0; axis < 3; ++axis) {
        const double reach = zone.size[axis] - m;
        if (std::abs(local[axis]) <= reach) continue;
        local[axis] = std::copysign(reach, local[axis]);
        velocity[axis] = 0.0;
        moved = true;
      }
      return moved;
    }
    const double radial = std::hypot(local.x(), local.y()), reach = zone.size.x() - m;
    if (radial > reach) {
      const Eigen::Vector3d out(local.x() / radial, local.y() / radial, 0.0);
      local.head<2>() *= reach / radial;
      slide(velocity, out);
      moved = true;
    }
    if (std::abs(local.z()) > zone.size.y() - m) {
      local.z() = std::copysign(zone.size.y() - m, local.z());
      velocity.z() = 0.0;
      moved = true;
    }
    return moved;
  }

  bool forget(std::size_t j) noexcept {
    held_face_[j] = -1;
    return false;
  }

  std::vector<Zone> zones_;
  double margin_ = 0.0;
  double hysteresis_ = 0.0;
  double blend_ = 0.0;  ///< w [m]
  std::vector<int> held_face_;
  std::vector<Eigen::Vector3d> held_direction_;
  bool active_ = false;
};

}  // namespace agonist
