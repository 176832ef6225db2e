// agonist._core: the bindings of include/agonist/output_stage.hpp: the stage between a
// controller and a torque interface, its counts and its statuses.
#include <cstdint>
#include <limits>

#include "agonist/output_stage.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_output_stage(nb::module_& m) {
  nb::enum_<SafePhase>(m, "SafePhase", "The safe mode's phase: none (healthy), hold, settle, settled, released (to the brakes).")
      .value("none", SafePhase::none)
      .value("hold", SafePhase::hold)
      .value("settle", SafePhase::settle)
      .value("settled", SafePhase::settled)
      .value("released", SafePhase::released);

  nb::class_<OutputStageCounts>(m, "OutputStageCounts", "How many ticks each stage acted on.")
      .def_ro("ticks", &OutputStageCounts::ticks)
      .def_ro("non_finite", &OutputStageCounts::non_finite, "Ticks with a non-finite torque or state.")
      .def_ro("repeated_state", &OutputStageCounts::repeated_state, "Ticks that repeated the last sequence number.")
      .def_ro("stale", &OutputStageCounts::stale, "Ticks the watchdog found the state stale.")
      .def_ro("saturated", &OutputStageCounts::saturated, "Ticks with a joint at its torque limit.")
      .def_ro("rate_limited", &OutputStageCounts::rate_limited, "Ticks with a joint held to the rate limit.")
      .def_ro("safe_mode", &OutputStageCounts::safe_mode, "Ticks in safe mode.")
      .def_ro("stalled", &OutputStageCounts::stalled, "Ticks with the stalled status.");

  nb::class_<OutputStatus>(m, "OutputStatus", "Warnings of the last tick (they latch nothing).")
      .def_ro("limiter_active", &OutputStatus::limiter_active, "The saturation or the rate limiter acted.")
      .def_ro("stalled", &OutputStatus::stalled,
              "The task error stayed above stall_error with |dq| below stall_speed for stall_time.");

  nb::class_<OutputStage>(m, "OutputStage",
                          "The output stage: non-finite guard, stale-state watchdog, saturation and torque\n"
                          "rate limit, with a latched safe mode (docs/theory.md, \"The output stage\").")
      .def("__init__", [](OutputStage* self, double period, const VectorX& torque_limits, double max_torque_rate,
                          long stale_ticks, std::optional<VectorX> safe_damping, bool soft_start, double stall_error,
                          double stall_speed, double stall_time, double sustained_limit_time,
                          double sustained_limit_share, double hold_time, double settle_time,
                          std::optional<VectorX> hold_stiffness, bool interface_compensates_gravity,
                          double reckoning_time) {
             OutputStageOptions options;
             options.period = period;
             options.torque_limits = torque_limits;
             options.max_torque_rate = max_torque_rate;
             options.stale_ticks = stale_ticks;
             options.safe_damping = safe_damping.value_or(VectorX());
             options.soft_start = soft_start;
             options.stall_error = stall_error;
             options.stall_speed = stall_speed;
             options.stall_time = stall_time;
             options.sustained_limit_time = sustained_limit_time;
             options.sustained_limit_share = sustained_limit_share;
             options.hold_time = hold_time;
             options.settle_time = settle_time;
             options.hold_stiffness = hold_stiffness.value_or(VectorX());
             options.interface_compensates_gravity = interface_compensates_gravity;
             options.reckoning_time = reckoning_time;
             new (self) OutputStage(options);
           }, "period"_a, "torque_limits"_a, "max_torque_rate"_a = OutputStageOptions{}.max_torque_rate,
           "stale_ticks"_a = 0, "safe_damping"_a = nb::none(), "soft_start"_a = true,
           "stall_error"_a = OutputStageOptions{}.stall_error, "stall_speed"_a = OutputStageOptions{}.stall_speed,
           "stall_time"_a = OutputStageOptions{}.stall_time,
           "sustained_limit_time"_a = OutputStageOptions{}.sustained_limit_time,
           "sustained_limit_share"_a = OutputStageOptions{}.sustained_limit_share,
           "hold_time"_a = OutputStageOptions{}.hold_time, "settle_time"_a = OutputStageOptions{}.settle_time,
           "hold_stiffness"_a = nb::none(),
           "interface_compensates_gravity"_a = OutputStageOptions{}.interface_compensates_gravity,
           "reckoning_time"_a = OutputStageOptions{}.reckoning_time)
      .def("apply", [](OutputStage& stage, const VectorRef& torque, const VectorRef& velocity, std::uint64_t sequence,
                       const VectorRef& hold_torque, FaultReason upstream, double task_error,
                       std::optional<VectorX> position, bool estimated) {
             return VectorX(stage.apply(torque, position.value_or(VectorX()), velocity, sequence, hold_torque, upstream,
                                        task_error, estimated));
           }, "torque"_a, "velocity"_a, "sequence"_a, "hold_torque"_a, "upstream"_a = FaultReason::none,
           "task_error"_a = std::numeric_limits<double>::quiet_NaN(), "position"_a = nb::none(), "estimated"_a = false,
           "One tick: the command [N m] for the composed torque [N m], dq [rad/s], the state's sequence\n"
           "number, the safe mode's hold torque [N m] (g(q) or zeros), the controller's fault of this tick,\n"
           "the largest task error [m or rad] (NaN: none), q [rad] for the hold's spring (None: damping\n"
           "alone) and whether q and dq are an estimate the hold may use on a stale tick.")
      .def("stop", &OutputStage::stop, "The stop button: latches stop_requested until reset().")
      .def_prop_ro("safe_phase", &OutputStage::safe_phase)
      .def_prop_ro("stop_requested", &OutputStage::stop_requested)
      .def_prop_ro("hold_position", [](const OutputStage& s) -> std::optional<VectorX> {
             if (!s.has_hold_position()) return std::nullopt;
             return s.hold_position();
           }, "q_h [rad], the pose the safe mode holds (None while healthy or without one).")
      .def_prop_ro("hold_time", [](const OutputStage& s) { return s.options().hold_time; }, "[s].")
      .def_prop_ro("settle_time", [](const OutputStage& s) { return s.options().settle_time; }, "[s].")
      .def_prop_ro("hold_stiffness", [](const OutputStage& s) { return s.options().hold_stiffness; }, "K_hold [N m/rad].")
      .def_prop_ro("reckoning_time", [](const OutputStage& s) { return s.options().reckoning_time; }, "[s].")
      .def_prop_ro("interface_compensates_gravity",
                   [](const OutputStage& s) { return s.options().interface_compensates_gravity; })
      .def("reset", &OutputStage::reset, "Clears the fault and the watchdog; the rate limit goes on from the last command.")
      .def("restart", &OutputStage::restart, "reset(), a new soft start and counts from zero.")
      .def_prop_ro("fault_reason", &OutputStage::fault)
      .def_prop_ro("safe_mode", &OutputStage::safe_mode)
      .def_prop_ro("status", &OutputStage::status)
      .def_prop_ro("counts", &OutputStage::counts)
      .def_prop_ro("command", [](const OutputStage& s) { return VectorX(s.command()); }, "The last command [N m].")
      .def_prop_ro("nv", &OutputStage::joints)
      .def_prop_ro("period", [](const OutputStage& s) { return s.options().period; }, "T [s].")
      .def_prop_ro("torque_limits", [](const OutputStage& s) { return s.options().torque_limits; }, "[N m].")
      .def_prop_ro("max_torque_rate", [](const OutputStage& s) { return s.options().max_torque_rate; }, "[N m/s].")
      .def_prop_ro("max_step", &OutputStage::max_step, "r_max T [N m].")
      .def_prop_ro("stale_ticks", [](const OutputStage& s) { return s.options().stale_ticks; })
      .def_prop_ro("safe_damping", [](const OutputStage& s) { return s.options().safe_damping; }, "[N m s/rad].")
      .def_prop_ro("soft_start", [](const OutputStage& s) { return s.options().soft_start; })
      .def_prop_ro("stall_error", [](const OutputStage& s) { return s.options().stall_error; }, "[m or rad].")
      .def_prop_ro("stall_speed", [](const OutputStage& s) { return s.options().stall_speed; }, "[rad/s].")
      .def_prop_ro("stall_time", [](const OutputStage& s) { return s.options().stall_time; }, "[s].")
      .def_prop_ro("sustained_limit_time", [](const OutputStage& s) { return s.options().sustained_limit_time; },
                   "[s].")
      .def_prop_ro("sustained_limit_share", [](const OutputStage& s) { return s.options().sustained_limit_share; })
      .def_static("default_stale_ticks", &OutputStage::default_stale_ticks, "period"_a,
                  "ceil(10 ms / T) ticks, at least 10.");
}

}  // namespace agonist::bindings
