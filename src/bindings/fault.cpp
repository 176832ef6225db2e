// agonist._core: the bindings of include/agonist/fault.hpp.
#include "common.hpp"

namespace agonist::bindings {

void bind_fault(nb::module_& m) {
  nb::enum_<FaultReason>(m, "FaultReason", "Why a tick fell back to its safe output (latched until reset).")
      .value("none", FaultReason::none)
      .value("non_finite_input", FaultReason::non_finite_input)
      .value("size_mismatch", FaultReason::size_mismatch)
      .value("non_finite_output", FaultReason::non_finite_output)
      .value("law_fault", FaultReason::law_fault)
      .value("projection_fault", FaultReason::projection_fault)
      .value("missing_target", FaultReason::missing_target)
      .value("missing_reading", FaultReason::missing_reading)
      .value("stale_state", FaultReason::stale_state)
      .value("sustained_rate_limit", FaultReason::sustained_rate_limit)
      .value("stop_requested", FaultReason::stop_requested);
}

}  // namespace agonist::bindings
