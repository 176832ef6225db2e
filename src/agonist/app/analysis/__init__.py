"""The analysis layer: metrics computed from traces (energy balance, errors, torque rates)."""

from agonist.app.analysis.energy import (
    FIC_STATE_COLUMNS,
    EnergyBalance,
    energy_balance,
    fic_axis_storage,
    fic_state,
    fic_storage,
    reference_work,
)
from agonist.app.analysis.limiter_events import EVENT_KINDS, first_limiter_event
from agonist.app.analysis.metrics import max_torque_rate, rmse, torque_rate_summary, torque_rates
from agonist.app.analysis.phases import phase_statistics

__all__ = ["EVENT_KINDS", "FIC_STATE_COLUMNS", "EnergyBalance", "energy_balance", "fic_axis_storage", "fic_state",
           "fic_storage", "first_limiter_event", "max_torque_rate", "phase_statistics", "reference_work", "rmse",
           "torque_rate_summary", "torque_rates"]
