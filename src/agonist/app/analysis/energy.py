"""Passivity from a trace (docs/theory.md, "Energy"): the robot's kinetic energy, the gravity potential and the
controllers' storage must never exceed their start plus the work done by external forces
(pushes, contacts, environment springs, joint-limit constraints) and by moving references.

A task's storage S changes at dS/dt = h . (v_d - v): the robot receives h . v through the
torque J^T h, and a moving target injects h . v_d, which the control layer records as each
task's ``reference_power``. So with kinetic energy T, gravity potential V and the external
power P_ext, d(T + V + S)/dt = P_ext + sum over tasks of h . v_d, and a passive controller keeps
T + V + S <= start + W_ext + W_ref (less whatever its phase switches dissipate).

Hand guiding's admittance (docs/theory.md, "Hand guiding") is a storage of its own, S_a, which
the task's storage includes; its port is the force past the deadband, whose work W_a the task
records (``admittance_work``). W_a joins W_ref: the admittance moves the target, and the target's
motion works on the law's storage (h . v_a is in the reference power)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnergyBalance:
    """The energy budget of a run, per control tick [J]."""

    total: np.ndarray  #: kinetic + gravity potential (unless compensated) + controller storage
    bound: np.ndarray  #: total at the start + work of the external forces and of the references so far
    tolerance: float  #: the integration tolerance the check allows [J]

    @property
    def excess(self) -> float:
        """max(total - bound) [J]: positive when the run gained energy from nowhere."""
        return float(np.max(self.total - self.bound))

    @property
    def bounded(self) -> bool:
        """True when the total never exceeds its bound by more than the tolerance."""
        return bool(self.excess <= self.tolerance)


def energy_balance(trace, gravity_compensated: bool = False, relative_tolerance: float = 1e-3,
                   absolute_tolerance: float = 1e-3, storage=None) -> EnergyBalance:
    """The energy balance of a trace from ``agonist.sim.simulate`` (see the module docstring).

    With ``gravity_compensated`` the gravity potential is left out: the arm's own compensation
    (the hardware plant's, exact) or the controller's model (exact only with an exact model)
    then cancels gravity's work, so the check means the same with and without it. ``storage``
    [J per tick] replaces the controller's own storage (e.g. ``fic_storage`` of the true error,
    docs/theory.md "Truth, not belief"). The tolerance is ``absolute_tolerance +
    relative_tolerance * scale`` [J], with scale the largest magnitude of the kinetic energy, the
    storage and the external and reference work (the sampled-data loop and the integrator make
    small errors of that order).
    """
    kinetic = trace["energy_kinetic"]
    if storage is None:
        storage = trace["energy_controller"] if "energy_controller" in trace else np.zeros_like(kinetic)
    potential = (np.zeros_like(kinetic) if gravity_compensated
                 else trace["energy_potential"] - trace["energy_potential"][0])
    total = kinetic + potential + storage
    bound = total[0] + trace["work_external"] + reference_work(trace)
    # The gravity potential is a reservoir, not a measure of the loop's integration error: it stays
    # out of the scale, so that the check means the same with and without compensation.
    scale = max(np.abs(kinetic).max(), np.abs(storage).max(), np.abs(trace["work_external"]).max(),
                np.abs(reference_work(trace)).max())
    return EnergyBalance(total, bound, absolute_tolerance + relative_tolerance * scale)


def reference_work(trace) -> np.ndarray:
    """W_ref [J] at each tick: the work the moving targets did on the tasks' storage before it,
    sum_j<k P_ref,j (t_j+1 - t_j), with P_ref the tasks' recorded reference power held per tick;
    plus the work the interaction force did on the hand-guiding admittances (recorded per tick)."""
    power = sum((trace[name] for name in trace.columns if name.endswith(".reference_power")),
                np.zeros(len(trace)))
    steps = np.diff(trace["time"], append=trace["time"][-1])
    admittance = sum((np.asarray(trace[name], float) for name in trace.columns if name.endswith(".admittance_work")),
                     np.zeros(len(trace)))
    return np.concatenate([[0.0], np.cumsum(power * steps)[:-1]]) + admittance


#: The per-axis FIC state a task's telemetry records (``task.<name>.<column>``, N x axes each).
FIC_STATE_COLUMNS = ("diverging", "peak_error", "convergence_stiffness", "spring_force", "storage_stiffness")


def fic_state(trace, task: str) -> dict:
    """The FIC state columns of task ``task`` in a trace (``FIC_STATE_COLUMNS``, N x axes each)."""
    return {name: np.asarray(trace[f"task.{task}.{name}"]) for name in FIC_STATE_COLUMNS}


def fic_axis_storage(profiles, error: np.ndarray, state) -> np.ndarray:
    """The storage [J] per tick and axis (N x axes) of an FIC with one profile per axis,
    evaluated at ``error`` (N x axes; e.g. the true error where the controller saw a noisy one)
    with the controller's state (``fic_state``): for the papers' rules E(e) while diverging and
    K_c e (e - x_max) / 2 while converging; for the continuous rule (storage_stiffness kappa > 0)
    E(e) + (F(e) - h)^2 / (2 kappa) with its force state h = spring_force (docs/theory.md)."""
    error = np.atleast_2d(np.asarray(error, float))
    storage = np.zeros_like(error)
    for axis, profile in enumerate(profiles):
        e = np.ascontiguousarray(error[:, axis])
        spring = 0.5 * state["convergence_stiffness"][:, axis] * e * (e - state["peak_error"][:, axis])
        papers = np.where(np.asarray(state["diverging"][:, axis], bool), profile.energy(e), spring)
        kappa = state["storage_stiffness"][:, axis]
        gap = profile.force(e) - state["spring_force"][:, axis]
        continuous = profile.energy(e) + 0.5 * gap**2 / np.where(kappa > 0, kappa, 1.0)
        storage[:, axis] = np.where(kappa > 0, continuous, papers)
    return storage


def fic_storage(profiles, error, state) -> np.ndarray:
    """The total of ``fic_axis_storage`` per tick [J]."""
    return fic_axis_storage(profiles, error, state).sum(axis=1)
