"""The first thing to run: a force profile and a fractal-impedance trajectory, printed.

``agonist demo`` prints paper 000's end-effector profile (Table 1, eq. 6-7) on a few errors, then
a 1 kg mass released from rest 5.1 mm from its target (x_0 + 2b, in the sigmoid band) under
that profile with each convergence rule at a 1 kHz zero-order hold: the original rule's force
drops from F(x_max) = 133.1 N to 2 E(x_max) / x_max = 28.3 N at the switch to convergence, the
antagonist's does not (docs/theory.md). A third run adds the hold-averaged force (docs/theory.md), which
removes the energy the zero-order hold injects into the stiff convergence spring.
"""

from dataclasses import dataclass

import numpy as np

from agonist._core import FractalImpedance, Profile, Sigmoid

#: Paper 000 Table 1, end-effector translation (simulation gains).
TABLE1_TRANSLATION = dict(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)


@dataclass
class MassTrajectory:
    """Samples of a 1-DoF mass driven by an FIC towards x_d = 0, one per control tick."""

    time: np.ndarray  #: t [s]
    position: np.ndarray  #: x [m]
    velocity: np.ndarray  #: dx/dt [m/s]
    force: np.ndarray  #: h [N], held over the tick
    diverging: np.ndarray  #: the FIC phase at each tick
    stored_energy: np.ndarray  #: the FIC storage function [J]

    @property
    def total_energy(self) -> np.ndarray:
        """Kinetic plus stored energy [J] (the mass is 1 kg unless said otherwise)."""
        return 0.5 * self.velocity**2 + self.stored_energy


def simulate_mass(fic: FractalImpedance, position: float, velocity: float = 0.0, mass: float = 1.0,
                  control_period: float = 1e-3, substeps: int = 4, duration: float = 0.5) -> MassTrajectory:
    """Integrates m x'' = h for a still target x_d = 0 (e = -x, de/dt = -dx/dt).

    The force is computed once per control period [s] from the sampled state and held over
    ``substeps`` semi-implicit Euler steps (a zero-order hold). ``mass`` in kg.
    """
    ticks = int(round(duration / control_period))
    dt = control_period / substeps
    x, v = float(position), float(velocity)
    samples = np.zeros((ticks, 6))
    for k in range(ticks):
        force = fic.update([-x], [-v], [v])[0]
        samples[k] = (k * control_period, x, v, force, fic.diverging[0], fic.stored_energy[0])
        for _ in range(substeps):
            v += force / mass * dt
            x += v * dt
    time, x_samples, v_samples, forces, diverging, stored = samples.T
    return MassTrajectory(time, x_samples, v_samples, forces, diverging.astype(bool), stored)


def profile_table(profile: Profile, errors) -> str:
    """A text table of F(e) and E(e)."""
    lines = [f"{'e [mm]':>10} {'F(e) [N]':>12} {'E(e) [mJ]':>12}"]
    for e in errors:
        lines.append(f"{1e3 * e:10.3f} {profile.force(e):12.4f} {1e3 * profile.energy(e):12.4f}")
    return "\n".join(lines)


def run() -> str:
    """The demo's whole printout."""
    profile = Sigmoid(**TABLE1_TRANSLATION)
    out = [f"Force profile (paper 000 eq. 6-7, Table 1 end-effector): {profile!r}",
           profile_table(profile, [0.0, 0.0025, 0.005, 0.00505, 0.0051, 0.0055, 0.006, 0.01, 0.02]),
           "",
           "A 1 kg mass released from rest 5.1 mm from its target, 1 kHz zero-order hold:"]
    for rule, hold_period in (("original", 0.0), ("antagonist", 0.0), ("antagonist", 1e-3)):
        fic = FractalImpedance([profile], rule=rule, hold_period=hold_period)
        trajectory = simulate_mass(fic, position=0.0051, duration=0.06)
        switch = int(np.argmax(~trajectory.diverging[1:])) + 1
        out.append(f"\nrule = {rule}, hold_period = {1e3 * hold_period:g} ms")
        out.append(f"{'t [ms]':>8} {'x [mm]':>9} {'h [N]':>9} {'phase':>11} {'E_total [mJ]':>13}")
        for k in list(range(0, 20, 2)) + list(range(20, len(trajectory.time), 10)):
            phase = "diverging" if trajectory.diverging[k] else "converging"
            out.append(f"{1e3 * trajectory.time[k]:8.0f} {1e3 * trajectory.position[k]:9.3f} "
                       f"{trajectory.force[k]:9.2f} {phase:>11} {1e3 * trajectory.total_energy[k]:13.4f}")
        out.append(f"force before / at the switch to convergence (t = {1e3 * trajectory.time[switch]:.0f} ms): "
                   f"{trajectory.force[switch - 1]:.2f} N / {trajectory.force[switch]:.2f} N; "
                   f"largest energy after it {1e3 * trajectory.total_energy[switch:].max():.2f} mJ; "
                   f"final |x| = {1e3 * abs(trajectory.position[-1]):.3f} mm")
    return "\n".join(out)
