"""Where a task goes on an arm no one planned for: a nominal posture found from the arm's own
model, its reach, and paper 000's figure-of-8 and line scaled and centred in front of it.

- The reach is the length of the chain of joint origins from the first joint to the frame, at the
  zero posture (the arm stretched along its links).
- The nominal posture is the best of seeded postures inside the middle of the joint ranges by the
  score of :func:`find_nominal_postures`: the frame in front of the shoulder (+x) and above it
  where paper 000's 8 sits on the LWR 4+, with a well-conditioned Jacobian, away from the limits.
- The paths keep paper 000's shape and take the arm's scale: lengths x reach / the LWR's reach,
  centred on the frame at the nominal posture, orientation held at the nominal's.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Optional

import numpy as np

from agonist.arm.robot import FrameRef, Robot
from agonist.errors import ConfigError
from agonist.planning.trajectories import FigureEight, Line
from agonist.validation import positive

#: Where the nominal posture puts the frame, in front of the shoulder and above it, as shares of the
#: reach: paper 000's figure-of-8 centre is 0.6 m in front of the LWR 4+'s shoulder and 0.19 m above
#: it, 0.69 and 0.22 of its 0.868 m reach (see :func:`paper_reach`); a little closer here, so that
#: the path keeps away from the stretched boundary on arms with shorter wrists.
WORKING_DISTANCE, WORKING_HEIGHT = 0.6, 0.22


@functools.cache
def paper_reach() -> float:
    """The LWR 4+'s reach to its flange [m] (:func:`reach` on the packaged model): paper 000's
    path sizes are for this reach."""
    from agonist.arm import models

    return reach(Robot.from_mjcf(models.path("kuka_lwr4")), "flange")


def _joint_origins(robot: Robot, frame: FrameRef, q: np.ndarray) -> np.ndarray:
    """World positions [m] of the joints that move ``frame`` (root first) and of the frame."""
    robot.update(q)
    jacobian = robot.frame_jacobian(frame)
    moving = [j for j in range(robot.nv) if np.abs(jacobian[:, j]).max() > 1e-12]
    points = [robot.frame_position(robot.joint_names[j]) for j in moving] + [robot.frame_position(frame)]
    return np.array(points)


def reach(robot: Robot, frame: FrameRef) -> float:
    """The arm's reach [m] to ``frame``: the summed distances between successive origins of the
    joints that move it, from the second (the shoulder: the first turns about the base) to the frame,
    at the zero posture."""
    q = np.clip(np.zeros(robot.nq), robot.lower_limits, robot.upper_limits)
    points = _joint_origins(robot.copy(), frame, q)
    return float(np.linalg.norm(np.diff(points[1:], axis=0), axis=1).sum())


@dataclass(frozen=True)
class NominalPosture:
    """A found nominal posture and why it was chosen.

    Attributes:
        q: the posture [rad].
        position: the frame's position there [m].
        rotation: the frame's orientation there (3 x 3).
        reach: the arm's reach [m] (:func:`reach`).
        score: the search's score (higher is better).
        candidates: the number of postures tried.
    """

    q: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    reach: float
    score: float
    candidates: int


def _score(robot: Robot, frame: FrameRef, q: np.ndarray, shoulder: np.ndarray, length: float,
           lower: np.ndarray, upper: np.ndarray) -> float:
    """The mean log singular value of the Jacobian (its linear rows per reach), less penalties for
    the frame away from the working point in front of the shoulder (+x) and above it, and for
    joints within 15 % of their range from a limit."""
    robot.update(q)
    position = robot.frame_position(frame)
    jacobian = robot.frame_jacobian(frame).copy()
    jacobian[:3] /= length
    singular = np.linalg.svd(jacobian, compute_uv=False)
    manipulability = float(np.sum(np.log(np.maximum(singular, 1e-12)))) / len(singular)
    target = shoulder + np.array([WORKING_DISTANCE, 0.0, WORKING_HEIGHT]) * length
    placement = float(np.sum((position - target) ** 2)) / length**2
    margin = np.minimum(q - lower, upper - q) / (upper - lower)
    limits = float(np.sum(np.maximum(0.0, 0.15 - margin) ** 2))
    return manipulability - 20.0 * placement - 50.0 * limits


def find_nominal_postures(robot: Robot, frame: FrameRef, count: int = 5, candidates: int = 4000,
                          seed: int = 0) -> list:
    """The ``count`` best of ``candidates`` seeded postures inside the middle 70 % of each joint's
    range (ranges wider than [-pi, pi] cut to it) by :func:`_score`, best first.

    Args:
        robot: the controller's model (a private copy is used).
        frame: the end-effector frame.
        count: how many to return (>= 1).
        candidates: postures tried (>= count).
        seed: the seed of the postures.
    """
    if not 1 <= int(count) <= int(candidates):
        raise ConfigError(f"find_nominal_postures: need 1 <= count <= candidates, got count = {count}, "
                          f"candidates = {candidates}")
    model = robot.copy()
    lower = np.maximum(model.lower_limits, -np.pi)
    upper = np.minimum(model.upper_limits, np.pi)
    middle, half = (lower + upper) / 2, 0.35 * (upper - lower)
    length = reach(model, frame)
    shoulder = _joint_origins(model, frame, np.clip(np.zeros(model.nq), lower, upper))[1]
    rng = np.random.default_rng(seed)
    postures = middle + rng.uniform(-1.0, 1.0, (int(candidates), model.nq)) * half
    scores = np.array([_score(model, frame, q, shoulder, length, lower, upper) for q in postures])
    found = []
    for index in np.argsort(-scores)[:int(count)]:
        model.update(postures[index])
        found.append(NominalPosture(postures[index], model.frame_position(frame).copy(),
                                    model.frame_rotation(frame).copy(), length, float(scores[index]),
                                    int(candidates)))
    return found


@dataclass(frozen=True)
class Placement:
    """A path placed on an arm: its centre [m], its scale (x paper 000's sizes) and the held
    orientation (3 x 3)."""

    centre: np.ndarray
    scale: float
    rotation: np.ndarray

    def figure_eight(self, speed: float = 1.0, ramp: float = 0.0) -> FigureEight:
        """Paper 000's figure-of-8 (0.2 m by 0.4 m, in the plane x = const) at this placement."""
        defaults = FigureEight()
        return FigureEight(centre=self.centre, amplitude_y=defaults.amplitude_y * self.scale,
                           amplitude_z=defaults.amplitude_z * self.scale, speed=speed, rotation=self.rotation,
                           ramp=ramp)

    def line(self, peak_speed: float = 0.5, ramp: float = 0.0) -> Line:
        """Paper 000's straight line (0.5 m along y) at this placement."""
        return Line(centre=self.centre, stroke=Line().stroke * self.scale, peak_speed=peak_speed,
                    rotation=self.rotation, ramp=ramp)

    def as_dict(self) -> dict:
        return {"centre_m": np.round(self.centre, 4).tolist(), "scale": round(self.scale, 4),
                "rotation": np.round(self.rotation, 6).tolist()}


def place(robot: Robot, frame: FrameRef, nominal: np.ndarray, centre: Optional[np.ndarray] = None,
          scale: Optional[float] = None) -> Placement:
    """The placement of paper 000's paths on an arm: centred on ``frame`` at the ``nominal``
    posture [rad] (or at ``centre`` [m]), scaled by reach / :func:`paper_reach` capped at 1 (or
    by ``scale``), the orientation held at the nominal's."""
    model = robot.copy()
    model.update(nominal)
    centre = model.frame_position(frame).copy() if centre is None else np.asarray(centre, dtype=float)
    if scale is None:
        scale = min(1.0, reach(model, frame) / paper_reach())
    return Placement(centre, positive("place", "scale", scale), model.frame_rotation(frame).copy())
