// agonist: the reference governor (docs/theory.md, "The reference governor"): the target a law
// sees, released towards the commanded one at a bounded speed beyond the commanded target's own,
// so that a target step, a start far from the path or an online target change keeps the error's
// rate, and with it the force rate, within the axis's budget.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "agonist/validation.hpp"

namespace agonist {

/// The step [m or rad] the governor lets one coordinate take towards a gap c - g: the whole gap
/// where |gap| <= (|v_c| + v_gov) T, else that bound with the gap's sign.
inline double governor_step(double gap, double velocity, double release_speed, double period) noexcept {
  const double allowed = (std::abs(velocity) + release_speed) * period;
  return std::abs(gap) <= allowed ? gap : std::copysign(allowed, gap);
}

/// Per-coordinate governor of N coordinates (positions [m], angles [rad] or joints [rad]).
///
/// Each tick, with the commanded value c, its velocity v_c and the governed value g of the last
/// tick, the governed value moves by at most (|v_c| + v_gov) T per coordinate:
///   g = c                                   where |c - g| <= (|v_c| + v_gov) T (bit for bit c),
///   g = g + sign(c - g) (|v_c| + v_gov) T   elsewhere.
/// A target that moves no faster than its stated velocity therefore passes unchanged, and a jump
/// is released at v_gov. The first update after construction or reset() starts from `seed`
/// (the measured value: the arm's pose, so that a start far from the path is released too).
/// v_gov = +infinity disables a coordinate (the commanded value always passes).
template <int N = Eigen::Dynamic>
class ReferenceGovernor {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  ReferenceGovernor() = default;

  /// `period` T [s] > 0; `release_speed` v_gov per coordinate [m/s or rad/s], > 0 or +inf.
  ReferenceGovernor(double period, const Vector& release_speed) : period_(period), speed_(release_speed) {
    const char* owner = "ReferenceGovernor";
    detail::require_positive(owner, "period (T) [s]", period);
    for (Eigen::Index i = 0; i < speed_.size(); ++i)
      if (std::isnan(speed_[i]) || speed_[i] <= 0.0)
        detail::throw_config_error(owner, "release_speed[" + std::to_string(i) + "] (v_gov) [m/s or rad/s]",
                                   "> 0 (inf: off)", speed_[i]);
    governed_ = velocity_ = Vector::Zero(speed_.size());
  }

  /// True when some coordinate has a finite release speed.
  bool enabled() const noexcept { return speed_.size() > 0 && (speed_.array() < kOff).any(); }

  /// The governed value for the commanded value `commanded` and its velocity; `seed` is used on
  /// the first tick after construction or reset(). Sizes are the caller's (checked at setup).
  template <typename Commanded, typename Velocity, typename Seed>
  const Vector& update(const Commanded& commanded, const Velocity& velocity, const Seed& seed) noexcept {
    active_ = false;
    if (!seeded_) {
      governed_ = seed;
      seeded_ = true;
    }
    for (Eigen::Index i = 0; i < governed_.size(); ++i) {
      const double gap = commanded[i] - governed_[i];
      const double step = governor_step(gap, velocity[i], speed_[i], period_);
      if (step == gap) {
        governed_[i] = commanded[i];
        velocity_[i] = velocity[i];
      } else {
        governed_[i] += step;
        velocity_[i] = step / period_;
        active_ = true;
      }
    }
    return governed_;
  }

  /// The next update starts again from its seed (after a reset or a safe stop).
  void reset() noexcept {
    seeded_ = false;
    active_ = false;
  }

  /// Whether the last update held some coordinate back.
  bool active() const noexcept { return active_; }
  const Vector& governed() const noexcept { return governed_; }
  /// The governed value's velocity [m/s or rad/s]: the commanded one where it passed, else the
  /// release step over T.
  const Vector& velocity() const noexcept { return velocity_; }
  const Vector& release_speed() const noexcept { return speed_; }
  double period() const noexcept { return period_; }

 private:
  static constexpr double kOff = std::numeric_limits<double>::infinity();
  double period_ = 1.0;
  Vector speed_ = Vector::Constant(N == Eigen::Dynamic ? 0 : N, kOff);
  Vector governed_ = Vector::Zero(N == Eigen::Dynamic ? 0 : N);
  Vector velocity_ = Vector::Zero(N == Eigen::Dynamic ? 0 : N);
  bool seeded_ = false;
  bool active_ = false;
};

}  // namespace agonist
