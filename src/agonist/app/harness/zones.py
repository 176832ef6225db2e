"""The ``[[zones]]`` tables and the ``[zone_barrier]`` table of an arm-on-path configuration
(docs/theory.md, "Zones"): the zones, the barrier every link's capsule meets (fitted to the arm's
collision geometry) and the end-effector's target projection, and the check that the start
posture is not already inside a keep-out zone or outside a keep-in one."""

from __future__ import annotations

from typing import Optional

import mujoco
import numpy as np

from agonist._core import Zone
from agonist.arm.robot import Robot
from agonist.control import FrameTask, ZoneBarrier
from agonist.control import zones as shapes
from agonist.errors import ConfigError
from agonist.sim import World, fit_capsules


def zones_from(config: dict) -> list:
    """The configuration's zones (none when it has no ``zones`` list)."""
    found = []
    for index, entry in enumerate(config.get("zones", [])):
        name = entry.get("name", f"zone{index}")
        quaternion = np.asarray(entry.get("quaternion", [1.0, 0.0, 0.0, 0.0]), float)
        if not np.linalg.norm(quaternion) > 0:
            raise ConfigError(f"zones[{index}] ('{name}'): quaternion must not be zero")
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, quaternion / np.linalg.norm(quaternion))
        rotation = rotation.reshape(3, 3)
        size, keep_in, shape = list(entry["size"]), bool(entry.get("keep_in", False)), entry["shape"]
        wanted = {"box": 3, "sphere": 1, "cylinder": 2}[shape]
        if len(size) != wanted:
            raise ConfigError(f"zones[{index}] ('{name}'): a {shape} needs {wanted} sizes [m], got {size}")
        if shape == "box":
            found.append(shapes.box(entry["position"], size, rotation, keep_in, name))
        elif shape == "sphere":
            found.append(shapes.sphere(entry["position"], size[0], keep_in, name))
        else:
            found.append(shapes.cylinder(entry["position"], size[0], size[1], rotation, keep_in, name))
    return found


def zone_barrier(config: dict, robot: Robot, path: str) -> Optional[ZoneBarrier]:
    """The barrier of the configuration's zones against the capsules of the arm in ``path``
    (every body with collision geometry), None without zones."""
    zones = zones_from(config)
    if not zones:
        return None
    table = config["zone_barrier"]
    return ZoneBarrier(robot, fit_capsules(World(path)), zones, margin=table["margin_m"],
                       max_force=table["max_force_n"])


def project_targets(config: dict, task: FrameTask, barrier: Optional[ZoneBarrier]) -> None:
    """A frame task's target projected out of the zones of ``barrier`` (none without one), by
    ``target_margin_m``; "auto": the fattest capsule's radius + the barrier's margin, so that a
    capsule whose frame tracks the projected target stays clear of the barrier (on the LWR 4+,
    0.07 + 0.05 m: with a 2 cm margin the wrist's 4 cm capsule went 20 mm into a box the target
    was kept out of)."""
    if barrier is None:
        return
    table = config["zone_barrier"]
    task.set_target_zones(list(barrier.zones), target_margin(config, barrier), table["hysteresis_m"],
                          table["target_blend_m"])


def target_margin(config: dict, barrier: ZoneBarrier) -> float:
    """How far out of a keep-out zone the targets are kept [m]: ``target_margin_m``, or with
    "auto" the fattest capsule's radius + the barrier's margin."""
    margin = config["zone_barrier"]["target_margin_m"]
    if margin == "auto":
        return float(max(capsule.radius for capsule in barrier.capsules) + barrier.margin)
    return float(margin)


def check_start(barrier: Optional[ZoneBarrier], robot: Robot, q) -> None:
    """ConfigError naming the link and the zone when a capsule of ``barrier`` (None: no zones) on
    ``robot`` at the start posture ``q`` [rad] is inside a keep-out zone or outside a keep-in one."""
    if barrier is None:
        return
    robot.update(q)
    barrier.torque()
    clearance = barrier.clearance().reshape(len(barrier.capsules), len(barrier.zones))
    for i, j in zip(*np.nonzero(clearance < 0.0)):
        zone: Zone = barrier.zones[j]
        where = "outside keep-in" if zone.keep_in else "inside keep-out"
        raise ConfigError(f"zones[{j}] ('{zone.name}'): the start posture holds link '{barrier.capsules[i].frame}' "
                          f"{where} zone by {-clearance[i, j] * 1e3:.1f} mm: move the zone or the path")
