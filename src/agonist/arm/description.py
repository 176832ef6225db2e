"""A user's arm, from a URDF or an MJCF, made into the one file that the simulated world and the
controller's model both load.

Real descriptions bring quirks that :func:`describe_arm` settles once, so that MuJoCo and
Pinocchio read the same arm:

- the arm is the chain of movable joints from the root to the end-effector frame (and to the
  elbow frame); every other movable joint (fingers, mimic joints) is locked, in both models, at a
  given value (default 0, or its nearest limit);
- fixed links keep their frames: MuJoCo's importer is told not to fuse them (``fusestatic``), so
  the bodies the tasks name exist in the world too;
- ``package://`` URIs resolve against the given package paths, ``ROS_PACKAGE_PATH`` and then the
  installed ``example-robot-data`` (``pip install 'agonist[robots]'``); meshes in a format MuJoCo
  cannot read (e.g. COLLADA visuals) are dropped with a warning (when the description is first
  written; ``notes`` keeps it), and the collision meshes stay;
- every arm joint needs a torque limit [N m] (the URDF's ``effort``, or the user's); a missing
  one is an error that names the joint.

URDFs carry no armature (the motors' reflected inertia): the mass matrix is the links' alone, and
the description's ``notes`` say so. The written URDF sits in a cache folder named by its content,
with absolute mesh paths; MJCF files are used as they are.
"""

from __future__ import annotations

import hashlib
import math
import os
import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path
from typing import Optional, Union

import numpy as np

from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from agonist.validation import positive

#: Mesh formats MuJoCo reads.
MESH_FORMATS = (".stl", ".obj", ".msh")
#: URDF joint types that move (one degree of freedom each).
MOVABLE = ("revolute", "continuous", "prismatic")
NO_ARMATURE = ("the model has no armature (URDFs carry none): M(q) is the links' inertia alone, so a real arm's "
               "motors make it heavier than the design assumes")
#: A continuous (unbounded) joint of the arm becomes a revolute one within +-this [rad]: both models
#: then give q and dq the same size (Pinocchio would give a continuous joint cos and sin in q).
CONTINUOUS_RANGE = 2.0 * math.pi


@dataclass(frozen=True)
class ArmDescription:
    """An arm ready for the world and the controller.

    Attributes:
        source: the user's file.
        path: the file both :class:`agonist.sim.World` and :class:`agonist.Robot` load.
        arm_joints: the joints the controller commands, root to tip.
        locked: the joints held fixed, with the value each is held at [rad or m].
        torque_limits: |tau| limit of each arm joint [N m].
        end_effector: the end-effector frame.
        elbow: the elbow frame, or None (no elbow task, e.g. a 6-DoF arm).
        notes: what the import changed or could not keep (dropped meshes, no armature).
    """

    source: Path
    path: Path
    arm_joints: tuple
    locked: dict
    torque_limits: np.ndarray
    end_effector: str
    elbow: Optional[str]
    notes: tuple

    def as_dict(self) -> dict:
        """The description as a run's summary records it."""
        return {"source": str(self.source), "path": str(self.path), "arm_joints": list(self.arm_joints),
                "locked": dict(self.locked), "torque_limits_nm": self.torque_limits.tolist(),
                "end_effector": self.end_effector, "elbow": self.elbow, "notes": list(self.notes)}


@dataclass
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    element: ElementTree.Element


def _tree(root: ElementTree.Element, path: Path) -> tuple:
    """(joints by child link, the root link) of a URDF."""
    links = [link.get("name", "") for link in root.findall("link")]
    by_child = {}
    for element in root.findall("joint"):
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None:
            raise ConfigError(f"describe_arm: joint '{element.get('name')}' in '{path}' needs <parent> and <child>")
        joint = _Joint(element.get("name", ""), element.get("type", ""), parent.get("link", ""), child.get("link", ""),
                       element)
        if joint.kind not in MOVABLE + ("fixed",):
            raise ConfigError(f"describe_arm: joint '{joint.name}' in '{path}' is of type '{joint.kind}'; a fixed-base "
                              f"arm has {', '.join(MOVABLE)} or fixed joints")
        by_child[joint.child] = joint
    roots = [link for link in links if link not in by_child]
    if len(roots) != 1:
        raise ConfigError(f"describe_arm: '{path}' must have one root link, found {roots}")
    return by_child, roots[0]


def _chain(by_child: dict, link: str) -> list:
    """The joints from the root to ``link``, root first."""
    chain = []
    while link in by_child:
        chain.append(by_child[link])
        link = by_child[link].parent
    return chain[::-1]


#: Words that make a movable joint a gripper's, by its name or its child link's (a revolute jaw, as
#: the Z1's ``jointGripper``, moves no arm): lower case.
GRIPPER_WORDS = ("gripper", "finger", "jaw")


def _is_gripper(joint: _Joint) -> bool:
    """A finger or a jaw: prismatic, or named for one (:data:`GRIPPER_WORDS`)."""
    names = f"{joint.name} {joint.child}".lower()
    return joint.kind == "prismatic" or (joint.kind in MOVABLE and any(word in names for word in GRIPPER_WORDS))


def _revolute_count(by_child: dict, link: str) -> int:
    """Movable joints on the way to ``link``, or -1 when a gripper's is among them."""
    chain = _chain(by_child, link)
    return -1 if any(_is_gripper(joint) for joint in chain) else sum(joint.kind in MOVABLE for joint in chain)


def default_end_effector(by_child: dict, links: Sequence[str]) -> str:
    """The tip of the longest chain of revolute joints: of the links that end the most such joints
    (and no gripper's, :func:`_is_gripper`), the deepest through fixed joints."""
    def depth(link):
        return (_revolute_count(by_child, link), len(_chain(by_child, link)))
    return max(links, key=depth)


def default_elbow(chain: list) -> Optional[str]:
    """The link moved by the middle joint of a redundant chain (joint 4 of 7: the LWR's and the
    Panda's elbow), or None for 6 joints or fewer (no nullspace to hold an elbow in)."""
    movable = [joint for joint in chain if joint.kind in MOVABLE]
    return movable[len(movable) // 2].child if len(movable) > 6 else None


def _package_roots(package_paths: Sequence) -> list:
    """The folders ``package://`` URIs resolve against: the given ones, ``ROS_PACKAGE_PATH``'s, then
    the installed example-robot-data's share folder."""
    roots = [Path(p) for p in package_paths]
    roots += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    try:
        roots.append(Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share"))))
    except PackageNotFoundError:  # not installed: _resolve_uri's error says how to get it
        pass
    return roots


def _resolve_uri(uri: str, base: Path, roots: list) -> Path:
    """A mesh file name: ``package://NAME/rest`` against the package roots, ``file://`` and
    relative paths against the URDF's folder."""
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://"):].partition("/")
        for root in roots:
            for candidate in (root / package / rest, root / rest):
                if candidate.is_file():
                    return candidate.resolve()
        raise ConfigError(f"describe_arm: cannot find '{uri}' in the package paths {[str(r) for r in roots]}; give "
                          f"package_paths=[...] (the folder holding '{package}'), or pip install 'agonist[robots]' "
                          f"for example-robot-data's arms")
    if uri.startswith("file://"):
        uri = uri[len("file://"):]
    path = Path(uri)
    return (path if path.is_absolute() else base / path).resolve()


def _meshes(root: ElementTree.Element, base: Path, roots: list) -> list:
    """Drops the visuals and collisions whose mesh MuJoCo cannot read and resolves the others to
    absolute paths. Returns the notes."""
    dropped: dict = {"visual": [], "collision": []}
    for link in root.findall("link"):
        for kind in ("visual", "collision"):
            for element in link.findall(kind):
                mesh = element.find("geometry/mesh")
                if mesh is None:
                    continue
                uri = mesh.get("filename", "")
                suffix = Path(uri).suffix.lower()
                if suffix in MESH_FORMATS:
                    mesh.set("filename", str(_resolve_uri(uri, base, roots)))
                else:
                    link.remove(element)
                    dropped[kind].append(f"{link.get('name')} ({suffix or 'no extension'})")
    return [f"{kind} meshes MuJoCo cannot read were dropped ({', '.join(entries)})"
            + ("; the collision meshes are drawn instead" if kind == "visual" else "")
            for kind, entries in dropped.items() if entries]


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation about a unit axis."""
    x, y, z = axis
    skew = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


def _rpy_matrix(rpy) -> np.ndarray:
    roll, pitch, yaw = rpy
    return (_rotation(np.array([0.0, 0.0, 1.0]), yaw) @ _rotation(np.array([0.0, 1.0, 0.0]), pitch)
            @ _rotation(np.array([1.0, 0.0, 0.0]), roll))


def _matrix_rpy(matrix: np.ndarray) -> list:
    pitch = math.asin(-max(-1.0, min(1.0, matrix[2, 0])))
    if abs(matrix[2, 0]) < 1 - 1e-12:
        return [math.atan2(matrix[2, 1], matrix[2, 2]), pitch, math.atan2(matrix[1, 0], matrix[0, 0])]
    return [0.0, pitch, math.atan2(-matrix[0, 1], matrix[1, 1])]


def _numbers(text: Optional[str], count: int, default: float = 0.0) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.full(count, default)


def _lock(joint: _Joint, value: float) -> None:
    """Makes a movable joint fixed at ``value``, moving its origin to that position."""
    element = joint.element
    origin = element.find("origin")
    if origin is None:
        origin = ElementTree.SubElement(element, "origin")
    xyz, rpy = _numbers(origin.get("xyz"), 3), _numbers(origin.get("rpy"), 3)
    axis_element = element.find("axis")
    axis = _numbers(None if axis_element is None else axis_element.get("xyz"), 3)
    if not axis.any():
        axis = np.array([1.0, 0.0, 0.0])  # the URDF default
    axis = axis / np.linalg.norm(axis)
    rotation = _rpy_matrix(rpy)
    if joint.kind == "prismatic":
        xyz = xyz + rotation @ axis * value
    else:
        rotation = rotation @ _rotation(axis, value)
    origin.set("xyz", " ".join(f"{v:.17g}" for v in xyz))
    origin.set("rpy", " ".join(f"{v:.17g}" for v in _matrix_rpy(rotation)))
    element.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "calibration", "safety_controller"):
        for child in element.findall(tag):
            element.remove(child)


def _limits(joint: _Joint) -> tuple:
    limit = joint.element.find("limit")
    if limit is None or joint.kind == "continuous":
        return -math.inf, math.inf
    return float(limit.get("lower", "0")), float(limit.get("upper", "0"))


def _lock_value(joint: _Joint, lock: Mapping) -> float:
    value = float(lock.get(joint.name, 0.0))
    lower, upper = _limits(joint)
    return min(max(value, lower), upper)


def _torque_limit(joint: _Joint, given: Mapping, path: Path) -> float:
    """The joint's |tau| limit [N m]: the user's, else the URDF's effort (written back)."""
    limit = joint.element.find("limit")
    if limit is None:
        limit = ElementTree.SubElement(joint.element, "limit")
        if joint.kind != "continuous":
            raise ConfigError(f"describe_arm: joint '{joint.name}' in '{path}' has no <limit> (a revolute URDF joint "
                              f"needs lower, upper and effort)")
    if joint.name in given:
        value = positive("describe_arm", f"torque_limits['{joint.name}']", given[joint.name], "N m")
        limit.set("effort", f"{value:.17g}")
        return value
    value = float(limit.get("effort", "0"))
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"describe_arm: joint '{joint.name}' in '{path}' has no torque limit (effort = "
                          f"{limit.get('effort')}); give torque_limits={{'{joint.name}': N_m, ...}}")
    return value


def _compiler(root: ElementTree.Element) -> None:
    """Tells MuJoCo's URDF importer to keep fixed links as bodies and the mesh paths as written."""
    mujoco = root.find("mujoco")
    if mujoco is None:
        mujoco = ElementTree.SubElement(root, "mujoco")
    compiler = mujoco.find("compiler")
    if compiler is None:
        compiler = ElementTree.SubElement(mujoco, "compiler")
    compiler.set("fusestatic", "false")
    compiler.set("strippath", "false")
    compiler.set("discardvisual", "false")


def _cache_dir() -> Path:
    return Path(os.environ.get("AGONIST_CACHE", Path.home() / ".cache" / "agonist")) / "arms"


def _named_limits(torque_limits, names: list) -> dict:
    if torque_limits is None:
        return {}
    if isinstance(torque_limits, Mapping):
        return dict(torque_limits)
    values = np.atleast_1d(np.asarray(torque_limits, dtype=float))
    if values.size == 1:
        return dict.fromkeys(names, float(values[0]))
    if values.size != len(names):
        raise ConfigError(f"describe_arm: torque_limits must have one value per arm joint ({len(names)}: "
                          f"{', '.join(names)}), got {values.size}")
    return dict(zip(names, values.tolist()))


class UnknownFrame(ConfigError):
    """A frame asked of describe_arm that the arm's file does not have; ``parameter`` is the
    argument that named it ("end_effector" or "elbow"), for a caller that names its own field."""

    def __init__(self, parameter: str, message: str):
        super().__init__(message)
        self.parameter = parameter


def describe_arm(source: Union[str, Path], end_effector: Optional[str] = None, elbow: Optional[str] = "auto", *,
                 torque_limits=None, package_paths: Sequence = (), lock: Optional[Mapping] = None,
                 cache_dir: Optional[Union[str, Path]] = None) -> ArmDescription:
    """Reads an arm's URDF or MJCF and returns the description both models load.

    Args:
        source: a ``.urdf`` or MJCF (``.xml``) file.
        end_effector: the end-effector frame (a link name); default the tip of the longest chain
            of revolute joints (:func:`default_end_effector`).
        elbow: the elbow frame; ``"auto"`` (default) the link of the chain's middle joint on an
            arm of 7 or more joints, None on fewer; None for no elbow task.
        torque_limits: |tau| limits [N m] of a URDF's arm joints: one value, one per arm joint (root
            to tip), or a mapping joint name -> value; default the URDF's ``effort``. An MJCF states
            its limits itself (motors' ctrlrange or joints' actuatorfrcrange).
        package_paths: folders to resolve ``package://NAME/...`` against (each holds NAME), searched
            before ``ROS_PACKAGE_PATH`` and the installed example-robot-data.
        lock: values [rad or m] to lock non-arm joints at (default 0, clipped to their limits).
        cache_dir: where the written URDF goes (default ``$AGONIST_CACHE/arms``, ``~/.cache/agonist``).

    Raises:
        ConfigError: an unknown frame, a missing torque limit (naming the joint), an unresolvable
            mesh URI, a joint type a fixed-base arm does not have.
    """
    source = Path(source)
    if not source.is_file():
        raise ConfigError(f"describe_arm: model file '{source}' does not exist")
    if source.suffix.lower() != ".urdf":
        return _describe_mjcf(source, end_effector, elbow, torque_limits)
    try:
        tree = ElementTree.parse(source)
    except ElementTree.ParseError as error:
        raise ConfigError(f"describe_arm: cannot read the URDF '{source}': {error}") from error
    root = tree.getroot()
    by_child, _ = _tree(root, source)
    links = [link.get("name", "") for link in root.findall("link")]
    for name, frame in (("end_effector", end_effector), ("elbow", elbow)):
        if frame not in (None, "auto") and frame not in links:
            raise UnknownFrame(name, f"describe_arm: {name} = '{frame}' is not a link of '{source}'; links: "
                                     f"{', '.join(links)}")
    end_effector = end_effector or default_end_effector(by_child, links)
    chain = _chain(by_child, end_effector)
    elbow = default_elbow(chain) if elbow == "auto" else elbow
    arm = [joint for joint in chain if joint.kind in MOVABLE]
    if elbow is not None:
        arm += [joint for joint in _chain(by_child, elbow) if joint.kind in MOVABLE and joint not in arm]
    if not arm:
        raise ConfigError(f"describe_arm: no movable joint between the root of '{source}' and '{end_effector}'")
    arm_names = {joint.name for joint in arm}
    ordered = [joint for joint in by_child.values() if joint.name in arm_names]  # the file's order, as both parsers
    locked = {}
    for joint in by_child.values():
        if joint.kind in MOVABLE and joint.name not in arm_names:
            locked[joint.name] = _lock_value(joint, lock or {})
            _lock(joint, locked[joint.name])
    given = _named_limits(torque_limits, [joint.name for joint in ordered])
    unknown = sorted(set(given) - arm_names)
    if unknown:
        raise ConfigError(f"describe_arm: torque_limits name joints that are not the arm's: {unknown}; arm joints: "
                          f"{', '.join(j.name for j in ordered)}")
    limits = np.array([_torque_limit(joint, given, source) for joint in ordered])
    unbounded = [joint for joint in ordered if joint.kind == "continuous"]
    for joint in unbounded:
        joint.element.set("type", "revolute")
        limit = joint.element.find("limit")
        limit.set("lower", f"{-CONTINUOUS_RANGE:.17g}")
        limit.set("upper", f"{CONTINUOUS_RANGE:.17g}")
    notes = _meshes(root, source.parent, _package_roots(package_paths))
    if unbounded:
        notes.append(f"continuous joints made revolute within +-{CONTINUOUS_RANGE:.4g} rad (q and dq of one size in "
                     f"both models): {', '.join(joint.name for joint in unbounded)}")
    notes.append(NO_ARMATURE)
    _compiler(root)
    text = ElementTree.tostring(root, encoding="unicode")
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(cache_dir) if cache_dir is not None else _cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{source.stem}-{digest}.urdf"
    if not path.is_file():  # a new description: say once what the import changed (the notes keep it)
        for note in notes[:-1]:
            warnings.warn(f"describe_arm: {note}", stacklevel=2)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(text)
        temporary.replace(path)
    return ArmDescription(source, path, tuple(j.name for j in ordered), locked, limits, end_effector, elbow,
                          tuple(notes))


def _describe_mjcf(source: Path, end_effector: Optional[str], elbow: Optional[str], torque_limits) -> ArmDescription:
    """An MJCF arm, used as it is: its every hinge and slide joint is the arm's, and its motors'
    ctrlrange or its joints' actuatorfrcrange bound the torques (an MJCF states its limits in the
    file, where both models read them)."""
    if torque_limits is not None:
        raise ConfigError(f"describe_arm: torque_limits is for a URDF; '{source}' is an MJCF: give each joint a motor "
                          f"with a ctrlrange or an actuatorfrcrange in the file")
    robot = Robot.from_mjcf(source)
    for name, value in zip(robot.joint_names, robot.torque_limits):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"describe_arm: joint '{name}' in '{source}' has no torque limit: give it a motor with a "
                              f"ctrlrange or an actuatorfrcrange [N m]")
    frames = set(robot.frame_names)
    end_effector = end_effector or ("flange" if "flange" in frames else robot.frame_names[-1])
    elbow = ("elbow" if "elbow" in frames and robot.nv > 6 else None) if elbow == "auto" else elbow
    for name, frame in (("end_effector", end_effector), ("elbow", elbow)):
        if frame is not None and frame not in frames:
            raise UnknownFrame(name, f"describe_arm: {name} = '{frame}' is not a frame of '{source}'; frames: "
                                     f"{', '.join(robot.frame_names)}")
    return ArmDescription(source, source, tuple(robot.joint_names), {}, robot.torque_limits.copy(), end_effector,
                          elbow, ())
