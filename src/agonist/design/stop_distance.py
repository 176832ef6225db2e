"""How far a frame moves after the output stage's safe mode takes over (docs/theory.md, "The safe
mode: hold, then settle"), from the state at the fault, before a run.

Two cases, by what the safe mode can see:

- **Released** (no measurement: a frozen or lost stream). The watchdog needs ``detection_s``
  (N_stale T) to find the state stale, the hold runs on the dead reckoning for ``reckoning_time``,
  then the interface's brakes hold the arm. Until then the frame at most keeps its speed v_0
  and its acceleration a_0 (the law follows its prediction of the path, then the hold only
  brakes): ``d <= (v_0 + a_0 t) t`` with ``t = detection + reckoning + T``.
- **Held** (a measured state: the stop button, a fault of the law). On the hold torque, which
  carries the arm's weight, the hold is a joint spring K_hold about the pose of the fault with
  damping that only takes energy out, so ``1/2 |K_hold^1/2 (q - q_h)|^2 <= E_0``, the kinetic
  energy at the fault. Through the frame's Jacobian J:
  ``d <= v_0 t_lag + |J K_hold^-1/2| sqrt(2 E_0)``, where t_lag = max_i D_i |dq_i| / r_max is
  the rate limit's delay in building the damping torque (the frame keeps at most v_0 meanwhile).
  The settle then only lets the spring go, on the same hold torque: no sag on an exact model.

Linear in the motion about the fault's pose (J and M taken there). Units: SI.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from agonist.validation import non_negative, vector

#: The step [rad] of the Jacobian's difference quotient along dq.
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
    """

    bound_m: float
    released: bool
    speed_m_per_s: float
    acceleration_m_per_s2: float
    detection_s: float
    time_s: float
    kinetic_energy_j: float = 0.0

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
    stiffness = np.asarray(stage.hold_stiffness, float)
    if not released and not np.all(stiffness > 0.0):
        raise ConfigError(f"{owner}: a hold needs hold_stiffness > 0 on every joint to bound the motion, got "
                          f"{np.round(stiffness, 6).tolist()} N m/rad")
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    try:
        robot.update(q + _DIFFERENCE_STEP * dq)
        ahead = robot.frame_jacobian(frame)[:3]
        robot.update(q, dq)
        jacobian, mass = robot.frame_jacobian(frame)[:3], robot.mass_matrix()
    finally:
        robot.update(q_before, dq_before)
    speed = float(np.linalg.norm(jacobian @ dq))
    acceleration = float(np.linalg.norm(jacobian @ ddq + (ahead - jacobian) / _DIFFERENCE_STEP @ dq))
    if released:
        time = detection_s + stage.reckoning_time + stage.period
        return StopBound((speed + acceleration * time) * time, True, speed, acceleration, detection_s, time)
    energy = 0.5 * float(dq @ mass @ dq)
    lag = float(np.max(stage.safe_damping * np.abs(dq)) / stage.max_torque_rate)
    swing = float(np.linalg.norm(jacobian / np.sqrt(stiffness), 2)) * math.sqrt(2.0 * energy)
    return StopBound(speed * (detection_s + lag) + swing, False, speed, acceleration, detection_s, lag, energy)
