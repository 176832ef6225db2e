"""The joint-limit barrier: a passive joint task that acts only near the joints' position limits.

Within a margin delta of a limit, at a distance d < delta, it is a spring with the potential
V = k (delta - d)^2 / 2 pushing away from the limit, with a damper that grows from zero at the
margin to b at the limit; elsewhere its torque is zero. It stores energy like any task (the sum
of V) and any composition takes it. See docs/theory.md, "The joint-limit barrier".
"""

from __future__ import annotations

import numpy as np

from agonist import _core
from agonist.arm.robot import Robot
from agonist.control.tasks import _TaskProtocol
from agonist.errors import ConfigError
from agonist.validation import number, positive, vector


class JointLimitBarrier(_TaskProtocol, _core.JointLimitBarrier):
    """A barrier on every joint of ``robot`` that has finite position limits; its telemetry:
    distance (to the nearer limit [rad]), active (inside the margin) and energy [J].

    Args:
        robot: the controller's model (its position limits and torque limits).
        margin: delta [rad], the distance from a limit at which the barrier starts acting.
        stiffness: k per joint [N m/rad] (a scalar applies to all); default 0.2 tau_max / delta,
            so that at the limit the barrier gives 20 % of the joint's torque limit.
        damping: b per joint at the limit [N m s/rad]; default 0.05 s x k.
        name: the task's name in traces.
    """

    def __init__(self, robot: Robot, margin: float = 0.1, stiffness=None, damping=None, name: str = "joint_limits"):
        owner = "JointLimitBarrier"
        margin = positive(owner, "margin", margin, "rad")
        if stiffness is None:
            limits = robot.torque_limits
            if not np.all(np.isfinite(limits)):
                raise ConfigError(f"{owner}: the robot's torque limits are not all finite ({limits.tolist()}): "
                                  f"pass stiffness=...")
            stiffness = _core.JointLimitBarrier.default_stiffness(limits, float(margin))
        stiffness = self._per_joint(stiffness, robot.nv, "stiffness")
        damping = None if damping is None else self._per_joint(damping, robot.nv, "damping")
        super().__init__(robot.model, float(margin), stiffness, damping, name)
        self.robot = robot

    @staticmethod
    def _per_joint(values, nv: int, field: str) -> np.ndarray:
        if np.ndim(values) == 0:
            return np.full(nv, number("JointLimitBarrier", field, values))
        return vector("JointLimitBarrier", field, values, nv, require_finite=False)

    def __repr__(self) -> str:
        return f"JointLimitBarrier(margin={self.margin:g}, name='{self.name}')"
