"""The arm's links as capsules fitted to their collision geometry in MuJoCo, for the zones
(agonist.control.zones): one capsule per body that has collision geoms, enclosing every one of
them, in the body's own frame, which the controller's model names the same (Pinocchio reads a
body of an MJCF and a link of a URDF as a frame of that name).

Each geom is reduced to balls that cover it: a sphere is one ball, a capsule two; a box its eight
corners; a cylinder its two rims as circumscribed 32-gons; an ellipsoid the ball of its largest
semi-axis; a mesh its vertices (a convex shape lies within the hull of these points, and a
capsule is convex). The capsule's axis is the balls' principal direction through their mean;
its radius the largest distance of a ball's surface from that line; its ends the shortest
segment on the line within that radius of every ball. Units: m.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Optional

import mujoco
import numpy as np

from agonist import _core
from agonist.errors import ConfigError
from agonist.sim.world import World, collision_geom

#: Sides of the polygon that stands for a cylinder's rim (circumscribed, so it encloses the rim).
RIM_SIDES = 32


def fit_capsules(world: World, bodies: Optional[Sequence[str]] = None) -> list:
    """A ``_core.LinkCapsule`` for each named body (default: every body of the arm with collision
    geoms, in the model's order) enclosing its collision geoms (those with contype or conaffinity
    set). A named body without one is an error naming it."""
    model = world.model
    geoms = {i: _collision_geoms(model, i) for i in range(1, model.nbody)}
    with_geometry = [i for i, found in geoms.items() if found]
    if bodies is None:
        chosen = with_geometry
    else:
        chosen = [world.body_id(name) for name in bodies]
        bare = [model.body(i).name for i in chosen if i not in with_geometry]
        if bare:
            raise ConfigError(f"fit_capsules: bodies {bare} have no collision geometry; those with some: "
                              f"{', '.join(model.body(i).name for i in with_geometry)}")
    return [_fit(model.body(i).name, _balls(model, geoms[i])) for i in chosen]


def _collision_geoms(model: mujoco.MjModel, body: int) -> list:
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] == body and collision_geom(model, g)]


def _balls(model: mujoco.MjModel, geoms: list) -> tuple:
    """(centres (n, 3) in the body's frame [m], radii (n,) [m]) of balls covering the geoms."""
    centres, radii = [], []
    for g in geoms:
        flat = np.zeros(9)
        mujoco.mju_quat2Mat(flat, model.geom_quat[g])
        rotation, offset, size = flat.reshape(3, 3), model.geom_pos[g], model.geom_size[g]
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            local, radius = np.zeros((1, 3)), size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            local, radius = np.array([[0, 0, -size[1]], [0, 0, size[1]]]), size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            local, radius = np.zeros((1, 3)), size[:3].max()
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            local, radius = np.array(np.meshgrid(*[[-s, s] for s in size[:3]])).reshape(3, -1).T, 0.0
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            angles = np.linspace(0.0, 2 * np.pi, RIM_SIDES, endpoint=False)
            rim = size[0] / np.cos(np.pi / RIM_SIDES) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
            local, radius = np.vstack([np.column_stack([rim, np.full(RIM_SIDES, z)]) for z in (-size[1], size[1])]), 0.0
        elif kind == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.geom_dataid[g]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            local, radius = np.asarray(model.mesh_vert[start:start + count], float), 0.0
        else:
            raise ConfigError(f"fit_capsules: geom '{model.geom(g).name}' has a type capsules cannot cover "
                              f"({mujoco.mjtGeom(kind).name})")
        centres.append(local @ rotation.T + offset)
        radii.append(np.full(len(local), radius))
    return np.vstack(centres), np.concatenate(radii)


def _fit(frame: str, balls: tuple) -> _core.LinkCapsule:
    centres, radii = balls
    middle = centres.mean(axis=0)
    spread = centres - middle
    axis = np.linalg.svd(spread, full_matrices=False)[2][0] if len(centres) > 1 and np.ptp(spread) > 0 else np.eye(3)[2]
    along = spread @ axis
    across = np.linalg.norm(spread - np.outer(along, axis), axis=1)
    radius = float(np.max(across + radii))
    # A ball at `along` s with reach w = sqrt((r - rho)^2 - across^2) is covered by [a, b] when
    # a <= s + w and b >= s - w: the shortest such segment.
    reach = np.sqrt(np.maximum((radius - radii) ** 2 - across**2, 0.0))
    start, end = float(np.min(along + reach)), float(np.max(along - reach))
    if start > end:  # a short body: a ball about the middle, grown until it covers every ball
        start = end = 0.5 * (start + end)
        radius = float(np.max(np.linalg.norm(spread - start * axis, axis=1) + radii))
    return _core.LinkCapsule(frame, middle + start * axis, middle + end * axis, radius)
