// agonist: the fractal impedance controller (paper 000 Alg. 1, paper 001 Alg. 1; docs/theory.md, "One FIC axis").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "agonist/errors.hpp"
#include "agonist/profile.hpp"

namespace agonist {

/// How a converging axis pulls back towards the target.
enum class ConvergenceRule {
  /// Paper 000: K_c = 4 E(x_max) / x_max^2, with the public implementation's clamp |h| <= F_max.
  /// At the divergence-to-convergence switch the force jumps from F(x_max) to 2 E(x_max)/x_max.
  original,
  /// Paper 001's virtual antagonist: K_c = 2 F(x_max) / x_max beyond the linear region (and
  /// 4 E / x_max^2 = 2 K_0 inside it), so the force is continuous at the switch.
  antagonist,
  /// This project's rule, continuous at every switch (docs/theory.md, "The continuous rule"):
  /// the force is a state that moves with the error, with slope k_down = L F(x_max)/x_max while
  /// |e| shrinks and k_up = k_down + (the profile's steepest slope) while it grows, kept between
  /// the profile F(e) and a braking line -k_down e (capped at |F(x_max)|); x_max is the last error
  /// at which the force lay on the profile. L = 1 + sqrt 2 makes the descent from x_max to 0 do
  /// zero net work, as the papers' convergence does. Storage E(e) + (F(e) - h)^2 / (2 kappa).
  continuous,
};

/// L of the continuous rule [-]: its descent slope over the secant F(x_max)/x_max, the smallest
/// for which a continuous descent that ends at h(0) = 0 does zero net work from x_max to 0
/// (a line of slope L F/x from (x_max, F) meeting the braking line -L (F/x) e).
inline constexpr double kContinuousDescentRatio = 2.414213562373095;  // 1 + sqrt(2)

/// What the phase test does with an axis at rest (|de/dt| < v_rest).
enum class RestPhase {
  /// Rest counts as diverging: the axis is a plain spring F(e) there (the public implementation
  /// of paper 000). A converging axis that comes to rest mid-way returns to F(e), with the force
  /// step F(e) - K_c (e - x_max/2) (the papers' law).
  diverging,
  /// Rest keeps the phase of the last tick in motion: a hysteresis of the phase test of width
  /// v_rest. A converging axis that comes to rest stays on its convergence spring until the error
  /// leaves [0, x_max] or grows again faster than v_rest (the sampled-data law).
  unchanged,
};

/// The options of one axis of a fractal impedance controller.
struct FicOptions {
  ConvergenceRule rule = ConvergenceRule::antagonist;
  /// v_rest [m/s or rad/s]: an axis whose error rate satisfies |de/dt| < v_rest (strictly) is at
  /// rest, and `rest_phase` decides its phase. The public implementation of paper 000 uses 1e-2;
  /// a rest band leaves a small undamped residual oscillation inside it. Under the continuous
  /// rule a force on its profile stays on it at rest (the noise meets K_0, not the descent's
  /// slopes), and an axis at rest off its profile counts towards a restart.
  double rest_band = 0.0;
  /// The phase of an axis at rest.
  RestPhase rest_phase = RestPhase::diverging;
  /// D [N s/m or N m s/rad]: passive damping -D v on the measured velocity v (absolute, not
  /// relative to the reference), added in both phases.
  double damping = 0.0;
  /// T [s]: the control period of a zero-order hold. When > 0 the axis works on the error now,
  /// e_0 = e - d T v (the measurement is d ticks old, the target is current): the phase test, the
  /// bound and x_max use e_0, and the force is the hold-averaged (discrete-gradient) force over the
  /// hold's predicted path [e_0, e_0 + T de], (E(e_0 + T de) - E(e_0)) / (T de), which does exactly
  /// the work E changes by along it; the convergence spring is evaluated at the path's midpoint
  /// e_0 + T de / 2 (clamped into [0, x_max]). 0 evaluates F(e) (the papers).
  double hold_period = 0.0;
  /// d [ticks]: the transport delay of the measurement the hold predicts over (>= 0). For a still
  /// target (de = -v) the path's midpoint is e + (d + 1/2) T de.
  double delay_ticks = 0.0;
  /// Restart on stall, continuous rule only [s]: an axis at rest (|de/dt| < v_rest) whose force
  /// has been off its profile this long is re-armed (needs hold_period T > 0 to count time).
  double restart_time = 0.05;
  /// The rate [N/s or N m/s] at which a restart moves the force back onto the profile; 0: never.
  double restart_rate = 0.0;

  /// The name of the first invalid field, or nullptr. Never throws, never allocates.
  const char* check() const noexcept {
    if (rule != ConvergenceRule::original && rule != ConvergenceRule::antagonist &&
        rule != ConvergenceRule::continuous)
      return "rule";
    if (!std::isfinite(rest_band) || rest_band < 0.0) return "rest_band (v_rest)";
    if (rest_phase != RestPhase::diverging && rest_phase != RestPhase::unchanged) return "rest_phase";
    if (!std::isfinite(damping) || damping < 0.0) return "damping (D)";
    if (!std::isfinite(hold_period) || hold_period < 0.0) return "hold_period (T)";
    if (!std::isfinite(delay_ticks) || delay_ticks < 0.0) return "delay_ticks (d)";
    if (!std::isfinite(restart_time) || restart_time < 0.0) return "restart_time";
    if (!std::isfinite(restart_rate) || restart_rate < 0.0) return "restart_rate";
    return nullptr;
  }

  /// Throws ConfigError naming the first invalid field.
  void validate(const std::string& owner) const {
    const char* field = check();
    if (field == nullptr) return;
    const std::string name(field);
    if (name == "rule")
      detail::throw_config_error(owner, name, "original, antagonist or continuous", static_cast<double>(rule));
    if (name == "rest_phase")
      detail::throw_config_error(owner, name, "diverging or unchanged", static_cast<double>(rest_phase));
    if (name == "rest_band (v_rest)") detail::throw_config_error(owner, name, "finite and >= 0", rest_band);
    if (name == "damping (D)") detail::throw_config_error(owner, name, "finite and >= 0", damping);
    if (name == "hold_period (T)") detail::throw_config_error(owner, name, "finite and >= 0", hold_period);
    if (name == "delay_ticks (d)") detail::throw_config_error(owner, name, "finite and >= 0", delay_ticks);
    if (name == "restart_time") detail::throw_config_error(owner, name, "finite and >= 0 [s]", restart_time);
    detail::throw_config_error(owner, name, "finite and >= 0 [N/s or N m/s]", restart_rate);
  }
};

/// k_down = L F(x_max)/x_max [N/m or N m/rad] of the continuous rule (L K_0 at x_max = 0).
inline double continuous_descent_slope(const Profile& profile, double peak_error) noexcept {
  return kContinuousDescentRatio * (peak_error != 0.0 ? profile.force(peak_error) / peak_error : profile.stiffness());
}

/// One axis of a fractal impedance controller: the state machine of docs/theory.md, "One FIC axis".
///
/// With e = x_d - x and de = de/dt, per tick:
/// - phase: diverging while |e| grows (e de > 0); converging while it shrinks; at rest
///   (|de| < v_rest) as `FicOptions::rest_phase` says;
/// - bound: the convergence spring is defined only between 0 and x_max, so an axis converges
///   only while sign(e) == sign(x_max) and |e| <= |x_max|; otherwise (a target step, a reference
///   jump, a noisy sample that crossed zero) it diverges;
/// - diverging: h = F(e) (or its hold average), and x_max := e;
/// - converging: h = K_c (e' - x_max / 2), K_c set by the ConvergenceRule from x_max, at
///   e' = e (or the hold path's midpoint, clamped into [0, x_max]; see FicOptions);
/// - then h -= D v.
/// So |h| <= sup|F| + D |v| on any input sequence. Guards of the public implementation, kept for
/// both rules: a converging axis whose peak error satisfies |x_max / 2| < 1e-6 gives no spring
/// force, and the original rule clamps the convergence force to |h| <= F_max.
///
/// A non-finite e, de or v returns h = 0 (a safe output) and latches `fault()` until
/// `clear_fault()` or `reset()`; the state (x_max, phase) is left as it was.
class FicAxis {
 public:
  /// Convergence from a peak error below this [m or rad] gives no spring force (public guard).
  static constexpr double kMinHalfPeakError = 1e-6;
  /// Below this predicted change of e over a hold [m or rad] the hold-averaged force is the
  /// midpoint force F(e_0 + T de / 2) (the difference quotient would lose its digits).
  static constexpr double kMinHoldStep = 1e-9;

  FicAxis() : profile_(Linear(0.0)) {}

  FicAxis(const Profile& profile, const FicOptions& options) : profile_(profile), options_(options) {
    options_.validate("FractalImpedance");
    refresh_slopes();
  }

  /// One control tick: returns the force h [N or N m]; always finite.
  double update(double error, double error_rate, double velocity) noexcept {
    if (!std::isfinite(error) || !std::isfinite(error_rate) || !std::isfinite(velocity)) {
      fault_ = true;
      force_ = 0.0;
      return force_;
    }
    // The error now: the measurement is d ticks old, the target is current (e itself without a hold).
    const double now = error - options_.delay_ticks * options_.hold_period * velocity;
    const double step = options_.hold_period * error_rate;
    if (options_.rule == ConvergenceRule::continuous) {
      spring_force_ = continuous_force(now + 0.5 * step, error_rate);
      error_ = now;
      force_ = spring_force_ - options_.damping * velocity;
      return force_;
    }
    diverging_ = diverging_phase(now, error_rate);
    if (diverging_) {
      peak_error_ = now;
      convergence_stiffness_ = 0.0;
      convergence_stiffness_current_ = false;
      force_ = held_force(now, step);
    } else {
      // K_c depends only on x_max, the profile and the rule, which change only on a diverging
      // tick, a retune or a configure: it is computed on the first converging tick after those.
      if (!convergence_stiffness_current_) {
        convergence_stiffness_ = convergence_stiffness_at(peak_error_);
        convergence_stiffness_current_ = true;
      }
      // The spring's point clamped into [min(0, x_max), max(0, x_max)], and the original rule's
      // |h| <= F_max, written with min/max of values so that they compile without branches.
      const double low = peak_error_ < 0.0 ? peak_error_ : 0.0, high = peak_error_ > 0.0 ? peak_error_ : 0.0;
      const double path_midpoint = now + 0.5 * step;
      const double below_high = path_midpoint > high ? high : path_midpoint;
      const double point = below_high < low ? low : below_high;
      force_ = convergence_stiffness_ * (point - 0.5 * peak_error_);
      if (options_.rule == ConvergenceRule::original) {
        const double limit = profile_.max_force();
        const double below_limit = force_ > limit ? limit : force_;
        force_ = below_limit < -limit ? -limit : below_limit;
      }
    }
    error_ = now;
    spring_force_ = force_;
    force_ -= options_.damping * velocity;
    return force_;
  }

  /// K_c [N/m or N m/rad] of the convergence spring for a peak error x_max (the continuous rule:
  /// its descent slope k_down = L F(x_max)/x_max, K_0 L at x_max = 0).
  double convergence_stiffness_at(double peak_error) const noexcept {
    const double magnitude = std::abs(peak_error);
    if (options_.rule == ConvergenceRule::continuous) return continuous_descent_slope(profile_, peak_error);
    if (0.5 * magnitude < kMinHalfPeakError) return 0.0;
    if (magnitude <= profile_.linear_limit()) return 2.0 * profile_.stiffness();
    if (options_.rule == ConvergenceRule::antagonist)
      return 2.0 * profile_.force(peak_error) / peak_error;
    return 4.0 * profile_.energy(peak_error) / (peak_error * peak_error);
  }

  /// The storage function [J] at the last update (docs/theory.md, "Energy"): E(e) while diverging, and the
  /// convergence spring's potential K_c e (e - x_max) / 2 while converging (zero at e = x_max
  /// and at e = 0, so the switch to convergence lowers the storage from E(x_max) to 0).
  /// The continuous rule's storage is E(e) + (F(e) - h)^2 / (2 kappa) at its evaluation point,
  /// kappa = k_down + max(0, -min F') (docs/theory.md, "The continuous rule").
  double stored_energy() const noexcept {
    if (options_.rule == ConvergenceRule::continuous) {
      const double gap = profile_.force(play_point_) - play_force_;
      return profile_.energy(play_point_) + (gap != 0.0 ? 0.5 * gap * gap / kappa_ : 0.0);
    }
    if (diverging_) return profile_.energy(error_);
    return 0.5 * convergence_stiffness_ * error_ * (error_ - peak_error_);
  }

  /// Replaces the profile between ticks; the phase and x_max are kept.
  void retune(const Profile& profile) noexcept {
    profile_ = profile;
    convergence_stiffness_current_ = false;
    refresh_slopes();
  }

  /// Replaces the profile from raw numbers without throwing (for a real-time loop). Invalid
  /// numbers keep the old profile, latch the fault and return false.
  bool retune(const ProfileParameters& parameters) noexcept {
    if (Profile::check(parameters) != nullptr) {
      fault_ = true;
      return false;
    }
    profile_ = Profile(parameters);
    convergence_stiffness_current_ = false;
    refresh_slopes();
    return true;
  }

  /// Replaces the options between ticks; the phase and x_max are kept. Invalid options keep the
  /// old ones, latch the fault and return false. Never throws.
  bool configure(const FicOptions& options) noexcept {
    if (options.check() != nullptr) {
      fault_ = true;
      return false;
    }
    if ((options.rule == ConvergenceRule::continuous) != (options_.rule == ConvergenceRule::continuous))
      fresh_ = true;  // another rule's state is no force state: start again on the profile
    options_ = options;
    convergence_stiffness_current_ = false;
    refresh_slopes();
    return true;
  }

  /// Forgets the phase and x_max (as at construction) and clears the fault.
  void reset() noexcept {
    diverging_ = true;
    peak_error_ = error_ = force_ = spring_force_ = convergence_stiffness_ = 0.0;
    convergence_stiffness_current_ = false;
    fault_ = false;
    play_point_ = play_force_ = rest_time_ = 0.0;
    fresh_ = true;
    refresh_slopes();
  }

  void clear_fault() noexcept { fault_ = false; }

  const Profile& profile() const noexcept { return profile_; }
  const FicOptions& options() const noexcept { return options_; }
  bool diverging() const noexcept { return diverging_; }
  /// x_max [m or rad]: the error at the end of the last divergence.
  double peak_error() const noexcept { return peak_error_; }
  /// The error the last update worked on [m or rad]: e, or e_0 = e - d T v with the hold.
  double error() const noexcept { return error_; }
  /// K_c of the current convergence (0 while diverging); the continuous rule's k_down.
  double convergence_stiffness() const noexcept {
    if (options_.rule == ConvergenceRule::continuous) return diverging_ ? 0.0 : descent_slope_;
    return convergence_stiffness_;
  }
  /// The continuous rule's slopes [N/m or N m/rad]: k_down while |e| shrinks, k_up while it grows.
  double descent_slope() const noexcept { return descent_slope_; }
  double reload_slope() const noexcept { return reload_slope_; }
  /// The force of the last update before the damping, h + D v [N or N m] (the continuous rule's
  /// force state).
  double spring_force() const noexcept { return spring_force_; }
  /// The continuous rule's evaluation point [m or rad] (the hold path's midpoint).
  double force_point() const noexcept { return play_point_; }
  /// kappa of the continuous rule's storage E(e) + (F(e) - h)^2 / (2 kappa) [N/m or N m/rad]; 0 for
  /// the papers' rules.
  double storage_stiffness() const noexcept {
    return options_.rule == ConvergenceRule::continuous ? kappa_ : 0.0;
  }
  /// The force returned by the last update.
  double force() const noexcept { return force_; }
  bool fault() const noexcept { return fault_; }

 private:
  /// The phase test with the bound (see the class comment).
  /// The tests are combined with & and | rather than && and ||: on noisy inputs each of them is
  /// unpredictable, and one branch on the result costs less than a branch per test.
  bool diverging_phase(double error, double error_rate) const noexcept {
    const bool at_rest = std::abs(error_rate) < options_.rest_band;
    const bool growing = error * error_rate > 0.0;
    const bool rest_diverging = (options_.rest_phase == RestPhase::diverging) | diverging_;
    const bool diverging = (at_rest & rest_diverging) | (!at_rest & growing);
    const bool within_spring = (error * peak_error_ >= 0.0) & (std::abs(error) <= std::abs(peak_error_));
    return diverging | !within_spring;
  }

  /// The continuous rule (see ConvergenceRule::continuous) at the evaluation point `point` (the
  /// hold path's midpoint); `error_rate` tells rest (|de/dt| < v_rest): a force on its profile
  /// stays on it, one off its profile counts towards a restart.
  double continuous_force(double point, double error_rate) noexcept {
    const double on_profile = profile_.force(point);
    double held = on_profile;
    const bool at_rest = std::abs(error_rate) < options_.rest_band;
    if (!fresh_ && !(at_rest && diverging_)) {
      // A path across the target passes e = 0, where the two bounds meet at h = 0.
      const bool crossed = point * play_point_ < 0.0;
      const double from = crossed ? 0.0 : play_point_, start = crossed ? 0.0 : play_force_;
      const double moved = point - from;
      double candidate = start + descent_slope_ * moved;
      if (std::abs(point) >= std::abs(from)) {
        // Growing: the reload slope, and at least the profile's own rise, so that a force on the
        // profile stays on it where the profile is steeper than k_up (a band beyond x_max).
        const double rise = profile_.force(point) - profile_.force(from);
        candidate = start + (moved > 0.0 ? std::max(reload_slope_ * moved, rise) : std::min(reload_slope_ * moved, rise));
      }
      const double brake = -std::copysign(std::min(descent_slope_ * std::abs(point), brake_cap_), point);
      held = std::clamp(candidate, std::min(on_profile, brake), std::max(on_profile, brake));
    }
    const bool restarts = options_.restart_rate > 0.0 && options_.hold_period > 0.0;
    if (restarts && held != on_profile && at_rest) {
      rest_time_ += options_.hold_period;
      if (rest_time_ >= options_.restart_time) {
        const double most = options_.restart_rate * options_.hold_period;
        held += std::clamp(on_profile - held, -most, most);
      }
    } else {
      rest_time_ = 0.0;
    }
    diverging_ = held == on_profile;
    play_point_ = point;
    play_force_ = held;
    fresh_ = false;
    if (diverging_) {
      peak_error_ = point;
      refresh_slopes();
    }
    return held;
  }

  /// The continuous rule's slopes and braking cap for x_max = peak_error_ and the profile.
  void refresh_slopes() noexcept {
    const Profile::SlopeRange range = profile_.slope_range(std::abs(peak_error_));
    descent_slope_ = std::max(0.0, continuous_descent_slope(profile_, peak_error_));
    kappa_ = descent_slope_ + std::max(0.0, -range.low);
    reload_slope_ = kappa_ + std::max(0.0, range.high);
    brake_cap_ = std::abs(profile_.force(peak_error_));
  }

  double held_force(double error, double step) const noexcept {
    if (std::abs(step) < kMinHoldStep) return profile_.force(error + 0.5 * step);
    // The mean-value theorem bounds the quotient by sup|F|; the clamp only removes the rounding
    // of a difference of large energies over a short step.
    const double peak = profile_.peak_force();
    return std::clamp((profile_.energy(error + step) - profile_.energy(error)) / step, -peak, peak);
  }

  Profile profile_;
  FicOptions options_;
  bool diverging_ = true;
  double peak_error_ = 0.0;
  double error_ = 0.0;
  double force_ = 0.0;
  double spring_force_ = 0.0;
  double convergence_stiffness_ = 0.0;
  /// Whether convergence_stiffness_ is K_c of the current x_max, profile and rule.
  bool convergence_stiffness_current_ = false;
  bool fault_ = false;
  // The continuous rule: the force state h at the evaluation point, its slopes, the storage's
  // kappa, the braking cap |F(x_max)|, the time at rest off the profile, and whether the next
  // update starts on the profile (after construction, a reset or a change of rule).
  double play_point_ = 0.0;
  double play_force_ = 0.0;
  double descent_slope_ = 0.0;
  double reload_slope_ = 0.0;
  double kappa_ = 0.0;
  double brake_cap_ = 0.0;
  double rest_time_ = 0.0;
  bool fresh_ = true;
};

/// N independent FicAxis with fixed size N (1, 3, 6, ...) or Eigen::Dynamic.
///
/// Per-tick calls are noexcept and allocate nothing; with the dynamic size, inputs of the wrong
/// length give a zero force and latch the fault.
template <int N = Eigen::Dynamic>
class FractalImpedance {
  static_assert(N == Eigen::Dynamic || N > 0, "FractalImpedance: N must be positive or Dynamic");
  using Axes = std::conditional_t<N == Eigen::Dynamic, std::vector<FicAxis>,
                                  std::array<FicAxis, static_cast<std::size_t>(N > 0 ? N : 1)>>;

 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  /// One profile per axis, the same options on every axis; throws ConfigError on a size
  /// mismatch or invalid options.
  FractalImpedance(const std::vector<Profile>& profiles, const FicOptions& options = {})
      : FractalImpedance(profiles, std::vector<FicOptions>(profiles.size(), options)) {}

  /// One profile and one set of options per axis (e.g. a translation and a rotation damping).
  FractalImpedance(const std::vector<Profile>& profiles, const std::vector<FicOptions>& options) {
    for (const FicOptions& axis_options : options) axis_options.validate("FractalImpedance");
    if (profiles.empty()) detail::throw_size_error("FractalImpedance", "profiles", N > 0 ? N : 1, 0);
    if (N != Eigen::Dynamic && static_cast<int>(profiles.size()) != N)
      detail::throw_size_error("FractalImpedance", "profiles", N, static_cast<long>(profiles.size()));
    if (options.size() != profiles.size())
      detail::throw_size_error("FractalImpedance", "options", static_cast<long>(profiles.size()),
                               static_cast<long>(options.size()));
    if constexpr (N == Eigen::Dynamic) axes_.resize(profiles.size());
    for (std::size_t i = 0; i < profiles.size(); ++i) axes_[i] = FicAxis(profiles[i], options[i]);
    force_ = Vector::Zero(static_cast<Eigen::Index>(profiles.size()));
  }

  /// The same profile on every axis (fixed sizes only).
  template <int M = N, typename = std::enable_if_t<M != Eigen::Dynamic>>
  explicit FractalImpedance(const Profile& profile, const FicOptions& options = {})
      : FractalImpedance(std::vector<Profile>(static_cast<std::size_t>(N), profile), options) {}

  /// One tick with the measured velocity v taken as -de/dt (a still target).
  const Vector& update(const Eigen::Ref<const Vector>& error,
                       const Eigen::Ref<const Vector>& error_rate) noexcept {
    return update_axes(error, error_rate, -error_rate);
  }

  /// One tick: e = x_d - x, de/dt, and the measured velocity v (used by the damping only).
  const Vector& update(const Eigen::Ref<const Vector>& error, const Eigen::Ref<const Vector>& error_rate,
                       const Eigen::Ref<const Vector>& velocity) noexcept {
    return update_axes(error, error_rate, velocity);
  }

  /// Sum over axes of the storage function [J] at the last update.
  double stored_energy() const noexcept {
    double total = 0.0;
    for (const FicAxis& axis : axes_) total += axis.stored_energy();
    return total;
  }

  /// True when any axis latched a fault, or an update had inputs of the wrong size.
  bool fault() const noexcept {
    return size_fault_ || std::any_of(axes_.begin(), axes_.end(), [](const FicAxis& a) { return a.fault(); });
  }

  void clear_fault() noexcept {
    size_fault_ = false;
    for (FicAxis& axis : axes_) axis.clear_fault();
  }

  void reset() noexcept {
    size_fault_ = false;
    force_.setZero();
    for (FicAxis& axis : axes_) axis.reset();
  }

  std::size_t size() const noexcept { return axes_.size(); }
  /// Axis i (unchecked); use it to read the phase, x_max or to retune one axis.
  FicAxis& axis(std::size_t i) noexcept { return axes_[i]; }
  const FicAxis& axis(std::size_t i) const noexcept { return axes_[i]; }
  /// The force of the last update.
  const Vector& force() const noexcept { return force_; }

 private:
  /// The axes' updates; `velocity` may be an expression (-de/dt), read entry by entry so that
  /// nothing is materialised (a dynamic-size temporary would allocate).
  template <typename Velocity>
  const Vector& update_axes(const Eigen::Ref<const Vector>& error, const Eigen::Ref<const Vector>& error_rate,
                            const Velocity& velocity) noexcept {
    const Eigen::Index n = force_.size();
    if (error.size() != n || error_rate.size() != n || velocity.size() != n) {
      force_.setZero();
      size_fault_ = true;
      return force_;
    }
    for (Eigen::Index i = 0; i < n; ++i)
      force_[i] = axes_[static_cast<std::size_t>(i)].update(error[i], error_rate[i], velocity.coeff(i));
    return force_;
  }

  Axes axes_{};
  Vector force_;
  bool size_fault_ = false;
};

using FractalImpedance1 = FractalImpedance<1>;
using FractalImpedance3 = FractalImpedance<3>;
using FractalImpedance6 = FractalImpedance<6>;
using FractalImpedanceX = FractalImpedance<Eigen::Dynamic>;

}  // namespace agonist
