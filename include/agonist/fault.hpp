// agonist: why a controller tick fell back to its safe output.
#pragma once

#include <cstdint>

namespace agonist {

/// The reason a tick returned the safe output instead of the composed torque (the first one
/// found, latched until reset). Readable from C++ and Python, like a result code.
enum class FaultReason : std::uint8_t {
  none = 0,
  /// q, dq or a reading was NaN or Inf.
  non_finite_input,
  /// An input had the wrong number of entries.
  size_mismatch,
  /// The composed torque was not finite.
  non_finite_output,
  /// A law latched its own fault (a non-finite error reached it, an invalid retune).
  law_fault,
  /// A projection could not be formed (a per-tick W that is not positive definite).
  projection_fault,
  /// A task was ticked before its target was set.
  missing_target,
  /// A task that needs a reading (force feedback) got none.
  missing_reading,
  /// The state's sequence number did not advance for too long (the output stage's watchdog).
  stale_state,
  /// The output stage's rate limiter acted on most ticks for a while: the law fights the
  /// interface's rate limit (a chattering or unstable loop).
  sustained_rate_limit,
  /// Someone pressed stop (OutputStage::stop: the API, Ctrl-C on a run on an arm, a Franka's user
  /// stop): latched like any fault, cleared only by reset().
  stop_requested,
};

/// The enum's name as text ("none", "non_finite_input", ...).
constexpr const char* fault_name(FaultReason reason) noexcept {
  switch (reason) {
    case FaultReason::none: return "none";
    case FaultReason::non_finite_input: return "non_finite_input";
    case FaultReason::size_mismatch: return "size_mismatch";
    case FaultReason::non_finite_output: return "non_finite_output";
    case FaultReason::law_fault: return "law_fault";
    case FaultReason::projection_fault: return "projection_fault";
    case FaultReason::missing_target: return "missing_target";
    case FaultReason::missing_reading: return "missing_reading";
    case FaultReason::stale_state: return "stale_state";
    case FaultReason::sustained_rate_limit: return "sustained_rate_limit";
    case FaultReason::stop_requested: return "stop_requested";
  }
  return "unknown";
}

}  // namespace agonist
