"""What a Franka loop checks before its first command (``pip install "agonist[franka]"``):

- :func:`collision_thresholds`: libfranka's collision thresholds from the design, a stated margin
  above the largest torque and force the controller's tasks may command (each profile's peak
  force through the task's Jacobian, over the given postures). libfranka's examples set 20-25 N,
  which an FIC that may push with 50 N trips at the first contact;
- :class:`VelocityLimits`: the FR3's position-based joint velocity limits, from the
  ``<position_based_velocity_limits>`` of its URDF, and how close a planned motion comes to them;
- :func:`model_differences`: the robot's own model (``Robot.load_model()``: mass matrix, gravity,
  end-effector Jacobian) against the controller's at the robot's state.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agonist.design.sampled_data import tasks_of
from agonist.errors import ConfigError

#: Collision thresholds are this x the tasks' peak torque and force, by default.
COLLISION_MARGIN = 1.25
#: How far the robot's model may differ from the controller's: mass matrix and gravity, relative
#: to the largest entry of the controller's; the Jacobian, absolute [m/rad, rad/rad].
MODEL_TOLERANCE = {"mass_matrix": 0.05, "gravity": 0.05, "jacobian": 1e-4}
#: A payload the robot reports beyond this [kg] is one the controller's model does not carry.
PAYLOAD_TOLERANCE_KG = 0.05


def peak_loads(controller, postures) -> tuple:
    """The largest joint torque [N m] (per joint) and end-effector force [N, N m] (x, y, z, then
    the rotation axes) the controller's FIC tasks may command together: every axis at its
    profile's peak force sup |F| = max(F_max, K_0 x_0), through |J| at each of ``postures``
    (N x nq [rad]); the translations of every frame task add up on the force's x, y, z, the
    end-effector's rotations (a 6-row task's) on the torque's. The robot's state is restored."""
    robot = controller.robot
    peaks = [(task, np.array([profile.peak_force for profile in task.law.profiles]))
             for task in tasks_of(controller.root) if hasattr(task.law, "profiles")]
    if not peaks:
        raise ConfigError("collision thresholds: the controller has no FIC task to size them from")
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    torque, force = np.zeros(robot.nv), np.zeros(6)
    try:
        for q in np.atleast_2d(postures):
            robot.update(q)
            loads = sum(np.abs(np.asarray(task.jacobian())).T @ peak for task, peak in peaks)
            torque = np.maximum(torque, loads)
    finally:
        robot.update(q_before, dq_before)
    for task, peaks_of_task in peaks:
        if hasattr(task, "frame") and len(peaks_of_task) in (3, 6):
            force[:3] += peaks_of_task[:3].max()
            if len(peaks_of_task) == 6:
                force[3:] = np.maximum(force[3:], peaks_of_task[3:].max())
    return torque, force


def collision_thresholds(controller, postures, margin: float = COLLISION_MARGIN) -> tuple:
    """libfranka's collision thresholds (lower = upper) for ``controller`` over ``postures``:
    ``margin`` x :func:`peak_loads`, each joint's at most its torque limit (the output stage
    saturates there); returns (per joint [N m], per Cartesian axis [N, N m])."""
    if not margin >= 1.0:
        raise ConfigError(f"collision thresholds: margin must be >= 1 (above what the tasks command), got {margin}")
    torque, force = peak_loads(controller, postures)
    limits = controller.robot.torque_limits
    return np.minimum(margin * torque, limits), margin * force


@dataclass(frozen=True)
class VelocityLimits:
    """A Franka's position-based joint velocity limits, per joint [rad/s]: at q the joint may move
    up at ``min(v_max, max(0, sqrt(2 a (q_upper - q)) - v_offset))`` and down at the mirror of it
    (libfranka's curves: the speed from which the joint can still stop at deceleration a before
    its limit)."""

    max_velocity: np.ndarray  # v_max [rad/s]
    velocity_offset: np.ndarray  # v_offset [rad/s]
    deceleration: np.ndarray  # a [rad/s^2]
    lower: np.ndarray  # q_lower [rad]
    upper: np.ndarray  # q_upper [rad]

    @classmethod
    def from_urdf(cls, path, joints) -> VelocityLimits:
        """The limits of ``joints`` (names, in order) from a URDF's ``<limit>`` and
        ``<position_based_velocity_limits>`` elements (franka_description's FR3 files have both);
        a ConfigError names a joint without them."""
        root = ElementTree.parse(Path(path)).getroot()
        found = {joint.get("name"): joint for joint in root.iter("joint")}
        rows = []
        for name in joints:
            joint = found.get(name)
            limit = None if joint is None else joint.find("limit")
            curve = None if joint is None else joint.find("position_based_velocity_limits")
            if limit is None or curve is None:
                raise ConfigError(f"{path}: joint {name!r} has no <limit> and <position_based_velocity_limits> "
                                  f"(a Franka FR3 description has both)")
            rows.append([_number(path, name, element, key) for element, key in
                         ((limit, "velocity"), (curve, "velocity_offset"), (curve, "deceleration_limit"),
                          (limit, "lower"), (limit, "upper"))])
        return cls(*np.array(rows).T)

    def at(self, q) -> tuple:
        """(lowest, highest) joint velocity [rad/s] allowed at each posture of ``q`` (... x 7 [rad])."""
        up = np.sqrt(np.maximum(0.0, 2.0 * self.deceleration * (self.upper - q))) - self.velocity_offset
        down = np.sqrt(np.maximum(0.0, 2.0 * self.deceleration * (q - self.lower))) - self.velocity_offset
        return -np.minimum(self.max_velocity, np.maximum(0.0, down)), np.minimum(self.max_velocity,
                                                                                   np.maximum(0.0, up))

    def usage(self, q, dq) -> np.ndarray:
        """How much of the allowed speed each sample uses, |dq| over the limit in its direction
        (N x 7; above 1 is a violation, inf where the limit is 0 and the joint moves)."""
        low, high = self.at(np.atleast_2d(q))
        dq = np.atleast_2d(dq)
        allowed = np.where(dq >= 0, high, -low)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(dq == 0, 0.0, np.abs(dq) / allowed)


def _number(path, joint: str, element, key: str) -> float:
    """The number in ``element``'s attribute ``key``; a ConfigError naming the joint where it is not one."""
    try:
        return float(element.get(key))
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: joint {joint!r}: <{element.tag}> needs a number {key}=..., got "
                          f"{element.get(key)!r}") from None


def model_differences(model, state, robot, frame: str) -> dict:
    """The robot's model (pylibfranka's ``Model``) against the controller's (``robot``, an agonist
    Robot) at ``state`` (a RobotState): the largest difference of the mass matrix and of the
    gravity relative to the controller's largest entry, and of the end-effector Jacobian (libfranka's
    end-effector frame against ``frame``) [m/rad, rad/rad]. Gravity is None where the robot serves
    none (all zero: franky-sim's model) while the controller's is not. libfranka's arrays are
    column-major. The robot's state is restored."""
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    try:
        robot.update(np.array(state.q), np.zeros(robot.nv))
        mass, gravity = robot.mass_matrix(), robot.gravity()
        jacobian = np.asarray(robot.frame_jacobian(frame))
    finally:
        robot.update(q_before, dq_before)
    served_mass = np.array(model.mass(state)).reshape(7, 7, order="F")
    served_gravity = np.array(model.gravity(state))
    served_jacobian = np.array(model.zero_jacobian(state)).reshape(6, 7, order="F")
    unserved = not served_gravity.any() and np.abs(gravity).max() > 0
    return {
        "mass_matrix": float(np.abs(served_mass - mass).max() / np.abs(mass).max()),
        "gravity": None if unserved else float(np.abs(served_gravity - gravity).max() / max(np.abs(gravity).max(),
                                                                                             1e-9)),
        "jacobian": float(np.abs(served_jacobian - jacobian).max()),
    }


def model_mismatch(differences: dict, tolerance: dict = MODEL_TOLERANCE) -> list:
    """The parts of :func:`model_differences` beyond ``tolerance``, as sentences (empty: the models agree)."""
    return [f"{part} differs by {value:.3g} (tolerance {tolerance[part]:g})" for part, value in differences.items()
            if value is not None and value > tolerance[part]]
