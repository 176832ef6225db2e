"""How far a frame moves after the output stage's safe mode takes over (docs/theory.md, "The safe
mode: hold, then settle"), from the state at the fault, before a run.

Two cases, by what the safe mode can see:

- **Released** (no measurement: a frozen or lost stream). The watchdog needs ``detection_s``
  (N_stale T) to find the state stale, the hold runs on the dead reckoning for ``reckoning_time``,
  then the interface's brakes hold the arm. Until then the frame at most keeps its speed v_0
  and its acceleration a_0 (the law follows its prediction of the path, then the hold only
  brakes): ``d <= (v_0 + a_0 t) t`` with ``t = detection + reckoning + T``.
- **Held** (a measured state: the stop button, a fault of the law). The hold is a joint spring
  K_hold about the pose of the fault with damping and the last command as feed-forward; that
  command exceeds g(q) by ``dtau = M ddq + C dq`` (what moved the arm along its path). With
  gravity's own stiffness G = dg/dq, the spring the arm feels is ``K_e = K_hold + sym(G)``
  (positive definite, or the hold cannot hold the pose), the feed-forward moves its rest to
  ``dq_e = K_e^-1 dtau``, and the damping only takes energy out, so
  ``1/2 |K_e^1/2 (dq - dq_e)|^2 <= E_0 + 1/2 dtau^T K_e^-1 dtau`` with E_0 the kinetic energy at
  the fault. Through the frame's Jacobian J:
  ``d <= v_0 t_lag + |J K_e^-1 dtau| + |J K_e^-1/2| sqrt(2 E_0 + dtau^T K_e^-1 dtau)``,
  where t_lag = max_i D_i |dq_i| / r_max is the rate limit's delay in building the damping
  torque (the frame keeps at most v_0 meanwhile). The settle ramps the feed-forward's excess and
  K_hold down together, so the rest ``dq_e`` holds through it: no sag, on an exact model.

Linear in the motion about the fault's pose (J, M, G and dtau taken there). Units: SI.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from agonist.validation import non_negative, vector

#: The step [rad] of the central differences of g(q) and of the Jacobian.
_DIFFERENCE_STEP = 1e-6


@dataclass(frozen=True)
class StopBound:
    """The bound and the facts it came from.

    Attributes:
        bound_m: d [m], the largest distance the frame may move from where it was at the fault.
        released: True for the released case (no measurement), False for the held one.
        speed_m_per_s, acceleration_m_per_s2: v_0, a_0 of the frame at the fault.
        detection_s: how long the fault took to be found (N_stale T for a frozen state, 0 for a stop).
        time_s: released: t, the time until the brakes; held: t_lag.
        kinetic_energy_j: E_0 (held).
        feed_forward_excess_nm: |dtau| (held).
        rest_offset_m: |J K_e^-1 dtau| (held), where the hold rests from the fault's pose.
    """

    bound_m: float
    released: bool
    speed_m_per_s: float
    acceleration_m_per_s2: float
    detection_s: float
    time_s: float
    kinetic_energy_j: float = 0.0
    feed_forward_excess_nm: float = 0.0
    rest_offset_m: float = 0.0

    def as_dict(self) -> dict:
        return {name: (round(value, 9) if isinstance(value, float) else value) for name, value in asdict(self).items()}


def stop_bound(robot: Robot, stage, frame: str, q, dq, ddq, detection_s: float, released: bool) -> StopBound:
    """The bound on ``frame``'s motion after a fault at the state (q [rad], dq [rad/s], ddq
    [rad/s^2]) behind the built output stage ``stage`` (``OutputStage.build``): ``released`` when the
    safe mode will have no measurement (it releases the arm to its brakes), else held. The model
    ``robot`` is the controller's; its state is restored."""
    owner = "stop_bound"
    q = vector(owner, "q", q, robot.nq, "rad")
    dq = vector(owner, "dq", dq, robot.nv, "rad/s")
    ddq = vector(owner, "ddq", ddq, robot.nv, "rad/s^2")
    detection_s = non_negative(owner, "detection_s", detection_s, "s")
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    try:
        robot.update(q, dq)
        jacobian = robot.frame_jacobian(frame)[:3]
        speed = float(np.linalg.norm(jacobian @ dq))
        robot.update(q + _DIFFERENCE_STEP * dq)
        jacobian_rate = (robot.frame_jacobian(frame)[:3] - jacobian) / _DIFFERENCE_STEP
        acceleration = float(np.linalg.norm(jacobian @ ddq + jacobian_rate @ dq))
        if released:
            time = detection_s + stage.reckoning_time + stage.period
            return StopBound((speed + acceleration * time) * time, True, speed, acceleration, detection_s, time)
        robot.update(q, dq)
        mass, gravity = robot.mass_matrix(), robot.gravity()
        excess = mass @ ddq + robot.nonlinear_effects() - gravity
        stiffness = np.diag(stage.hold_stiffness) + _gravity_stiffness(robot, q)
    finally:
        robot.update(q_before, dq_before)
    eigenvalues, eigenvectors = np.linalg.eigh(stiffness)
    if eigenvalues.min() <= 0.0:
        raise ConfigError(f"{owner}: K_hold + dg/dq is not positive definite at this pose (smallest eigenvalue "
                          f"{eigenvalues.min():.3g} N m/rad): the hold cannot hold it; raise hold_stiffness")
    compliance = eigenvectors @ np.diag(1.0 / eigenvalues) @ eigenvectors.T
    root_compliance = eigenvectors @ np.diag(eigenvalues ** -0.5) @ eigenvectors.T
    energy = 0.5 * float(dq @ mass @ dq)
    lag = float(np.max(stage.safe_damping * np.abs(dq)) / stage.max_torque_rate)
    rest = float(np.linalg.norm(jacobian @ compliance @ excess))
    swing = float(np.linalg.norm(jacobian @ root_compliance, 2)) * math.sqrt(2.0 * energy
                                                                             + excess @ compliance @ excess)
    return StopBound(speed * (detection_s + lag) + rest + swing, False, speed, acceleration, detection_s, lag, energy,
                     float(np.linalg.norm(excess)), rest)


def _gravity_stiffness(robot: Robot, q: np.ndarray) -> np.ndarray:
    """sym(dg/dq) [N m/rad] at q by central differences (g the torque that holds the arm)."""
    columns = []
    for i in range(robot.nv):
        step = np.zeros(robot.nv)
        step[i] = _DIFFERENCE_STEP
        robot.update(q + step)
        upper = robot.gravity()
        robot.update(q - step)
        columns.append((upper - robot.gravity()) / (2.0 * _DIFFERENCE_STEP))
    derivative = np.array(columns).T
    return 0.5 * (derivative + derivative.T)
