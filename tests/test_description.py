"""Any arm from a URDF: the description both models load, the world's motors, the locked joints,
the kept frames, the meshes and the torque limits, on arms no one here wrote (example-robot-data's
Panda, UR5 and xArm 7) and on URDFs the tests write from them."""

import shutil
import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import mujoco
import numpy as np
import pytest

from agonist import Robot, models
from agonist.arm.description import describe_arm
from agonist.errors import ConfigError
from agonist.sim import World
from extras import arm_file


def _quiet(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return describe_arm(*args, **kwargs)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("arms")


@pytest.mark.parametrize("name", ["panda", "ur5", "xarm7"])
def test_world_and_controller_read_the_same_arm(name, cache):
    """M(q), g(q) and the end-effector's placement agree between MuJoCo and Pinocchio at random
    postures: the two models come from one file."""
    arm = _quiet(arm_file(name), cache_dir=cache)
    robot, world = Robot.load(arm.path), World(arm.path)
    assert robot.joint_names == list(arm.arm_joints) == world.joint_names
    assert world.model.nu == robot.nv == len(arm.arm_joints)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.lower_limits, -np.pi), np.minimum(robot.upper_limits, np.pi))
        robot.update(q)
        world.reset(q)
        mass = np.zeros((world.model.nv, world.model.nv))
        mujoco.mj_fullM(world.model, world.data, mass)
        np.testing.assert_allclose(mass, robot.mass_matrix(), atol=1e-10)
        np.testing.assert_allclose(world.data.qfrc_bias, robot.gravity(), atol=1e-9)
        positions, rotations = world.frame_poses(arm.end_effector, q[None])
        np.testing.assert_allclose(positions[0], robot.frame_position(arm.end_effector), atol=1e-12)
        np.testing.assert_allclose(rotations[0], robot.frame_rotation(arm.end_effector), atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "ur5", "xarm7"])
def test_motors_take_the_effort_limits(name, cache):
    arm = _quiet(arm_file(name), cache_dir=cache)
    world = World(arm.path)
    np.testing.assert_array_equal(world.torque_limits, arm.torque_limits)
    np.testing.assert_array_equal(Robot.load(arm.path).torque_limits, arm.torque_limits)
    assert all(world.model.actuator(i).trnid[0] == i for i in range(world.model.nu))


def test_panda_fingers_are_locked_and_fixed_links_kept(cache):
    arm = _quiet(arm_file("panda"), cache_dir=cache)
    assert arm.end_effector == "panda_hand_tcp" and arm.elbow == "panda_link4"
    assert set(arm.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    world = World(arm.path)
    for body in ("panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger"):
        world.body_id(body)  # MuJoCo kept the fixed links as bodies
        assert body in Robot.load(arm.path).frame_names


def test_a_locked_joint_holds_its_given_value(cache):
    """A finger locked at 0.03 m sits 0.03 m from where it sits locked at 0, along its axis, in
    both models."""
    source = arm_file("panda")
    closed, opened = (_quiet(source, lock={"panda_finger_joint1": value}, cache_dir=cache) for value in (0.0, 0.03))
    assert opened.locked["panda_finger_joint1"] == 0.03 and opened.locked["panda_finger_joint2"] == 0.0
    q = np.zeros(7)
    gaps = []
    for arm in (closed, opened):
        robot = Robot.load(arm.path)
        robot.update(q)
        truth = World(arm.path).frame_poses("panda_leftfinger", q[None])[0][0]
        np.testing.assert_allclose(truth, robot.frame_position("panda_leftfinger"), atol=1e-12)
        gaps.append(truth)
    assert np.linalg.norm(gaps[1] - gaps[0]) == pytest.approx(0.03, abs=1e-12)
    clipped = _quiet(source, lock={"panda_finger_joint1": 1.0}, cache_dir=cache)
    assert clipped.locked["panda_finger_joint1"] == 0.04  # the joint's upper limit


def test_collada_visuals_are_dropped_with_a_warning_and_collisions_kept(tmp_path):
    with pytest.warns(UserWarning, match=r"visual meshes MuJoCo cannot read were dropped \(panda_link0 \(\.dae\)"):
        arm = describe_arm(arm_file("panda"), cache_dir=tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same description again: no second warning, the notes keep it
        again = describe_arm(arm_file("panda"), cache_dir=tmp_path)
    assert again.notes == arm.notes and any("visual meshes" in note for note in arm.notes)
    assert any("no armature" in note for note in arm.notes)
    world = World(arm.path)
    assert world.model.nmesh > 0 and world.model.ngeom > 0


def test_the_arm_does_not_collide_with_itself(cache):
    """Its collision meshes overlap at the joints: the world excludes self-contacts (and keeps
    contacts with obstacles)."""
    arm = _quiet(arm_file("panda"), cache_dir=cache)
    world = World(arm.path)
    rng = np.random.default_rng(0)
    for _ in range(10):
        world.reset(rng.uniform(Robot.load(arm.path).lower_limits, Robot.load(arm.path).upper_limits))
        assert world.data.ncon == 0
    from agonist.sim import Obstacle

    robot = Robot.load(arm.path)
    robot.update(np.zeros(7))
    hand = robot.frame_position("panda_hand")
    blocked = World(arm.path, obstacles=[Obstacle("sphere", [0.05], hand)])
    blocked.reset(np.zeros(7))
    assert blocked.data.ncon > 0


def _edited(source: Path, folder: Path, edit) -> Path:
    tree = ElementTree.parse(source)
    edit(tree.getroot())
    path = folder / source.name
    tree.write(path)
    return path


def test_a_missing_torque_limit_names_the_joint(tmp_path):
    def drop_effort(root):
        for joint in root.iter("joint"):
            if joint.get("name") == "panda_joint6":
                del joint.find("limit").attrib["effort"]

    path = _edited(arm_file("panda"), tmp_path, drop_effort)
    with pytest.raises(ConfigError, match="joint 'panda_joint6'.*no torque limit.*torque_limits="):
        _quiet(path, cache_dir=tmp_path)
    arm = _quiet(path, torque_limits={"panda_joint6": 11.0}, cache_dir=tmp_path)
    assert arm.torque_limits[5] == 11.0
    np.testing.assert_array_equal(World(arm.path).torque_limits, arm.torque_limits)
    refused = r"describe_arm: torque_limits\['panda_joint6'\] \[N m\] must be finite and > 0, got -1.0"
    with pytest.raises(ConfigError, match=refused):
        _quiet(path, torque_limits={"panda_joint6": -1.0}, cache_dir=tmp_path)
    with pytest.raises(ConfigError, match="not the arm's.*panda_finger_joint1"):
        _quiet(path, torque_limits={"panda_finger_joint1": 5.0, "panda_joint6": 5.0}, cache_dir=tmp_path)


def test_package_uris_resolve_against_given_paths(tmp_path):
    """A copy of the UR5 whose meshes live in a package of its own, found only through
    package_paths."""
    source = arm_file("ur5")
    robots = Path(models.resolve("ur5")).parents[2]  # example-robot-data/robots

    def to_own_package(root):
        for mesh in root.iter("mesh"):
            mesh.set("filename", mesh.get("filename").replace("package://example-robot-data/", "package://my_arm/"))

    path = _edited(source, tmp_path, to_own_package)
    with pytest.raises(ConfigError, match="cannot find 'package://my_arm/"):
        _quiet(path, cache_dir=tmp_path)
    packages = tmp_path / "packages"
    shutil.copytree(robots / "ur_description" / "meshes" / "ur5" / "collision",
                    packages / "my_arm" / "robots" / "ur_description" / "meshes" / "ur5" / "collision")
    arm = _quiet(path, package_paths=[packages], cache_dir=tmp_path)
    meshes = [mesh.get("filename") for mesh in ElementTree.parse(arm.path).getroot().iter("mesh")]
    assert meshes and all(name.startswith(str(packages)) for name in meshes)
    assert World(arm.path).model.nmesh == len(meshes)


def test_frames_and_joint_types_are_checked(tmp_path, cache):
    with pytest.raises(ConfigError, match="end_effector = 'gripper' is not a link of.*panda_link0"):
        _quiet(arm_file("panda"), end_effector="gripper", cache_dir=cache)
    with pytest.raises(ConfigError, match="does not exist"):
        describe_arm(tmp_path / "missing.urdf")

    def floating(root):
        next(root.iter("joint")).set("type", "floating")

    with pytest.raises(ConfigError, match="joint 'shoulder_pan_joint'.*'floating'"):
        _quiet(_edited(arm_file("ur5"), tmp_path, floating), cache_dir=tmp_path)


def test_a_revolute_jaw_named_for_a_gripper_is_locked_not_the_end_effector(tmp_path):
    """A UR5 with a revolute jaw on its tool link (as the Unitree Z1 has): the jaw's joint would make
    the longest revolute chain, but a joint named for a gripper moves no arm, so the tool link stays
    the end-effector and the jaw is locked at its nearest limit to 0."""
    def add_jaw(root):
        link = ElementTree.SubElement(root, "link", name="gripper_jaw")
        inertial = ElementTree.SubElement(link, "inertial")
        ElementTree.SubElement(inertial, "mass", value="0.1")
        ElementTree.SubElement(inertial, "inertia", ixx="1e-4", iyy="1e-4", izz="1e-4", ixy="0", ixz="0", iyz="0")
        joint = ElementTree.SubElement(root, "joint", name="gripper_joint", type="revolute")
        ElementTree.SubElement(joint, "parent", link="ee_link")
        ElementTree.SubElement(joint, "child", link="gripper_jaw")
        ElementTree.SubElement(joint, "origin", xyz="0.05 0 0", rpy="0 0 0")
        ElementTree.SubElement(joint, "axis", xyz="0 1 0")
        ElementTree.SubElement(joint, "limit", effort="10", lower="-1.0", upper="0.5", velocity="1")

    arm = _quiet(_edited(arm_file("ur5"), tmp_path, add_jaw), cache_dir=tmp_path)
    assert arm.end_effector == "ee_link" and len(arm.arm_joints) == 6
    assert arm.locked == {"gripper_joint": 0.0}


def test_a_six_joint_arm_has_no_elbow_and_packaged_models_pass_through(cache):
    assert _quiet(arm_file("ur5"), cache_dir=cache).elbow is None
    lwr = describe_arm(models.path("kuka_lwr4"), elbow="link4")
    assert lwr.path == lwr.source and lwr.end_effector == "flange" and lwr.elbow == "link4"
    np.testing.assert_array_equal(lwr.torque_limits, World(lwr.path).torque_limits)


def test_the_world_refuses_limits_for_a_model_with_actuators():
    with pytest.raises(ConfigError, match="torque_limits is for a model without actuators"):
        World(models.path("kuka_lwr4"), torque_limits=np.ones(7))


def _lwr_without_motors(folder: Path, force_range: bool) -> Path:
    """The LWR's MJCF with its actuators removed, each joint's torque limit moved to its
    ``actuatorfrcrange`` (or dropped)."""
    tree = ElementTree.parse(models.path("kuka_lwr4"))
    root = tree.getroot()
    limits = {motor.get("joint"): motor.get("ctrlrange") for motor in root.iter("motor")}
    for actuator in root.findall("actuator"):
        root.remove(actuator)
    for joint in root.iter("joint"):
        if force_range and joint.get("name") in limits:
            joint.set("actuatorfrcrange", limits[joint.get("name")])
    path = folder / "lwr_without_motors.xml"
    tree.write(path)
    return path


def test_an_mjcf_without_actuators_gets_motors_from_its_force_ranges(tmp_path):
    packaged = World(models.path("kuka_lwr4")).torque_limits
    arm = describe_arm(_lwr_without_motors(tmp_path, force_range=True), elbow="link4")
    world = World(arm.path)
    assert world.model.nu == 7
    np.testing.assert_array_equal(world.torque_limits, packaged)
    np.testing.assert_array_equal(Robot.load(arm.path).torque_limits, packaged)
    np.testing.assert_array_equal(arm.torque_limits, packaged)
    bare = _lwr_without_motors(tmp_path, force_range=False)
    with pytest.raises(ConfigError, match="joint 'joint1'.*no torque limit: give it a motor"):
        describe_arm(bare)
    with pytest.raises(ConfigError, match="torque_limits is for a URDF"):
        describe_arm(bare, torque_limits=packaged)
    with pytest.raises(ConfigError, match="World: joint 'joint1'.*no torque limit"):
        World(bare)
    np.testing.assert_array_equal(World(bare, torque_limits=packaged).torque_limits, packaged)
