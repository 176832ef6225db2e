"""The hardware-faithful plant (agonist.sim.plant) and the arm's own gravity compensation in the
simulated world, on the project's LWR 4+ model in real MuJoCo."""

import mujoco
import numpy as np
import pytest

import agonist as ag
from agonist.sim import World, simulate
from agonist.sim.plant import Plant

LWR = ag.models.path("kuka_lwr4")
POSTURE = np.array([0.3, 0.8, 0.0, -1.2, 0.0, 0.5, 0.0])


class Constant:
    """A controller that commands a constant torque."""

    def __init__(self, torque):
        self.value = np.asarray(torque, dtype=float)

    def torque(self, q, dq):
        return self.value.copy()


def test_presets_and_timing():
    hardware = Plant.hardware()
    assert hardware.physics_timestep_s == 0.25e-3
    assert (hardware.delay_ticks, hardware.robot_gravity_compensation) == (1, True)
    assert (hardware.position_noise, hardware.velocity_noise) == (1e-5, 1e-3)
    rate, step = hardware.timing(1000.0 / 3.0)
    assert step == 0.25e-3 and rate == pytest.approx(1000.0 / 3.0, rel=1e-12), "3 ms is 12 whole steps"
    rate, _ = hardware.timing(333.3)
    assert rate == pytest.approx(1000.0 / 3.0), "333.3 Hz snaps to 12 steps of 0.25 ms"
    rate, step = Plant().timing(200.0)
    assert rate == 200.0 and step == pytest.approx(1.0 / 800.0), "the papers' plant divides the period by 4"
    changed = Plant.preset_named("hardware", delay_ticks=3)
    assert changed.delay_ticks == 3 and changed.preset == "hardware" and changed.position_noise == 1e-5


@pytest.mark.parametrize("changes, field", [
    (dict(delay_ticks=-1), "delay_ticks"), (dict(delay_ticks=1.5), "delay_ticks"),
    (dict(physics_timestep_s=float("nan")), "physics_timestep_s"), (dict(friction=[0.2]), "friction"),
    (dict(friction=[0.2, -1.0]), "friction"), (dict(drop_rate=1.0), "drop_rate"),
    (dict(refused_torque_rate=0.0), "refused_torque_rate"), (dict(position_noise=-1e-5), "position_noise"),
])
def test_bad_settings_name_the_field(changes, field):
    with pytest.raises(ag.ConfigError, match=field):
        Plant.preset_named("hardware", **changes)


def test_unknown_preset_and_setting():
    with pytest.raises(ag.ConfigError, match="preset must be one of"):
        Plant.preset_named("simulink")
    with pytest.raises(ag.ConfigError, match="unknown settings"):
        Plant.preset_named("hardware", dely_ticks=1)
    with pytest.raises(ag.ConfigError, match="control rate"):
        Plant.hardware().timing(float("inf"))


def test_robot_gravity_compensation_holds_the_arm_with_zero_command():
    rest = {}
    for compensated in (False, True):
        world = World(LWR, timestep=0.25e-3, robot_gravity_compensation=compensated)
        trace = simulate(world, Constant(np.zeros(7)), 1000.0, 0.2, POSTURE)
        rest[compensated] = np.abs(trace["q"][-1] - POSTURE).max()
        if compensated:
            gravity = ag.Robot.from_mjcf(LWR)
            gravity.update(POSTURE)
            assert np.allclose(trace["torque_joint"][0], gravity.gravity(), atol=1e-8), "the arm adds its own g(q)"
            assert np.all(trace["torque_command"] == 0.0), "the command leaving the controller is recorded apart"
    assert rest[True] < 1e-9 < 1e-3 < rest[False], "uncompensated, the arm falls"


def test_total_joint_torque_saturates_at_the_actuators_limits():
    world = World(LWR, timestep=0.25e-3, robot_gravity_compensation=True)
    limits = world.torque_limits
    trace = simulate(world, Constant(limits * 2.0), 1000.0, 0.005, POSTURE)
    assert np.all(np.abs(trace["torque_joint"]) <= limits + 1e-9)
    assert np.allclose(trace["torque_applied"][0], limits), "the command alone saturates at ctrlrange"


def test_joint_friction_dissipates():
    energies = {}
    for friction in ((0.0, 0.0), (0.2, 1.0)):
        world = World(LWR, timestep=0.25e-3, robot_gravity_compensation=True, friction=friction)
        trace = simulate(world, Constant(np.zeros(7)), 1000.0, 0.3, POSTURE, initial_dq=np.full(7, 0.5))
        energies[friction] = trace["energy_kinetic"][-1]
    assert energies[(0.2, 1.0)] < 0.5 * energies[(0.0, 0.0)]


def test_viscous_friction_is_linear_damping_only():
    plain, rubbing = World(LWR).model, World(LWR, friction=(0.3, 0.7)).model
    np.testing.assert_allclose(rubbing.dof_damping, plain.dof_damping + 0.3)
    np.testing.assert_allclose(rubbing.dof_frictionloss, plain.dof_frictionloss + 0.7)
    if hasattr(plain, "dof_dampingpoly"):  # MuJoCo 4: the higher-order coefficients stay as they were
        np.testing.assert_array_equal(rubbing.dof_dampingpoly, plain.dof_dampingpoly)


def test_true_frame_poses_are_mujocos():
    world = World(LWR)
    q = np.vstack([POSTURE, POSTURE + 0.1])
    positions, rotations = world.frame_poses("flange", q)
    data = mujoco.MjData(world.model)
    site = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE, "flange")
    for k in range(2):
        data.qpos[:] = q[k]
        mujoco.mj_forward(world.model, data)
        assert np.allclose(positions[k], data.site_xpos[site])
        assert np.allclose(rotations[k].ravel(), data.site_xmat[site])
    body_positions, _ = world.frame_poses("link4", q, offset=[0.0, 0.0, 0.1])
    assert body_positions.shape == (2, 3)
    with pytest.raises(ag.ConfigError, match="no site or body 'hand'"):
        world.frame_poses("hand", q)


def test_plant_builds_its_world_and_sensors():
    plant = Plant.preset_named("hardware", friction=[0.2, 1.0])
    world = plant.world(LWR, 1000.0 / 3.0)
    assert world.timestep == 0.25e-3 and world.robot_gravity_compensation and world.friction == (0.2, 1.0)
    sensors = plant.sensors(seed=3)
    assert sensors.delay == 1 and sensors.position_noise == 1e-5 and sensors.seed == 3
    table = plant.as_table()
    assert table["preset"] == "hardware" and table["friction"] == [0.2, 1.0]
