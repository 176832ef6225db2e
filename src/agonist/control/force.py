"""Force feedback: a task whose reference on one axis is adapted by haptic exploration from the
world's force reading (paper 001 Alg. 2), on any FIC axis (a joint, or a Cartesian
translation of a frame). The reading comes with each tick's context, so the node works at any
depth of a tree."""

from __future__ import annotations

from agonist import _core
from agonist._core import FractalImpedance
from agonist.control.compositions import _Composed
from agonist.control.tasks import FrameTask, JointTask
from agonist.errors import ConfigError


class ForceFeedback(_Composed, _core.ForceFeedback):
    """``task`` with the reference of its ``axis`` moved each tick so that the sensed force tends
    to ``desired_force``.

    The force reading is the one the loop passes as ``torque(q, dq, force=...)`` (positive when
    the axis pushes in its + direction); the exploration uses the reading of the previous tick,
    F(t-1), as paper 001 does (F(-1) = 0). The reference moves at (x_d^h(t) - x_d^h(t-1)) / T,
    given to the task as its target velocity so that the FIC's phase test uses the error rate
    (the reference moves).

    Args:
        task: a JointTask or FrameTask whose law is a FractalImpedance.
        desired_force: F_d [N or N m], non-zero.
        contact_offset: x_d [m or rad], where contact is expected along the axis.
        axis: the index of the adapted axis in the task's axes (a translation for a FrameTask).
        sigma: the exploration step scale in (0, 1] (0.01 in paper 001).
        control_period: T [s], to turn reference steps into a target velocity.
    """

    def __init__(self, task, desired_force: float, contact_offset: float = 0.0, axis: int = 0,
                 sigma: float = 0.01, control_period: float = 1e-3):
        if not isinstance(task, (FrameTask, JointTask)) or not isinstance(task.law, FractalImpedance):
            raise ConfigError("ForceFeedback: task must be a JointTask or FrameTask with a FractalImpedance law")
        if not control_period > 0:
            raise ConfigError(f"ForceFeedback: control_period must be > 0 s, got {control_period}")
        task.coordinate(axis)  # checks the axis
        super().__init__(task, desired_force, contact_offset, axis, sigma, control_period)
        self.robot, self.task, self.control_period = task.robot, task, float(control_period)
        self._parts = [task]
