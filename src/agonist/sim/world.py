"""The simulated world: an arm's MJCF or URDF model in MuJoCo (the truth), with unsensed
obstacles and environment forces (springs, the crank constraint) added by configuration.

The controller never reads this module's state: the loop (``agonist.sim.loop``) hands it sensor
readings only. Torques are applied through the model's motor actuators (added on every joint of a
model that has none), whose ``ctrlrange`` clamps them to the arm's limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from agonist import _sim
from agonist.errors import ConfigError
from agonist.validation import finite, non_negative, positive, vector

SHAPES = {"box": (mujoco.mjtGeom.mjGEOM_BOX, 3), "capsule": (mujoco.mjtGeom.mjGEOM_CAPSULE, 2),
          "sphere": (mujoco.mjtGeom.mjGEOM_SPHERE, 1)}


@dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle that the controller does not know about.

    Args:
        shape: ``"box"`` (size = three half-sizes [m]), ``"capsule"`` (radius, half-length [m];
            its axis is the local z axis) or ``"sphere"`` (radius [m]).
        size: as above, every entry > 0.
        position: centre in the world frame [m].
        quaternion: orientation (w, x, y, z), normalised by MuJoCo.
        name: the geom's name (unique in the world).
        friction: sliding friction coefficient [-] (MuJoCo's default is 1).
        collides: False makes it a marker the arm passes through (contype = conaffinity = 0, drawn
            translucent): a keep-out zone shown in a video, whose distance to the links
            ``mujoco.mj_geomDistance`` still measures.
    """

    shape: str
    size: Sequence[float]
    position: Sequence[float]
    quaternion: Sequence[float] = (1.0, 0.0, 0.0, 0.0)
    name: str = "obstacle"
    friction: float = 1.0
    collides: bool = True

    def __post_init__(self):
        owner = f"Obstacle '{self.name}'"
        if self.shape not in SHAPES:
            raise ConfigError(f"{owner}: shape must be one of {sorted(SHAPES)}, got '{self.shape}'")
        size = vector(owner, f"size of a {self.shape}", self.size, SHAPES[self.shape][1], "m", require_finite=False)
        if not (np.isfinite(size).all() and (size > 0).all()):
            raise ConfigError(f"{owner}: size entries must be finite and > 0, got {size.tolist()}")
        vector(owner, "position", self.position, 3, "m")
        if not vector(owner, "quaternion", self.quaternion, 4).any():
            raise ConfigError(f"{owner}: quaternion must not be all zero, got {list(self.quaternion)}")
        non_negative(owner, "friction", self.friction)


class Environment:
    """A force the world applies at every physics step (a spring, a constraint), and what the
    world's force sensor reads from it. Subclasses implement ``bind`` and ``apply`` in Python
    (such a world runs in the Python loop), or set ``compiled`` in ``bind`` to the C++
    environment that computes both (agonist._sim; both loops then call the same code, and the
    compiled loop can run the world)."""

    #: Whether ``reading`` gives the world's force sensor value.
    has_reading = False
    #: The C++ environment behind ``apply`` and ``reading``, once bound, or None.
    compiled: Optional[_sim.Environment] = None

    def bind(self, model: mujoco.MjModel) -> None:
        """Resolves names against the compiled model (raise ConfigError for unknown ones)."""

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Adds this environment's generalised force to ``data.qfrc_applied``."""
        if self.compiled is None:
            raise NotImplementedError(f"{type(self).__name__}.apply")
        self.compiled.apply(model._address, data._address)

    def reading(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """The force sensor value (only when ``has_reading``)."""
        if self.compiled is None:
            raise NotImplementedError(f"{type(self).__name__}.reading")
        return self.compiled.reading(model._address, data._address)


@dataclass
class JointSpringDamper(Environment):
    """A spring-damper on one hinge joint, tau = -(K (theta - theta_c) + D dtheta) (paper 001's
    environment). ``unilateral=True`` makes it a contact in front of the joint: it acts only
    while theta > theta_c and only pushes (tau <= 0), with no transition region, so the inertia
    rebounds without extra damping. The world's force sensor reads the torque the joint applies
    to the spring-damper, K (theta - theta_c) + D dtheta (0 out of contact) [N m].

    Args:
        joint: the joint's name.
        stiffness: K_env [N m/rad] >= 0.  damping: D_env [N m s/rad] >= 0.
        contact_angle: theta_c [rad], the spring's free end.  unilateral: see above.
    """

    joint: str
    stiffness: float
    damping: float
    contact_angle: float = 0.0
    unilateral: bool = False
    has_reading = True

    def __post_init__(self):
        owner = f"JointSpringDamper '{self.joint}'"
        self.stiffness = non_negative(owner, "stiffness (K_env)", self.stiffness, "N m/rad")
        self.damping = non_negative(owner, "damping (D_env)", self.damping, "N m s/rad")
        self.contact_angle = finite(owner, "contact_angle (theta_c)", self.contact_angle, "rad")

    def bind(self, model):
        joint_id = named_id(model, mujoco.mjtObj.mjOBJ_JOINT, self.joint, "joint")
        self.compiled = _sim.JointSpringDamper(model._address, int(model.jnt_dofadr[joint_id]),
                                               int(model.jnt_qposadr[joint_id]), self.stiffness, self.damping,
                                               self.contact_angle, self.unilateral)


@dataclass
class RadialSpringDamper(Environment):
    """The crank constraint of paper 002: a spring-damper that pulls a point of a body
    radially towards a circle of radius R about a vertical axis through ``center``, free along
    z. The force on the point is -(K (r - R) + D dr/dt) r_hat in the horizontal plane; the
    world's force sensor reads f_n = K (r - R) + D dr/dt [N], the radial force the robot exerts
    on the handle, outward positive.

    Args:
        body: the body carrying the handle point.  offset: the point in the body frame [m].
        center: the crank origin [m].  radius: R [m] > 0.
        stiffness: K [N/m] >= 0 (2500 in paper 002).  damping: D [N s/m] >= 0 (40).
    """

    body: str
    center: ArrayLike
    radius: float
    stiffness: float
    damping: float
    offset: ArrayLike = (0.0, 0.0, 0.0)
    has_reading = True

    def __post_init__(self):
        owner = f"RadialSpringDamper '{self.body}'"
        self.radius = positive(owner, "radius (R)", self.radius, "m")
        self.stiffness = non_negative(owner, "stiffness (K)", self.stiffness, "N/m")
        self.damping = non_negative(owner, "damping (D)", self.damping, "N s/m")
        self.center = np.array(vector(owner, "center", self.center, 3, "m"))
        self.offset = np.array(vector(owner, "offset", self.offset, 3, "m"))

    def bind(self, model):
        body = named_id(model, mujoco.mjtObj.mjOBJ_BODY, self.body, "body")
        self.compiled = _sim.RadialSpringDamper(model._address, body, np.asarray(self.offset, dtype=float),
                                                np.asarray(self.center, dtype=float), self.radius, self.stiffness,
                                                self.damping)


def _compensate_gravity(spec: mujoco.MjSpec) -> None:
    """Every body's weight compensated through the actuators of its joints (MuJoCo's gravcomp
    routed with actgravcomp), and each actuated joint's total actuator torque limited to its
    motor's range, so that command + g(q) saturates like a real arm's torque."""
    limits = {}
    for actuator in spec.actuators:
        low, high = (float(v) * abs(float(actuator.gear[0])) for v in actuator.ctrlrange)
        if actuator.ctrllimited != mujoco.mjtLimited.mjLIMITED_FALSE and high > low:
            limits[actuator.target] = (low, high)
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    for joint in spec.joints:
        joint.actgravcomp = True
        if joint.name in limits:
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
            joint.actfrcrange = list(limits[joint.name])


def _add_motors(spec: mujoco.MjSpec, path: Path, torque_limits) -> None:
    """A torque motor on every hinge and slide joint of a model that has no actuators (a URDF, or
    an MJCF written without them), its ctrlrange +-|tau|_max [N m]: the given limit (one per
    joint, in the model's order), else the joint's actuator force range (MuJoCo reads a URDF's
    ``effort`` into it). A joint with neither is an error that names it."""
    joints = [joint for joint in spec.joints
              if joint.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)]
    given = None
    if torque_limits is not None:
        given = vector("World", "torque_limits", torque_limits, len(joints), "N m", require_finite=False)
    for index, joint in enumerate(joints):
        limit = given[index] if given is not None else min(abs(float(v)) for v in joint.actfrcrange)
        if not (np.isfinite(limit) and limit > 0):
            raise ConfigError(f"World: joint '{joint.name}' of '{path}' has no torque limit (no actuator and no "
                              f"effort / actuatorfrcrange); give torque_limits=[...] [N m], one per joint")
        motor = spec.add_actuator(name=f"{joint.name}_motor", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        motor.ctrlrange = [-limit, limit]


def _no_self_collision(spec: mujoco.MjSpec) -> None:
    """The imported arm's geoms collide with the world's obstacles but not with each other (an
    arm description's collision meshes often overlap at the joints): contype 2, conaffinity 1
    against the obstacles' 1 and 1."""
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = 2, 1


def named_id(model: mujoco.MjModel, kind, name: str, what: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        count, plural = {"body": (model.nbody, "bodies"), "joint": (model.njnt, "joints"),
                         "site": (model.nsite, "sites"), "geom": (model.ngeom, "geoms")}[what]
        names = [mujoco.mj_id2name(model, kind, i) for i in range(count)]
        raise ConfigError(f"unknown {what} '{name}'; {plural}: {', '.join(n for n in names if n)}")
    return index


class World:
    """A MuJoCo world built from an MJCF file, unsensed obstacles and environment forces.

    Args:
        model_path: an MJCF file (e.g. ``agonist.arm.models.path("kuka_lwr4")``).
        obstacles: fixed geoms added to the world body; they collide with the arm.
        environments: forces applied at every physics step (see Environment).
        timestep: the physics step [s]; default the file's (0.25 ms for the project's arms).
        robot_gravity_compensation: the arm's own torque interface adds its exact gravity torque
            g(q) to the command at every physics step (libfranka, KUKA FRI), through the
            actuators, so that the total joint torque saturates at their limits; the command a
            controller sends is then the torque beyond gravity. Model error never touches it: it
            is the simulated arm's own g.
        friction: joint friction (viscous [N m s/rad], Coulomb [N m]) added to every joint.
        torque_limits: for a model with no actuators (a URDF): |tau| limits [N m] of the torque
            motors the world adds on every joint; default each joint's effort limit.

    A URDF (best prepared by :func:`agonist.describe_arm`, which locks the fingers and keeps the
    fixed links) gets a torque motor per joint and no self-collision.
    """

    def __init__(self, model_path: Union[str, Path], obstacles: Sequence[Obstacle] = (),
                 environments: Sequence[Environment] = (), timestep: Optional[float] = None,
                 robot_gravity_compensation: bool = False, friction: Sequence[float] = (0.0, 0.0),
                 torque_limits: Optional[ArrayLike] = None):
        path = Path(model_path)
        if not path.is_file():
            raise ConfigError(f"World: model file '{path}' does not exist")
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as error:
            raise ConfigError(f"World: cannot read '{path}': {error}") from error
        if not spec.actuators:
            _add_motors(spec, path, torque_limits)
        elif torque_limits is not None:
            raise ConfigError(f"World: torque_limits is for a model without actuators; '{path}' has "
                              f"{len(spec.actuators)}, whose ctrlrange are the limits")
        if path.suffix.lower() == ".urdf":
            _no_self_collision(spec)
        names = [obstacle.name for obstacle in obstacles]
        if len(set(names)) != len(names):
            raise ConfigError(f"World: obstacle names must be unique, got {names}")
        for obstacle in obstacles:
            geom_type, _ = SHAPES[obstacle.shape]
            size = np.zeros(3)
            size[:len(obstacle.size)] = obstacle.size
            spec.worldbody.add_geom(name=obstacle.name, type=geom_type, size=size, pos=list(obstacle.position),
                                    quat=list(obstacle.quaternion), friction=[obstacle.friction, 0.005, 0.0001],
                                    rgba=[0.8, 0.3, 0.2, 0.6] if obstacle.collides else [0.9, 0.6, 0.1, 0.25],
                                    contype=int(obstacle.collides), conaffinity=int(obstacle.collides))
        if robot_gravity_compensation:
            _compensate_gravity(spec)
        joint_friction = np.array(vector("World", "friction (viscous, Coulomb)", friction, 2))
        if np.any(joint_friction < 0):
            raise ConfigError(f"World: friction must be (viscous >= 0, Coulomb >= 0), got {joint_friction.tolist()}")
        for joint in spec.joints:
            # MuJoCo 4 gives a joint's damping as polynomial coefficients: viscous friction is the first.
            damping = np.array(joint.damping, dtype=float, ndmin=1)
            damping[0] += joint_friction[0]
            joint.damping = damping if np.ndim(joint.damping) else float(damping[0])
            joint.frictionloss = joint.frictionloss + joint_friction[1]
        try:
            self.model = spec.compile()
        except ValueError as error:
            raise ConfigError(f"World: cannot compile '{path}': {error}") from error
        if timestep is not None:
            self.model.opt.timestep = positive("World", "timestep", timestep, "s")
        self.data = mujoco.MjData(self.model)
        self.path = str(path)
        self.obstacles = tuple(obstacles)
        self.environments = tuple(environments)
        self.robot_gravity_compensation = bool(robot_gravity_compensation)
        self.friction = tuple(joint_friction.tolist())
        for environment in self.environments:
            environment.bind(self.model)
        self._obstacle_geoms = {mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names}
        self._contact_force = np.zeros(6)
        self.joint_names = [self.model.joint(i).name for i in range(self.model.njnt)]
        mujoco.mj_forward(self.model, self.data)

    @property
    def timestep(self) -> float:
        """The physics step [s]."""
        return float(self.model.opt.timestep)

    @property
    def torque_limits(self) -> np.ndarray:
        """|tau| limits of the actuators [N m] (their ctrlrange; inf where unlimited)."""
        limits = np.abs(self.model.actuator_ctrlrange).min(axis=1)
        return np.where(self.model.actuator_ctrllimited.astype(bool), limits, np.inf)

    @property
    def has_force_sensor(self) -> bool:
        return any(environment.has_reading for environment in self.environments)

    def body_id(self, name: str) -> int:
        """A body's index; the error lists the bodies there are."""
        return named_id(self.model, mujoco.mjtObj.mjOBJ_BODY, name, "body")

    def reset(self, q, dq=None) -> None:
        """Puts the robot at q [rad] with velocity dq [rad/s] (default 0), time 0."""
        q = vector("World.reset", "q", q, self.model.nq, "rad")
        dq = None if dq is None else vector("World.reset", "dq", dq, self.model.nv, "rad/s")
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        if dq is not None:
            self.data.qvel[:] = dq
        mujoco.mj_forward(self.model, self.data)

    def force_reading(self) -> Optional[float]:
        """The world's force sensor value (the first environment that has one), or None."""
        for environment in self.environments:
            if environment.has_reading:
                return float(environment.reading(self.model, self.data))
        return None

    def apply_environments(self) -> None:
        """Adds every environment's force to qfrc_applied (call before each physics step)."""
        for environment in self.environments:
            environment.apply(self.model, self.data)

    @property
    def obstacle_geoms(self) -> list[int]:
        """The ids of the obstacles' geoms (their contacts are the obstacle's)."""
        return sorted(self._obstacle_geoms)

    def obstacle_contact(self) -> tuple[float, np.ndarray]:
        """Total normal force [N] of the contacts that involve an obstacle, and their
        force-weighted mean point [m] (NaN when there is none)."""
        if not self._obstacle_geoms:
            return 0.0, np.full(3, np.nan)
        total, weighted = 0.0, np.zeros(3)
        for i in range(self.data.ncon):
            contact = self.data.contact[i]
            if contact.geom1 in self._obstacle_geoms or contact.geom2 in self._obstacle_geoms:
                mujoco.mj_contactForce(self.model, self.data, i, self._contact_force)
                normal = abs(self._contact_force[0])
                total += normal
                weighted += normal * contact.pos
        return total, (weighted / total if total > 0 else np.full(3, np.nan))

    def frame_poses(self, name: str, q: np.ndarray, offset=None) -> tuple[np.ndarray, np.ndarray]:
        """The true world positions [m] (N x 3) and rotations (N x 3 x 3) of a site or body
        called ``name`` (a site first), or of a point at ``offset`` [m] in its frame, for each
        configuration in ``q`` (N x nq [rad]): the truth that tracking metrics read."""
        site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        body = -1 if site >= 0 else mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if site < 0 and body < 0:
            sites = [self.model.site(i).name for i in range(self.model.nsite)]
            bodies = [self.model.body(i).name for i in range(self.model.nbody)]
            raise ConfigError(f"World: no site or body '{name}'; sites: {', '.join(n for n in sites if n)}; "
                              f"bodies: {', '.join(bodies)}")
        q = np.atleast_2d(np.asarray(q, dtype=float))
        scratch = mujoco.MjData(self.model)
        positions, rotations = np.zeros((len(q), 3)), np.zeros((len(q), 3, 3))
        lever = np.zeros(3) if offset is None else vector("World.frame_poses", "offset", offset, 3, "m")
        for k, configuration in enumerate(q):
            scratch.qpos[:] = configuration
            mujoco.mj_kinematics(self.model, scratch)
            if site >= 0:
                rotation, origin = scratch.site_xmat[site].reshape(3, 3), scratch.site_xpos[site]
            else:
                rotation, origin = scratch.xmat[body].reshape(3, 3), scratch.xpos[body]
            rotations[k] = rotation
            positions[k] = origin + rotation @ lever
        return positions, rotations

    def arm_collision_geoms(self) -> list[int]:
        """The ids of the arm's collision geoms: on a body other than the world, with contype or
        conaffinity set (neither a plane nor a height field)."""
        return [g for g in range(self.model.ngeom) if self.model.geom_bodyid[g] > 0 and collision_geom(self.model, g)]

    def geom_distances(self, name: str, q: np.ndarray, farthest: float = 10.0) -> np.ndarray:
        """The true signed distance [m] from each of :meth:`arm_collision_geoms` to the geom
        ``name`` (negative: they overlap by that much; capped at ``farthest`` [m]) for each
        configuration in ``q`` (N x nq [rad]): N x geoms, MuJoCo's own ``mj_geomDistance`` on the
        collision geometry, whether ``name`` collides or not (a marker, ``Obstacle(collides=False)``)."""
        other = named_id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name, "geom")
        geoms = self.arm_collision_geoms()
        q = np.atleast_2d(np.asarray(q, dtype=float))
        scratch = mujoco.MjData(self.model)
        distances = np.zeros((len(q), len(geoms)))
        for k, configuration in enumerate(q):
            scratch.qpos[:] = configuration
            mujoco.mj_kinematics(self.model, scratch)
            for i, geom in enumerate(geoms):
                distances[k, i] = mujoco.mj_geomDistance(self.model, scratch, geom, other, farthest, None)
        return distances


def collision_geom(model: mujoco.MjModel, geom: int) -> bool:
    """Whether ``geom`` takes part in collisions (contype or conaffinity set; neither a plane nor a
    height field, which bound no link)."""
    return bool((model.geom_contype[geom] or model.geom_conaffinity[geom])
                and model.geom_type[geom] not in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD))
