"""Capsules fitted to the arm's collision geometry (agonist.sim.capsules): on the LWR 4+, whose
collision geoms are capsules, the fit is those capsules; on the Panda's meshes every vertex, placed
by MuJoCo at random postures, lies within its capsule placed by the controller's Pinocchio model,
and the capsule touches its mesh."""

import warnings

import mujoco
import numpy as np
import pytest

import agonist as ag
from agonist import sim
from agonist.sim.capsules import fit_capsules
from extras import arm_file


def segment_distance(points, start, end):
    axis = end - start
    share = np.clip((points - start) @ axis / max(axis @ axis, 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (start + np.outer(share, axis)), axis=1)


def test_on_the_lwr_the_fit_is_its_collision_capsules():
    capsules = {c.frame: c for c in fit_capsules(sim.World(ag.models.path("kuka_lwr4")))}
    assert list(capsules) == [f"link{i}" for i in range(8)]
    link4 = capsules["link4"]
    assert link4.radius == pytest.approx(0.07, abs=1e-12)
    ends = sorted([tuple(np.round(link4.start, 9)), tuple(np.round(link4.end, 9))], key=lambda p: p[2])
    np.testing.assert_allclose(ends, [(0, 0.02, 0), (0, 0.02, 0.17)], atol=1e-9)


def test_every_mesh_vertex_lies_within_its_capsule_placed_by_the_controllers_model():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = ag.describe_arm(arm_file("panda"))
    world = sim.World(arm.path)
    robot = ag.Robot.load(arm.path)
    capsules = fit_capsules(world)
    model, data = world.model, world.data
    rng = np.random.default_rng(7)
    touching, meshed = set(), set()
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.lower_limits, -2.5), np.minimum(robot.upper_limits, 2.5))
        world.reset(q)
        robot.update(q)
        for capsule in capsules:
            placement = robot.frame_placement(capsule.frame)
            start = placement.translation + placement.rotation @ capsule.start
            end = placement.translation + placement.rotation @ capsule.end
            body = world.body_id(capsule.frame)
            for g in range(model.ngeom):
                if model.geom_bodyid[g] != body or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                    continue
                mesh = model.geom_dataid[g]
                local = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
                points = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
                distance = segment_distance(points, start, end)
                meshed.add(capsule.frame)
                assert distance.max() <= capsule.radius * (1 + 1e-9), capsule.frame
                if distance.max() >= capsule.radius * (1 - 1e-6):
                    touching.add(capsule.frame)
    assert len(meshed) >= 8, "the arm's links are meshes"
    assert touching == meshed, "each capsule touches its mesh: none is loose"


def test_a_body_without_collision_geometry_is_named():
    world = sim.World(ag.models.path("kuka_lwr4"))
    with pytest.raises(ag.ConfigError, match="no_such_body"):
        fit_capsules(world, ["no_such_body"])
    assert [c.frame for c in fit_capsules(world, ["link2", "link5"])] == ["link2", "link5"]
