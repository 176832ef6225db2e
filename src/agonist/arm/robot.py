"""The model layer: the controller's belief about the robot.

A :class:`Robot` wraps the C++ model (:class:`agonist._core.RobotModel`, Pinocchio C++) read from
an MJCF or URDF file; the control tree ticks on that very model, so a task's kinematics and the
user's reads agree. Once per control tick, ``update(q, dq)`` computes the kinematics every task
then reads (frame placements and Jacobians); M(q), g(q) and the nonlinear effects are computed
on first request in a tick. Units: SI, angles in rad; Jacobians are geometric, in the
world-aligned frame (Pinocchio's LOCAL_WORLD_ALIGNED), rows [linear; angular]. Everything is
NumPy: no Pinocchio Python object crosses this API.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import NamedTuple, Optional, Union

import numpy as np

from agonist._core import RobotModel
from agonist.errors import ConfigError
from agonist.validation import vector

FrameRef = Union[str, int]


class Placement(NamedTuple):
    """A rigid placement: ``translation`` [m] (3,) and ``rotation`` (3 x 3)."""

    translation: np.ndarray
    rotation: np.ndarray


def _read_mjcf(path: Path, model: RobotModel) -> tuple:
    """What the controller takes from an MJCF file beyond Pinocchio's model, in one read: the |tau|
    limits [N m] per joint (the motor actuators' ctrlrange x gear, else the joint's
    ``actuatorfrcrange``, what the world's added motors then take; inf where neither is given),
    and whether any element gives an armature (rotor inertia). Refuses a joint ``range`` that does
    not read as two finite numbers lower <= upper (Pinocchio's parser reads ``range="abc def"`` as
    arbitrary numbers) and a model whose parsed limits are not ordered."""
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise ConfigError(f"Robot: cannot read the MJCF file '{path}': {error}") from error
    for joint in root.iter("joint"):
        text = joint.get("range")
        if text is None:
            continue
        try:
            low, high = (float(value) for value in text.split())
        except ValueError:
            low = high = math.nan
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise ConfigError(f"Robot: joint '{joint.get('name')}' in '{path}': range = \"{text}\" must be two "
                              f"finite numbers, lower <= upper")
    _check_ordered_limits(path, model)
    limits = dict.fromkeys(model.joint_names, np.inf)

    def smaller(text: str) -> float:
        low, high = (float(v) for v in text.split())
        return min(abs(low), abs(high))

    for element in root.iter("joint"):
        name, force_range = element.get("name", ""), element.get("actuatorfrcrange")
        if name in limits and force_range:
            limits[name] = smaller(force_range)
    for motor in root.iter("motor"):
        joint_name, ctrlrange = motor.get("joint", ""), motor.get("ctrlrange")
        if joint_name in limits and ctrlrange:
            limits[joint_name] = smaller(ctrlrange) * abs(float(motor.get("gear", "1").split()[0]))
    try:
        armature = any(float(element.get("armature", "0")) > 0 for element in root.iter())
    except ValueError as error:
        raise ConfigError(f"Robot: an armature in '{path}' is not a number: {error}") from None
    return np.array([limits[name] for name in model.joint_names]), armature


def _check_ordered_limits(path: Path, model: RobotModel) -> None:
    """Refuses a model (MJCF or URDF) whose parsed joint limits are NaN or have lower > upper,
    naming the first such joint (a URDF ``<limit lower="1" upper="-1">`` parses silently)."""
    lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
    for name, low, high in zip(model.joint_names, lower, upper):
        if math.isnan(low) or math.isnan(high) or low > high:
            raise ConfigError(f"Robot: joint '{name}' in '{path}': its limits lower = {low:g}, upper = {high:g} "
                              f"must be numbers with lower <= upper")


class Robot:
    """A fixed-base arm as the controller models it.

    Args:
        model: the C++ model (see :meth:`load`, :meth:`from_mjcf`, :meth:`from_urdf`).
        torque_limits: |tau| limits per joint [N m]; default the model's effort limits.
        has_armature: whether the model's file gives the joints a rotor inertia (an MJCF
            ``armature``; a URDF has none): M(q) then includes the motors' reflected inertia.
    """

    def __init__(self, model: RobotModel, torque_limits: Optional[np.ndarray] = None, has_armature: bool = False):
        if not isinstance(model, RobotModel):
            raise ConfigError(f"Robot: model must be an agonist RobotModel (see Robot.load), "
                              f"got {type(model).__name__}")
        self.model = model
        self.joint_names = list(model.joint_names)
        self.frame_names = list(model.frame_names)
        self.torque_limits = vector("Robot", "torque_limits",
                                    model.effort_limits if torque_limits is None else torque_limits, model.nv,
                                    "N m", require_finite=False)
        self._frame_ids = {name: i for i, name in reversed(list(enumerate(self.frame_names)))}
        self.has_armature = bool(has_armature)

    @classmethod
    def load(cls, path: Union[str, Path]) -> Robot:
        """Loads an MJCF (``.xml``) or URDF (``.urdf``) file."""
        path = Path(path)
        if path.suffix.lower() == ".urdf":
            return cls.from_urdf(path)
        return cls.from_mjcf(path)

    @classmethod
    def from_mjcf(cls, path: Union[str, Path]) -> Robot:
        """Loads an MJCF file; torque limits come from its motor actuators' ctrlrange."""
        model = RobotModel.load(str(cls._existing(path)))
        torque_limits, armature = _read_mjcf(Path(path), model)
        return cls(model, torque_limits, armature)

    @classmethod
    def from_urdf(cls, path: Union[str, Path]) -> Robot:
        """Loads a URDF file; torque limits come from its joints' effort limits."""
        model = RobotModel.load(str(cls._existing(path)))
        _check_ordered_limits(Path(path), model)
        return cls(model)

    @staticmethod
    def _existing(path: Union[str, Path]) -> Path:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"Robot: model file '{path}' does not exist")
        return path

    @property
    def source(self) -> str:
        """The file the model was read from (and any scaling)."""
        return self.model.source

    def scaled(self, lengths=1.0, masses=1.0) -> Robot:
        """A copy whose model is wrong on purpose (model-error studies): every link's offsets,
        centre of mass and frame placements scaled by ``lengths`` and its mass and rotational
        inertia by ``masses``. Each is a factor, or one factor per joint (the link it moves).
        The inertia is scaled by masses x lengths^2, as for a link stretched uniformly."""
        return Robot(self.model.scaled(lengths, masses), self.torque_limits.copy(), self.has_armature)

    def copy(self) -> Robot:
        """An independent copy (its own state): planning on it never disturbs this one's tick."""
        return Robot(self.model.copy(), self.torque_limits.copy(), self.has_armature)

    # --- description -------------------------------------------------------------------------

    @property
    def nq(self) -> int:
        """Number of configuration coordinates."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of joint velocities (= joints for an arm of revolute joints)."""
        return self.model.nv

    @property
    def lower_limits(self) -> np.ndarray:
        """Joint position lower limits [rad]."""
        return self.model.lower_limits

    @property
    def upper_limits(self) -> np.ndarray:
        """Joint position upper limits [rad]."""
        return self.model.upper_limits

    def frame_id(self, frame: FrameRef) -> int:
        """The index of a frame given by name (or already an index); the error lists the frames."""
        if isinstance(frame, (int, np.integer)):
            if not 0 <= frame < len(self.frame_names):
                raise ConfigError(f"Robot: frame index {frame} out of range [0, {len(self.frame_names)})")
            return int(frame)
        try:
            return self._frame_ids[frame]
        except KeyError:
            raise ConfigError(f"Robot: unknown frame '{frame}' in {self.source}; frames: "
                              f"{', '.join(self.frame_names)}") from None

    def joint_index(self, joint: Union[str, int]) -> int:
        """The index (0 .. nv-1) of a joint given by name or index; the error lists the joints."""
        if isinstance(joint, str):
            if joint not in self.joint_names:
                raise ConfigError(f"Robot: unknown joint '{joint}'; joints: {', '.join(self.joint_names)}")
            return self.joint_names.index(joint)
        if not 0 <= int(joint) < self.nv:
            raise ConfigError(f"Robot: joint index {joint} out of range [0, {self.nv})")
        return int(joint)

    def frame_in_joint(self, frame: FrameRef) -> Placement:
        """A frame's fixed placement in the frame of the joint that moves it."""
        matrix = self.model.frame_in_joint(self.frame_id(frame))
        return Placement(matrix[:3, 3].copy(), matrix[:3, :3].copy())

    # --- one update per tick ------------------------------------------------------------------

    def update(self, q, dq=None) -> None:
        """Sets the configuration q [rad] and velocity dq [rad/s] (default zero) and computes
        the kinematics shared by every task this tick."""
        q = vector("Robot.update", "q", q, self.nq, "rad", require_finite=False)
        dq = np.zeros(self.nv) if dq is None else vector("Robot.update", "dq", dq, self.nv, "rad/s",
                                                         require_finite=False)
        self.model.update(q, dq)  # a ConfigError for non-finite values

    @property
    def q(self) -> np.ndarray:
        """The configuration of the last update [rad]."""
        return self.model.q

    @property
    def dq(self) -> np.ndarray:
        """The joint velocity of the last update [rad/s]."""
        return self.model.dq

    def frame_placement(self, frame: FrameRef) -> Placement:
        """The world placement of a frame at the last update: a copy, which later updates
        leave as it is."""
        frame_id = self.frame_id(frame)
        return Placement(np.array(self.model.frame_position(frame_id)), np.array(self.model.frame_rotation(frame_id)))

    def frame_position(self, frame: FrameRef, offset=None) -> np.ndarray:
        """World position [m] of a frame's origin, or of a point at ``offset`` [m] (in the
        frame's own axes) fixed on it."""
        offset = np.zeros(3) if offset is None else vector("Robot.frame_position", "offset", offset, 3, "m")
        return self.model.frame_position(self.frame_id(frame), offset)

    def frame_rotation(self, frame: FrameRef) -> np.ndarray:
        """World orientation of a frame (3 x 3 rotation matrix)."""
        return self.model.frame_rotation(self.frame_id(frame))

    def frame_jacobian(self, frame: FrameRef, offset=None) -> np.ndarray:
        """Geometric Jacobian (6 x nv) of a frame, or of a point at ``offset`` [m] fixed on it,
        in the world-aligned frame: [v; w] = J dq with v the point's linear velocity."""
        offset = np.zeros(3) if offset is None else vector("Robot.frame_jacobian", "offset", offset, 3, "m")
        return self.model.frame_jacobian(self.frame_id(frame), offset)

    def mass_matrix(self) -> np.ndarray:
        """The joint-space mass matrix M(q) [kg m^2], symmetric, with the model's armature."""
        return self.model.mass_matrix()

    def gravity(self) -> np.ndarray:
        """Gravity torques g(q) [N m]: tau = g(q) holds the arm still."""
        return self.model.gravity()

    def nonlinear_effects(self) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques C(q, dq) dq + g(q) [N m]."""
        return self.model.nonlinear_effects()

    def __repr__(self) -> str:
        return f"Robot('{self.source}', {self.nv} joints)"
