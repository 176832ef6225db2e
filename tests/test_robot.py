"""The model layer (agonist.Robot, Pinocchio) on the project's own MJCF models, checked against
finite differences and against MuJoCo's dynamics of the same files."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import agonist as ag
from agonist.arm import models

FRAMES = ("flange", "elbow", "link4", "link7")


def random_configurations(robot, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.9 * robot.lower_limits, 0.9 * robot.upper_limits, size=(count, robot.nq))


@pytest.mark.parametrize("name", models.names())
def test_frame_jacobians_match_finite_differences(name):
    robot = ag.Robot.from_mjcf(models.path(name))
    step = 1e-6
    for q in random_configurations(robot, 10, seed=1):
        for frame in FRAMES:
            for offset in (None, np.array([0.03, -0.02, 0.05])):
                robot.update(q)
                jacobian = robot.frame_jacobian(frame, offset).copy()
                position, rotation = robot.frame_position(frame, offset), robot.frame_rotation(frame)
                numeric = np.zeros((6, robot.nv))
                for i in range(robot.nv):
                    robot.update(q + step * np.eye(robot.nv)[i])
                    numeric[:3, i] = (robot.frame_position(frame, offset) - position) / step
                    numeric[3:, i] = pin.log3(robot.frame_rotation(frame) @ rotation.T) / step
                np.testing.assert_allclose(jacobian, numeric, atol=2e-5, err_msg=f"{name} {frame} {offset}")


@pytest.mark.parametrize("name", models.names())
def test_dynamics_agree_with_mujoco(name):
    robot = ag.Robot.from_mjcf(models.path(name))
    model = mujoco.MjModel.from_xml_path(models.path(name))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    for q in random_configurations(robot, 10, seed=3):
        dq = rng.normal(size=robot.nv)
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        robot.update(q, dq)
        mass = robot.mass_matrix()
        np.testing.assert_allclose(mass, mass.T, atol=0)
        np.testing.assert_allclose(mass, full, atol=1e-8)
        np.testing.assert_allclose(robot.gravity(), data.qfrc_bias, atol=1e-8)
        data.qvel[:] = dq
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(robot.nonlinear_effects(), data.qfrc_bias, atol=1e-8)
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "flange")
        np.testing.assert_allclose(robot.frame_position("flange"), data.site_xpos[site], atol=1e-9)


def test_description_from_the_model_file():
    robot = ag.Robot.from_mjcf(models.path("kuka_lwr4"))
    assert robot.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert robot.nv == robot.nq == 7
    np.testing.assert_allclose(robot.torque_limits, [176, 176, 100, 100, 100, 38, 38])
    assert np.all(robot.lower_limits < 0) and np.all(robot.upper_limits > 0)
    assert {"flange", "elbow", "link4", "link7"} <= set(robot.frame_names)


def test_one_kinematics_update_per_tick_shared_by_every_task():
    robot = ag.Robot.from_mjcf(models.path("kuka_lwr4"))
    q = random_configurations(robot, 1, seed=4)[0]
    robot.update(q)
    tasks = [ag.FrameTask(robot, frame, ag.FractalImpedance.position(ag.Sigmoid(500, 0.01, 0.02, 20)))
             for frame in ("flange", "elbow", "link6")]
    for task in tasks:
        task.set_target(robot.frame_position(task.frame) + 0.01)
    joints = ag.JointTask(robot, ag.LinearImpedance(np.ones(7), np.ones(7)), target=q)
    controller = ag.NullspaceProjection(tasks[:2], [tasks[2], joints], weighting="mass")
    before = robot.model.updates
    for _ in range(5):
        controller.torque(q, np.zeros(7))
    assert robot.model.updates - before == 5, "one model update per tick, shared by every task and W = M(q)"


def test_bad_model_files_and_frames(tmp_path):
    with pytest.raises(ag.ConfigError, match="does not exist"):
        ag.Robot.from_mjcf(tmp_path / "missing.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body name='a'><joint type='hinge'/></worldbody>")
    with pytest.raises(ag.ConfigError, match="cannot read the MJCF file"):
        ag.Robot.from_mjcf(broken)
    not_urdf = tmp_path / "arm.urdf"
    not_urdf.write_text("this is not xml")
    with pytest.raises(ag.ConfigError, match="cannot read the URDF file"):
        ag.Robot.load(not_urdf)
    robot = ag.Robot.from_mjcf(models.path("kuka_iiwa7"))
    with pytest.raises(ag.ConfigError, match="unknown frame 'hand'.*frames: .*flange"):
        robot.frame_jacobian("hand")
    with pytest.raises(ag.ConfigError, match="q must have 7 entries, got 6"):
        robot.update(np.zeros(6))
    with pytest.raises(ag.ConfigError, match="dq must have 7 entries, got 8"):
        robot.update(np.zeros(7), np.zeros(8))


def test_scaled_model_for_model_error_studies():
    robot = ag.Robot.from_mjcf(models.path("kuka_lwr4"))
    q = random_configurations(robot, 1, seed=5)[0]
    same = robot.scaled()
    longer, heavier = robot.scaled(lengths=1.2), robot.scaled(masses=[2.0] * 7)
    for r in (robot, same, longer, heavier):
        r.update(q)
    np.testing.assert_allclose(same.mass_matrix(), robot.mass_matrix(), atol=1e-12)
    shoulder = robot.frame_position("link1")
    np.testing.assert_allclose(longer.frame_position("link1"), shoulder, atol=1e-12)
    np.testing.assert_allclose(longer.frame_position("flange") - shoulder,
                               1.2 * (robot.frame_position("flange") - shoulder), atol=1e-12)
    np.testing.assert_allclose(heavier.gravity(), 2.0 * robot.gravity(), atol=1e-9)
    np.testing.assert_allclose(robot.frame_position("flange"), heavier.frame_position("flange"), atol=1e-12)
    with pytest.raises(ag.ConfigError, match="masses must have 7 entries, got 2"):
        robot.scaled(masses=[1.0, 2.0])
    with pytest.raises(ag.ConfigError, match="lengths\\[0\\] must be finite and > 0"):
        robot.scaled(lengths=-1.0)


def test_a_robot_knows_whether_its_file_gives_an_armature(tmp_path):
    from agonist.arm import models

    source = open(models.path("rotary_bench")).read()
    assert 'armature="0"' in source  # the bench states none
    with_armature = tmp_path / "bench.xml"
    with_armature.write_text(source.replace('armature="0"', 'armature="0.05"'))
    plain, heavier = ag.Robot.from_mjcf(models.path("rotary_bench")), ag.Robot.from_mjcf(with_armature)
    assert not plain.has_armature and heavier.has_armature and heavier.copy().has_armature
    assert heavier.scaled(1.0, 1.2).has_armature and ag.Robot.from_mjcf(models.path("kuka_lwr4")).has_armature
    plain.update([0.0])
    heavier.update([0.0])
    assert heavier.mass_matrix()[0, 0] == pytest.approx(plain.mass_matrix()[0, 0] + 0.05)  # the rotor's inertia
