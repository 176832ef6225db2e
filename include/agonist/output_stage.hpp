// agonist: the output stage between a controller and a real torque interface (docs/theory.md,
// "The output stage"). It turns whatever the composition produced into a command the actuators
// accept: finite, within the joint torque limits and within the torque rate limit, and it stops
// the arm safely when the controller or its state stops being trustworthy.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "agonist/validation.hpp"
#include "agonist/fault.hpp"

namespace agonist {

/// The options of an OutputStage. `period` and `torque_limits` are required; the rest have
/// defaults. Checked by the OutputStage's constructor (ConfigError naming the field and value).
struct OutputStageOptions {
  /// The control period T [s] (1 / the rate), finite and > 0.
  double period = 0.0;
  /// |tau| limits per joint [N m], finite and > 0 (the model's effort limits).
  Eigen::VectorXd torque_limits;
  /// r_max [N m/s]: |tau_k - tau_{k-1}| <= r_max T per joint. libfranka refuses more than 1000.
  double max_torque_rate = 1000.0;
  /// N_stale: safe mode after this many consecutive ticks without a new state sequence number;
  /// 0 selects default_stale_ticks(period).
  long stale_ticks = 0;
  /// D_safe per joint [N m s/rad] of the safe mode's damping; empty selects
  /// default_safe_damping(torque_limits).
  Eigen::VectorXd safe_damping;
  /// Ramps the first command from zero at the rate limit (else the first command passes).
  bool soft_start = true;
  /// The `stalled` status: the largest task error coordinate [m or rad] above this bound...
  double stall_error = 0.01;
  /// ...while every joint's |dq| [rad/s] stays below this bound (about 5 sigma of the velocity
  /// noise: the default is 5 x the hardware plant's 1e-3 rad/s)...
  double stall_speed = 5e-3;
  /// ...for this long [s].
  double stall_time = 0.5;
  /// Sustained rate limiting is a fault: when the share of ticks the rate limiter acted on,
  /// averaged over about `sustained_limit_time` [s] (an exponential average), exceeds
  /// `sustained_limit_share`, the law is fighting the interface (a chattering or unstable
  /// loop, which the limit's lag only feeds): safe mode, reason sustained_rate_limit. The soft
  /// start's ramp does not count, for as long as a ramp from zero to the largest torque limit
  /// takes (a law that is limited from its first tick on is judged from then). A share of 1
  /// disables it. The default quarter second lets a
  /// full-range step through (150 N m take 150 ticks at 1 N m a tick: an average of 0.45) and
  /// stops a loop that chatters against the limit within about 0.2 s.
  double sustained_limit_time = 0.25;
  double sustained_limit_share = 0.5;
  /// The safe mode's hold (docs/theory.md, "The safe mode: hold, then settle"): for this long [s]
  /// after the fault the stage holds the pose q_h of the fault with the joint impedance
  /// K_hold (q_h - q) - D_safe dq on top of the hold torque (g(q), or zero on an interface that
  /// compensates gravity itself)...
  double hold_time = 2.0;
  /// ...then over this long [s] it ramps K_hold to zero; from then on it commands the hold torque
  /// - D_safe dq (> 0).
  double settle_time = 1.0;
  /// K_hold per joint [N m/rad], >= 0; empty selects default_hold_stiffness(torque_limits).
  Eigen::VectorXd hold_stiffness;
  /// The torque interface adds g(q) to the command itself (libfranka, KUKA FRI): the settle then
  /// ramps to zero. A Controller reads it to choose the hold torque: g(q) of its model unless the
  /// interface compensates and its tree does not.
  bool interface_compensates_gravity = true;
  /// The longest [s] the safe mode holds on an estimated state (apply's `estimated`: no
  /// measurement) before it releases the arm to the interface's brakes (SafePhase::released):
  /// an estimate drifts from the arm, and on an arm that gravity pulls away the drift grows
  /// within a fraction of a second. 0: release on the first such tick.
  double reckoning_time = 0.05;
};

/// The safe mode's phase (see OutputStageOptions::hold_time).
enum class SafePhase : std::uint8_t {
  /// Healthy: no fault latched.
  none = 0,
  /// Holding the pose of the fault with K_hold on the hold torque.
  hold,
  /// Ramping K_hold to zero.
  settle,
  /// The hold torque - D_safe dq.
  settled,
  /// Released to the interface's brakes (the stage left torque mode: a driver ends its control
  /// loop, a simulated arm locks its joints); the command ramps to zero at the rate limit.
  released,
};

/// How many ticks each stage acted on since construction (or restart()).
struct OutputStageCounts {
  std::uint64_t ticks = 0;
  /// Ticks with a non-finite torque or state (the non-finite guard).
  std::uint64_t non_finite = 0;
  /// Ticks whose state repeated the previous tick's sequence number (a lost packet).
  std::uint64_t repeated_state = 0;
  /// Ticks on which the watchdog found the state stale (N_stale repeats or more).
  std::uint64_t stale = 0;
  /// Ticks on which at least one joint was saturated at its torque limit.
  std::uint64_t saturated = 0;
  /// Ticks on which at least one joint was held to the torque rate limit.
  std::uint64_t rate_limited = 0;
  /// Ticks in safe mode.
  std::uint64_t safe_mode = 0;
  /// Ticks with the `stalled` status.
  std::uint64_t stalled = 0;
};

/// Warnings of the last tick: they latch nothing and change no torque.
struct OutputStatus {
  /// The saturation or the rate limiter changed the command this tick.
  bool limiter_active = false;
  /// The largest task error stayed above stall_error while every |dq| stayed below
  /// stall_speed for stall_time.
  bool stalled = false;
};

/// The last stage of a control tick, in this order (docs/theory.md, "The output stage"):
/// 1. the non-finite guard (a non-finite torque or state: safe mode);
/// 2. the stale-state watchdog (the sequence number repeated for N_stale ticks: safe mode);
/// 3. saturation at the joint torque limits;
/// 4. the torque rate limiter |tau_k - tau_{k-1}| <= r_max T, the first command ramped from zero;
///    sustained rate limiting (see OutputStageOptions) is a fault.
/// Safe mode, latched with its reason until reset() (a fault, or stop()), holds and then settles
/// (docs/theory.md, "The safe mode: hold, then settle"). With the pose of the fault q_h, the hold
/// torque g (g(q), or zero on an interface that compensates gravity itself) and s ramping from 0
/// to 1 over settle_time after hold_time:
///   tau = g + (1 - s) K_hold (q_h - q) - D_safe dq.
/// It needs a usable state, fresh or an estimate the caller vouches for (apply's `estimated`);
/// on a tick without one (a stale or non-finite state and no estimate) there is nothing to hold
/// against or to damp: it commands the last finite g, and a hold that meets such a tick settles
/// from then on. After reckoning_time of estimates in a row it releases the arm to its brakes. A
/// caller that gives no position holds with the damping alone. The command goes through stages 3
/// and 4. apply() is noexcept, allocates nothing and always returns a finite torque within the
/// limits.
class OutputStage {
 public:
  /// The fewest ticks the default watchdog waits: a 20 % random packet loss repeats a state n
  /// times in a row with probability 0.2^n per tick, 1e-7 for n = 10 but 1.6e-3 for n = 4.
  static constexpr long kMinimumStaleTicks = 10;
  /// The state age [s] the default watchdog tolerates.
  static constexpr double kStaleTime = 0.010;
  /// D_safe = this time [s] x the torque limit: the safe damping reaches the limit at 10 rad/s.
  static constexpr double kSafeDampingTime = 0.1;

  /// ceil(10 ms / T) ticks, but at least kMinimumStaleTicks (at 1 kHz 10 ticks; at 333 Hz,
  /// where 10 ms is 3.3 ticks and 20 % loss would trip 4 ticks within a second, 10 ticks = 30 ms).
  static long default_stale_ticks(double period) noexcept {
    const double ticks = std::ceil(kStaleTime / period - 1e-9);
    return std::max(kMinimumStaleTicks, static_cast<long>(ticks));
  }

  static Eigen::VectorXd default_safe_damping(const Eigen::VectorXd& torque_limits) {
    return kSafeDampingTime * torque_limits;
  }

  /// K_hold = the torque limit / this deflection [rad]: the hold's spring reaches the limit 0.5 rad
  /// from the held pose.
  static constexpr double kHoldDeflection = 0.5;

  static Eigen::VectorXd default_hold_stiffness(const Eigen::VectorXd& torque_limits) {
    return torque_limits / kHoldDeflection;
  }

  explicit OutputStage(const OutputStageOptions& options) : options_(options) {
    const std::string owner = "OutputStage";
    detail::require_positive(owner, "period [s]", options_.period);
    const Eigen::Index n = options_.torque_limits.size();
    if (n == 0) throw ConfigError(owner + ": torque_limits [N m] must have one entry per joint, got none");
    for (Eigen::Index i = 0; i < n; ++i)
      detail::require_positive(owner, indexed("torque_limits", i, "N m"), options_.torque_limits[i]);
    detail::require_positive(owner, "max_torque_rate [N m/s]", options_.max_torque_rate);
    if (options_.stale_ticks < 0)
      detail::throw_config_error(owner, "stale_ticks", ">= 1 (or 0 for the default)", static_cast<double>(options_.stale_ticks));
    if (options_.stale_ticks == 0) options_.stale_ticks = default_stale_ticks(options_.period);
    if (options_.safe_damping.size() == 0) options_.safe_damping = default_safe_damping(options_.torque_limits);
    detail::require_size(owner, "safe_damping [N m s/rad]", n, options_.safe_damping.size());
    for (Eigen::Index i = 0; i < n; ++i)
      detail::require_non_negative(owner, indexed("safe_damping", i, "N m s/rad"), options_.safe_damping[i]);
    if (options_.hold_stiffness.size() == 0) options_.hold_stiffness = default_hold_stiffness(options_.torque_limits);
    detail::require_size(owner, "hold_stiffness [N m/rad]", n, options_.hold_stiffness.size());
    for (Eigen::Index i = 0; i < n; ++i)
      detail::require_non_negative(owner, indexed("hold_stiffness", i, "N m/rad"), options_.hold_stiffness[i]);
    detail::require_non_negative(owner, "hold_time [s]", options_.hold_time);
    detail::require_positive(owner, "settle_time [s]", options_.settle_time);
    detail::require_non_negative(owner, "reckoning_time [s]", options_.reckoning_time);
    if (std::isnan(options_.stall_error) || options_.stall_error <= 0.0)
      detail::throw_config_error(owner, "stall_error [m or rad]", "> 0 (inf disables the status)", options_.stall_error);
    detail::require_non_negative(owner, "stall_speed [rad/s]", options_.stall_speed);
    detail::require_positive(owner, "stall_time [s]", options_.stall_time);
    detail::require_positive(owner, "sustained_limit_time [s]", options_.sustained_limit_time);
    if (!(options_.sustained_limit_share > 0.0 && options_.sustained_limit_share <= 1.0))
      detail::throw_config_error(owner, "sustained_limit_share", "in (0, 1] (1 disables it)",
                                 options_.sustained_limit_share);
    max_step_ = options_.max_torque_rate * options_.period;
    share_gain_ = std::min(1.0, options_.period / options_.sustained_limit_time);
    stall_ticks_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(options_.stall_time / options_.period - 1e-9)));
    soft_start_ticks_ = static_cast<std::uint64_t>(std::ceil(options_.torque_limits.maxCoeff() / max_step_ - 1e-9));
    hold_ticks_ = static_cast<std::uint64_t>(std::ceil(options_.hold_time / options_.period - 1e-9));
    settle_ticks_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(options_.settle_time / options_.period - 1e-9)));
    reckoning_ticks_ = static_cast<std::uint64_t>(std::ceil(options_.reckoning_time / options_.period - 1e-9));
    command_ = target_ = hold_position_ = last_position_ = last_hold_torque_ = Eigen::VectorXd::Zero(n);
  }

  /// One tick: the command [N m] for the composed `torque` [N m], this tick's measured
  /// `position` q [rad] (empty: the hold has no spring) and `velocity` dq [rad/s] and state
  /// `sequence` number, the `hold_torque` [N m] the safe mode settles to (g(q), or zero), the
  /// fault the controller found this tick (`upstream`, none when healthy; a non_finite_input or
  /// size_mismatch also marks the state unusable), the largest task error coordinate [m or rad]
  /// for the stall monitor (NaN: none watched), and whether q and dq are an `estimated` state the
  /// caller vouches for (a prediction through a lost or non-finite reading): the hold then uses
  /// them even where the watchdog finds the sequence stale.
  const Eigen::VectorXd& apply(const Eigen::Ref<const Eigen::VectorXd>& torque,
                               const Eigen::Ref<const Eigen::VectorXd>& position,
                               const Eigen::Ref<const Eigen::VectorXd>& velocity, std::uint64_t sequence,
                               const Eigen::Ref<const Eigen::VectorXd>& hold_torque, FaultReason upstream,
                               double task_error, bool estimated = false) noexcept {
    ++counts_.ticks;
    FaultReason found = upstream;
    const Eigen::Index n = joints();
    const bool sizes_match = torque.size() == n && velocity.size() == n && hold_torque.size() == n &&
                             (position.size() == n || position.size() == 0);
    bool state_usable = sizes_match && upstream != FaultReason::non_finite_input && upstream != FaultReason::size_mismatch;
    bool non_finite = upstream == FaultReason::non_finite_input || upstream == FaultReason::non_finite_output;
    if (!sizes_match) {
      keep_first(found, FaultReason::size_mismatch);
    } else {
      if (!velocity.allFinite() || !hold_torque.allFinite() || !position.allFinite()) {
        keep_first(found, FaultReason::non_finite_input);
        state_usable = false;
        non_finite = true;
      }
      if (!torque.allFinite()) {
        keep_first(found, FaultReason::non_finite_output);
        non_finite = true;
      }
    }
    counts_.non_finite += non_finite;

    const bool repeated = has_sequence_ && sequence == last_sequence_;
    stale_run_ = repeated ? stale_run_ + 1 : 0;
    has_sequence_ = true;
    last_sequence_ = sequence;
    counts_.repeated_state += repeated;
    if (stale_run_ >= options_.stale_ticks) {
      ++counts_.stale;
      keep_first(found, FaultReason::stale_state);
      state_usable = false;
    }
    const bool finite_state = sizes_match && velocity.allFinite() && position.allFinite();
    const bool hold_usable = finite_state && (state_usable || estimated);
    const bool positioned = hold_usable && position.size() == n;
    if (fault_ == FaultReason::none) latch(found);
    if (positioned && phase_ == SafePhase::none) {
      last_position_ = position;
      has_last_position_ = true;
    }
    if (sizes_match && hold_torque.allFinite()) last_hold_torque_ = hold_torque;

    if (phase_ == SafePhase::none) {
      target_ = torque;
    } else {
      safe_target(positioned ? &position : nullptr, hold_usable ? &velocity : nullptr, estimated && !state_usable);
    }
    counts_.safe_mode += phase_ != SafePhase::none;

    const bool saturated = saturate();
    const bool rate_limited = limit_rate();
    counts_.saturated += saturated;
    counts_.rate_limited += rate_limited;
    watch_rate_limiting(rate_limited);
    status_.limiter_active = saturated || rate_limited;
    monitor_stall(sizes_match && state_usable, velocity, task_error);
    return command_;
  }

  /// The same tick for a caller without a position: the hold has no spring (damping alone).
  const Eigen::VectorXd& apply(const Eigen::Ref<const Eigen::VectorXd>& torque,
                               const Eigen::Ref<const Eigen::VectorXd>& velocity, std::uint64_t sequence,
                               const Eigen::Ref<const Eigen::VectorXd>& hold_torque,
                               FaultReason upstream = FaultReason::none,
                               double task_error = std::numeric_limits<double>::quiet_NaN()) noexcept {
    return apply(torque, Eigen::VectorXd::ConstMapType(nullptr, 0), velocity, sequence, hold_torque, upstream,
                 task_error);
  }

  /// The stop button: latches stop_requested (a fault already latched keeps its reason) from now
  /// on, with the hold of the safe mode from the next tick. Cleared only by reset().
  void stop() noexcept {
    stop_requested_ = true;
    if (fault_ == FaultReason::none) latch(FaultReason::stop_requested);
  }

  /// Clears the latched fault and the watchdog's and the stall monitor's memory; the rate
  /// limiter goes on from the last command (no jump).
  void reset() noexcept {
    fault_ = FaultReason::none;
    phase_ = SafePhase::none;
    stop_requested_ = false;
    has_last_position_ = false;
    safe_ticks_ = 0;
    estimated_run_ = 0;
    has_sequence_ = false;
    stale_run_ = 0;
    stall_run_ = 0;
    rate_limited_share_ = 0.0;
    status_ = OutputStatus{};
  }
  /// reset(), and back to the state at construction: the next command is soft-started again
  /// and the counts restart from zero.
  void restart() noexcept {
    reset();
    command_.setZero();
    started_ = false;
    soft_starting_ = true;
    soft_start_elapsed_ = 0;
    counts_ = OutputStageCounts{};
  }

  /// The first fault since the last reset (none while healthy): it holds the safe mode.
  FaultReason fault() const noexcept { return fault_; }
  bool safe_mode() const noexcept { return fault_ != FaultReason::none; }
  /// The safe mode's phase (none while healthy).
  SafePhase safe_phase() const noexcept { return phase_; }
  /// stop() was called since the last reset (also when an earlier fault kept its reason).
  bool stop_requested() const noexcept { return stop_requested_; }
  /// The pose the safe mode holds [rad] (valid while has_hold_position()).
  const Eigen::VectorXd& hold_position() const noexcept { return hold_position_; }
  bool has_hold_position() const noexcept { return has_hold_position_; }
  const OutputStatus& status() const noexcept { return status_; }
  const OutputStageCounts& counts() const noexcept { return counts_; }
  /// The last command [N m].
  const Eigen::VectorXd& command() const noexcept { return command_; }
  /// The options with their defaults filled in (stale_ticks, safe_damping).
  const OutputStageOptions& options() const noexcept { return options_; }
  Eigen::Index joints() const noexcept { return command_.size(); }
  /// r_max T [N m]: the largest change of a joint's command in one tick.
  double max_step() const noexcept { return max_step_; }

 private:
  static std::string indexed(const char* field, Eigen::Index i, const char* unit) {
    return std::string(field) + "[" + std::to_string(i) + "] [" + unit + "]";
  }
  static void keep_first(FaultReason& found, FaultReason reason) noexcept {
    if (found == FaultReason::none) found = reason;
  }

  /// Enters the safe mode for `reason` (none: stays healthy): the last usable position becomes the
  /// held pose.
  void latch(FaultReason reason) noexcept {
    if (reason == FaultReason::none) return;
    fault_ = reason;
    phase_ = options_.hold_time > 0.0 ? SafePhase::hold : SafePhase::settle;
    safe_ticks_ = 0;
    estimated_run_ = 0;
    hold_position_ = last_position_;
    has_hold_position_ = has_last_position_;
  }

  /// target_ for this tick of the safe mode, with this tick's position and velocity where they
  /// are usable (nullptr where not), and the phase advanced. A hold on an `estimated` state does
  /// not advance: settling without a measurement (the spring gone, g of a drifting estimate) lets
  /// gravity pull the arm away, so the settle waits for a measured state; after reckoning_time
  /// of estimates the arm is released to its brakes, until reset().
  void safe_target(const Eigen::Ref<const Eigen::VectorXd>* position,
                   const Eigen::Ref<const Eigen::VectorXd>* velocity, bool estimated) noexcept {
    estimated_run_ = estimated ? estimated_run_ + 1 : 0;
    if (estimated_run_ > reckoning_ticks_) phase_ = SafePhase::released;
    if (phase_ == SafePhase::released) {
      target_.setZero();
      return;
    }
    if (velocity == nullptr && phase_ == SafePhase::hold) {
      phase_ = SafePhase::settle;  // nothing to hold against: settle from now on
      safe_ticks_ = hold_ticks_;
    }
    const std::uint64_t settled = safe_ticks_ > hold_ticks_ ? safe_ticks_ - hold_ticks_ : 0;
    const double s = std::min(1.0, static_cast<double>(settled) / static_cast<double>(settle_ticks_));
    if (phase_ != SafePhase::hold) phase_ = s < 1.0 ? SafePhase::settle : SafePhase::settled;
    target_ = last_hold_torque_;
    if (position != nullptr && has_hold_position_)
      target_ += (1.0 - s) * options_.hold_stiffness.cwiseProduct(hold_position_ - *position);
    if (velocity != nullptr) target_ -= options_.safe_damping.cwiseProduct(*velocity);
    if (!(estimated && phase_ == SafePhase::hold)) ++safe_ticks_;
    if (phase_ == SafePhase::hold && safe_ticks_ >= hold_ticks_) phase_ = SafePhase::settle;
  }

  bool saturate() noexcept {
    bool acted = false;
    for (Eigen::Index i = 0; i < joints(); ++i) {
      const double limit = options_.torque_limits[i];
      const double clamped = std::clamp(target_[i], -limit, limit);
      acted = acted || clamped != target_[i];
      target_[i] = clamped;
    }
    return acted;
  }

  bool limit_rate() noexcept {
    if (!started_) {
      started_ = true;
      if (!options_.soft_start) {
        command_ = target_;
        return false;
      }
    }
    bool acted = false;
    for (Eigen::Index i = 0; i < joints(); ++i) {
      const double change = target_[i] - command_[i];
      if (std::abs(change) <= max_step_) {
        command_[i] = target_[i];
      } else {
        command_[i] += std::copysign(max_step_, change);
        acted = true;
      }
    }
    return acted;
  }

  /// The exponential average of the rate limiter's activity, after the soft start's ramp (which
  /// ends on the first unlimited tick, or once a ramp to the largest limit would have ended);
  /// above sustained_limit_share it latches sustained_rate_limit (from the next tick on).
  void watch_rate_limiting(bool rate_limited) noexcept {
    if (soft_starting_) {
      ++soft_start_elapsed_;
      soft_starting_ = options_.soft_start && rate_limited && soft_start_elapsed_ <= soft_start_ticks_;
      if (soft_starting_) return;
    }
    rate_limited_share_ += share_gain_ * ((rate_limited ? 1.0 : 0.0) - rate_limited_share_);
    if (fault_ == FaultReason::none && rate_limited_share_ > options_.sustained_limit_share)
      latch(FaultReason::sustained_rate_limit);
  }

  void monitor_stall(bool velocity_usable, const Eigen::Ref<const Eigen::VectorXd>& velocity, double task_error) noexcept {
    const bool still = velocity_usable && velocity.cwiseAbs().maxCoeff() < options_.stall_speed;
    const bool far = std::isfinite(task_error) && task_error > options_.stall_error;
    stall_run_ = (fault_ == FaultReason::none && still && far) ? stall_run_ + 1 : 0;
    status_.stalled = stall_run_ >= stall_ticks_;
    counts_.stalled += status_.stalled;
  }

  OutputStageOptions options_;
  double max_step_ = 0.0;
  double share_gain_ = 1.0;
  double rate_limited_share_ = 0.0;
  bool soft_starting_ = true;
  std::uint64_t soft_start_ticks_ = 0, soft_start_elapsed_ = 0;
  std::uint64_t stall_ticks_ = 1;
  Eigen::VectorXd command_, target_;
  FaultReason fault_ = FaultReason::none;
  // The safe mode: its phase, the ticks since the fault, the hold's and the settle's lengths,
  // q_h, the position of the last healthy tick with a usable one, the last finite g.
  SafePhase phase_ = SafePhase::none;
  bool stop_requested_ = false;
  std::uint64_t safe_ticks_ = 0, hold_ticks_ = 0, settle_ticks_ = 1;
  /// Consecutive safe-mode ticks on an estimated state, and how many release the arm.
  std::uint64_t estimated_run_ = 0, reckoning_ticks_ = 0;
  Eigen::VectorXd hold_position_, last_position_, last_hold_torque_;
  bool has_hold_position_ = false, has_last_position_ = false;
  OutputStatus status_;
  OutputStageCounts counts_;
  bool started_ = false;
  bool has_sequence_ = false;
  std::uint64_t last_sequence_ = 0;
  long stale_run_ = 0;
  std::uint64_t stall_run_ = 0;
};

}  // namespace agonist
