// agonist: force feedback by haptic exploration (paper 001 Alg. 2).
#pragma once

#include <cmath>

#include "agonist/validation.hpp"

namespace agonist {

/// Adapts one FIC axis's reference x_d^h so that the force it exerts on the environment tends
/// to a desired force F_d. Per tick, with the FIC's stiffness K_0, the force F(t-1) sensed one
/// tick earlier, the measured position x(t), the expected contact offset x_d and the previous
/// reference x_d^h(t-1):
///
///   d0 = F_d / K_0,   dh = sigma d0,   x~ = x_d^h(t-1) - x(t)
///   if F(t-1) != F_d:
///       |x~| <= |x_d|:  x_d^h(t) = x_d + d0                              (reach for the contact)
///       otherwise:      x_d^h(t) = x_d^h(t-1) + ((F_d - F(t-1)) / F_d) dh  (explore)
///   else x_d^h(t) = x_d^h(t-1)
///
/// starting from x_d^h = x_d and F(-1) = 0. Paper 001 prints "F(t-1) = F_d" as the condition,
/// under which nothing would ever adapt; agonist reads it inverted. Units: positions in
/// m or rad, forces in N or N m, with F positive when the axis pushes in its + direction.
/// A non-finite input keeps the reference and latches `fault()`.
class HapticExploration {
 public:
  /// desired_force F_d != 0 (the sign says which way to push), stiffness K_0 > 0 (the FIC's),
  /// contact_offset x_d (where contact is expected, in the axis's coordinate), sigma in (0, 1].
  HapticExploration(double desired_force, double stiffness, double contact_offset, double sigma = 0.01)
      : stiffness_(stiffness), contact_offset_(contact_offset), sigma_(sigma) {
    const char* owner = "HapticExploration";
    if (!std::isfinite(desired_force) || desired_force == 0.0)
      detail::throw_config_error(owner, "desired_force (F_d)", "finite and non-zero", desired_force);
    detail::require_positive(owner, "stiffness (K0)", stiffness);
    detail::require_finite(owner, "contact_offset (x_d)", contact_offset);
    if (!std::isfinite(sigma) || sigma <= 0.0 || sigma > 1.0)
      detail::throw_config_error(owner, "sigma", "in (0, 1]", sigma);
    desired_force_ = desired_force;
    reset();
  }

  /// One tick: the measured position x(t) and the force sensed one tick earlier F(t-1);
  /// returns the new reference x_d^h(t).
  double update(double position, double previous_force) noexcept {
    if (!std::isfinite(position) || !std::isfinite(previous_force)) {
      fault_ = true;
      return reference_;
    }
    if (previous_force != desired_force_) {
      const double offset = desired_force_ / stiffness_;
      if (std::abs(reference_ - position) <= std::abs(contact_offset_)) {
        reference_ = contact_offset_ + offset;
      } else {
        reference_ += (desired_force_ - previous_force) / desired_force_ * sigma_ * offset;
      }
    }
    return reference_;
  }

  /// Changes F_d between ticks (the reference is kept); false, and a latched fault, for an
  /// invalid value.
  bool set_desired_force(double desired_force) noexcept {
    if (!std::isfinite(desired_force) || desired_force == 0.0) {
      fault_ = true;
      return false;
    }
    desired_force_ = desired_force;
    return true;
  }

  /// Back to x_d^h = x_d; clears the fault.
  void reset() noexcept {
    reference_ = contact_offset_;
    fault_ = false;
  }

  double reference() const noexcept { return reference_; }
  double desired_force() const noexcept { return desired_force_; }
  double stiffness() const noexcept { return stiffness_; }
  double contact_offset() const noexcept { return contact_offset_; }
  double sigma() const noexcept { return sigma_; }
  bool fault() const noexcept { return fault_; }

 private:
  double desired_force_ = 1.0;
  double stiffness_;
  double contact_offset_;
  double sigma_;
  double reference_ = 0.0;
  bool fault_ = false;
};

}  // namespace agonist
