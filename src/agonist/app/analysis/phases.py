"""What an FIC's phase switches do, from a trace (docs/theory.md, "The antagonist's chatter"):
how often each axis switches, the convergence stiffness K_c it converges with, and the storage
each convergence episode creates across its two switches, for the episodes that started
beyond x_0."""

from __future__ import annotations

import numpy as np

from agonist.app.analysis.energy import fic_axis_storage


def phase_statistics(profiles, error: np.ndarray, state, rate: float, window=None) -> dict:
    """Per axis, over the ticks in ``window`` (default all): ``switches_per_s`` (phase changes
    per second), ``convergence_stiffness_p50`` and ``_max`` [N/m or N m/rad] over the converging
    ticks (0 where there are none), ``exits`` (convergence-to-divergence switches) and
    ``exit_energy_above_x0_j`` [J]: the sum, over the exits from a convergence whose |x_max|
    exceeded x_0, of the storage the switch created (E(e) after minus K_c e (e - x_max) / 2
    before), at ``error`` (e.g. the true error). ``state``: the FIC's state columns
    (``agonist.app.analysis.fic_state``); for the continuous rule a phase is whether the force lies on
    its profile."""
    diverging = np.asarray(state["diverging"], bool)
    peak_error, convergence_stiffness = state["peak_error"], state["convergence_stiffness"]
    ticks = len(diverging)
    window = np.ones(ticks, bool) if window is None else np.asarray(window, bool)[:ticks]
    storage = fic_axis_storage(profiles, error, state)
    change = np.diff(diverging.astype(int), axis=0)
    inside = window[1:]
    seconds = max(np.count_nonzero(window) / rate, 1.0 / rate)
    statistics = {"switches_per_s": [], "convergence_stiffness_p50": [], "convergence_stiffness_max": [],
                  "exits": [], "exit_energy_above_x0_j": []}
    for axis, profile in enumerate(profiles):
        converging = ~diverging[:, axis] & window
        stiffness = convergence_stiffness[converging, axis]
        exits = np.flatnonzero((change[:, axis] == 1) & inside)  # tick k converging, k + 1 diverging
        entries = np.flatnonzero(change[:, axis] == -1)  # tick j diverging, j + 1 converging
        entry = entries[np.maximum(np.searchsorted(entries, exits) - 1, 0)] if entries.size else exits
        paired = entries.size > 0
        beyond = np.abs(peak_error[exits, axis]) > profile.linear_limit
        jump = np.diff(storage[:, axis])
        created = jump[exits] + (jump[entry] if paired else 0.0)
        statistics["switches_per_s"].append(round(float(np.count_nonzero(change[inside, axis]) / seconds), 2))
        statistics["convergence_stiffness_p50"].append(round(float(np.median(stiffness)), 1) if stiffness.size else 0.0)
        statistics["convergence_stiffness_max"].append(round(float(stiffness.max()), 1) if stiffness.size else 0.0)
        statistics["exits"].append(int(exits.size))
        statistics["exit_energy_above_x0_j"].append(round(float(created[beyond].sum()), 6))
    return statistics
