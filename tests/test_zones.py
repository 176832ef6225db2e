"""Zones through the Python API, on the LWR 4+ in MuJoCo: a joint task that drives the elbow
through a keep-out box stops short of it with the barrier superimposed (and goes through without),
the barrier's force stays bounded, and bad zones and capsules are refused naming the field."""

import re

import numpy as np
import pytest

import agonist as ag
from agonist import sim
from agonist.control import zones

Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
CAPSULES = [zones.capsule("link4", [0, 0, 0], [0, 0, 0.2], 0.05), zones.capsule("link5", [0, 0, 0], [0, 0, 0.2], 0.05)]


def lwr():
    return ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))


def box_beside_the_elbow(clearance: float):
    """A keep-out box along +y of the elbow, ``clearance`` [m] from its capsule at Q0."""
    robot = lwr()
    robot.update(Q0)
    elbow = robot.frame_placement("link4").translation
    return zones.box(elbow + np.array([0.0, 0.05 + clearance + 0.1, 0.0]), [0.3, 0.1, 0.3], name="box")


def clearances(trace, zone):
    probe = ag.ZoneBarrier(lwr(), CAPSULES, [zone])
    found = []
    for q in trace["q"][::5]:
        probe.robot.update(q)
        probe.torque()
        found.append(probe.clearance().min())
    return np.array(found)


@pytest.mark.parametrize("with_barrier", [False, True])
def test_a_task_that_drives_the_elbow_into_a_box_stops_short_of_it_with_the_barrier(with_barrier):
    zone = box_beside_the_elbow(0.03)
    target = Q0 + np.array([-0.5, 0, 0, 0, 0, 0, 0])  # joint 1 swings the elbow 11 cm along +y
    robot = lwr()
    joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 200.0), np.full(7, 20.0)), target=target)
    barrier = ag.ZoneBarrier(robot, CAPSULES, [zone], margin=0.03, max_force=200.0)
    tree = ag.Superposition([joints, barrier] if with_barrier else [joints])
    trace = sim.simulate(sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True), tree, 1000.0, 2.0,
                         Q0)
    found = clearances(trace, zone)
    if not with_barrier:
        assert found.min() < -0.05, "the task alone drives the elbow deep into the box"
        return
    assert found.min() > 0.0, "with the barrier the capsules never enter the box"
    forces = trace["task.zones.force"]
    assert np.abs(forces).max() <= 200.0 * 1.5, "the spring is bounded by F_max (and the damper by the speed)"
    assert trace["task.zones.energy"].max() > 0.0


def test_the_potential_is_the_integral_of_the_force():
    barrier = ag.ZoneBarrier(lwr(), CAPSULES, [box_beside_the_elbow(0.1)], margin=0.04, max_force=30.0)
    distances = np.linspace(-0.05, 0.06, 1101)
    potential = np.array([barrier.potential(d) for d in distances])
    force = np.array([barrier.spring_force(d) for d in distances])
    np.testing.assert_allclose(-np.gradient(potential, distances)[1:-1], force[1:-1], atol=30.0 * 2e-3)
    assert force.max() == 30.0 and barrier.potential(0.04) == 0.0 and barrier.stiffness == pytest.approx(30.0 / 0.04)


def test_bad_zones_and_capsules_are_refused_naming_the_field():
    with pytest.raises(ag.ConfigError, match="radius"):
        zones.sphere([0, 0, 0], -1.0)
    with pytest.raises(ag.ConfigError, match="half_size"):
        zones.box([0, 0, 0], [0.1, 0.1])
    with pytest.raises(ag.ConfigError, match="rotation must be a 3 x 3"):
        zones.cylinder([0, 0, 0], 0.1, 0.2, rotation=np.eye(2))
    with pytest.raises(ag.ConfigError, match="rotation must be a rotation matrix"):
        ag.ZoneBarrier(lwr(), CAPSULES, [zones.box([0, 0, 0], [0.1, 0.1, 0.1], rotation=2 * np.eye(3))])
    with pytest.raises(ag.ConfigError, match="zones must be Zones"):
        ag.ZoneBarrier(lwr(), CAPSULES, ["a box"])
    with pytest.raises(ag.ConfigError, match="no_such_link"):
        ag.ZoneBarrier(lwr(), [zones.capsule("no_such_link", [0, 0, 0], [0, 0, 1], 0.1)], [])
    with pytest.raises(ag.ConfigError, match="margin"):
        ag.ZoneBarrier(lwr(), CAPSULES, [], margin=0.0)


def test_a_frame_tasks_target_inside_a_keep_out_box_is_held_at_the_margin_in_mujoco():
    robot = lwr()
    robot.update(Q0)
    flange = robot.frame_placement("flange").translation
    zone = zones.box(flange + np.array([0.0, 0.0, 0.08]), [0.2, 0.2, 0.05], name="shelf")
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(ag.Sigmoid(2000, 0.01, 0.012, 60), damping=40))
    ee.set_target(flange + np.array([0.0, 0.0, 0.1]))  # 2 cm inside the box, 3 cm below its top
    ee.set_target_zones([zone], 0.02, 0.01)
    posture = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 5.0), np.full(7, 1.0)), target=Q0)
    trace = sim.simulate(sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True),
                         ag.Superposition([ee, posture]), 1000.0, 2.0, Q0)
    law_target = trace["task.flange.governed_position"][-1]
    np.testing.assert_allclose(trace["task.flange.target_position"][-1], flange + [0, 0, 0.1])
    assert zone.signed_distance(law_target)[0] == pytest.approx(0.02, abs=1e-12), "the law's target on the margin"
    final = trace["task.flange.position"][-1]
    assert np.linalg.norm(final - law_target) < 0.005, "the flange went there, not into the box"
    assert zone.signed_distance(final)[0] > 0.0


def test_agonist_check_refuses_a_zone_that_holds_the_start_posture(tmp_path, capsys):
    from agonist.app import registry
    from agonist.app.cli import main
    from agonist.app.harness import arm_on_path

    config, plan_ = arm_on_path.plan_arm(registry.resolve("figure8", {}))
    robot = lwr()
    robot.update(plan_.track.q[0])
    elbow = robot.frame_placement("link4").translation
    inside = tmp_path / "inside.toml"
    inside.write_text('experiment = "figure8"\n[[zones]]\nshape = "sphere"\nsize = [0.05]\n'
                      f'position = [{elbow[0]:.6f}, {elbow[1]:.6f}, {elbow[2]:.6f}]\nname = "at_the_elbow"\n')
    assert main(["check", str(inside)]) == 2
    error = capsys.readouterr().err
    assert re.search(r"zones\[0\] \('at_the_elbow'\): the start posture holds link 'link[345]' inside keep-out zone",
                     error)
    away = tmp_path / "away.toml"
    away.write_text('experiment = "figure8"\n[[zones]]\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n'
                    'position = [2.0, 2.0, 2.0]\n')
    assert main(["check", str(away)]) == 0
    assert "configuration is valid" in capsys.readouterr().out


def test_the_figure8_with_a_box_under_its_lowest_point_keeps_every_capsule_out_of_it():
    from agonist.app import registry
    from agonist.app.harness import arm_on_path

    config, plan_ = arm_on_path.plan_arm(registry.resolve("figure8-hardware", {"run.duration_s": 6.0}))
    path = plan_.references["flange"].positions
    lowest = path[np.argmin(path[:, 2])]
    top = lowest[2] + 0.02  # the path dips 2 cm into the box
    config["zones"] = [{"shape": "box", "size": [0.05, 0.05, 0.05], "position": [*lowest[:2], top - 0.05],
                        "name": "block"}]
    result = arm_on_path.run_setup(arm_on_path.prepare_rule(config, plan_, config["run"]["rules"][0]), plan_)
    trace = result.trace
    governed = trace["task.end_effector.governed_position"]
    block = arm_on_path.zone_config.zones_from(config)[0]
    assert min(block.signed_distance(p)[0] for p in governed) >= 0.07 + 0.05 - 1e-9, "the target kept out (auto)"
    assert trace["task.zones.clearance"].min() > 0.0, "no capsule enters the box"
    assert np.asarray(trace["task.end_effector.target_position"])[:, 2].min() < top, "the commanded path does"
