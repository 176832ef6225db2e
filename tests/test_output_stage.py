"""The output stage and the joint-limit barrier through the Python API, on the project's LWR 4+
model: commands within the torque and rate limits, the safe mode and its latch, the watchdog, the
counts and statuses, and a barrier that is zero away from the limits, pushes away from them, stores
the integral of its torque and only takes energy out."""

import math

import numpy as np
import pytest

import agonist as ag
from agonist.arm import models

EE_TRANSLATION = ag.Sigmoid(5000, 0.005, 0.006, 150)
EE_ROTATION = ag.Sigmoid(100, 0.057, 0.63, 100)
Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
RATE_HZ = 1000.0


@pytest.fixture
def robot():
    return ag.Robot.from_mjcf(models.path("kuka_lwr4"))


def pose_tree(robot, offset=(0.0, 0.0, 0.0)):
    robot.update(Q0)
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(EE_TRANSLATION, EE_ROTATION))
    placement = robot.frame_placement("flange")
    ee.set_target(placement.translation + np.asarray(offset), placement.rotation)
    joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 10.0), np.full(7, 1.0)), target=Q0)
    return ag.Superposition([ee, joints], gravity_compensation=True)


def test_bad_options_are_refused_naming_the_field(robot):
    for rate in (0, -5, math.inf, math.nan, "abc", True):
        with pytest.raises(ag.ConfigError, match="rate_hz"):
            ag.OutputStage(rate_hz=rate)
    for ticks in (0, -1, 2.5, True):
        with pytest.raises(ag.ConfigError, match="stale_ticks"):
            ag.OutputStage(rate_hz=RATE_HZ, stale_ticks=ticks)
    with pytest.raises(ag.ConfigError, match=r"max_torque_rate \[N m/s\] must be finite and > 0, got -1"):
        ag.OutputStage(rate_hz=RATE_HZ, max_torque_rate=-1)
    for field in ("max_torque_rate", "stall_error", "stall_speed", "stall_time", "hold_time", "settle_time"):
        with pytest.raises(ag.ConfigError, match=field):
            ag.OutputStage(rate_hz=RATE_HZ, **{field: "abc"})
    with pytest.raises(ag.ConfigError, match="stall_time"):
        ag.OutputStage(rate_hz=RATE_HZ, stall_time=0.0)
    with pytest.raises(ag.ConfigError, match=r"settle_time \[s\] must be finite and > 0"):
        ag.OutputStage(rate_hz=RATE_HZ, settle_time=0.0)
    with pytest.raises(ag.ConfigError, match=r"hold_stiffness\[1\] \[N m/rad\]"):
        ag.OutputStage(rate_hz=RATE_HZ, hold_stiffness=[1, -1, 1, 1, 1, 1, 1])
    with pytest.raises(ag.ConfigError, match="interface_compensates_gravity"):
        ag.OutputStage(rate_hz=RATE_HZ, interface_compensates_gravity="yes")
    with pytest.raises(ag.ConfigError, match=r"safe_damping"):
        ag.OutputStage(rate_hz=RATE_HZ, safe_damping=["x"])
    with pytest.raises(ag.ConfigError, match=r"safe_damping \[N m s/rad\] must have 7 entries"):
        ag.Controller(pose_tree(robot), output_stage=ag.OutputStage(rate_hz=RATE_HZ, safe_damping=[1.0, 2.0]))
    with pytest.raises(ag.ConfigError, match=r"torque_limits\[2\]"):
        ag.OutputStage(rate_hz=RATE_HZ, torque_limits=[1, 1, -1, 1, 1, 1, 1])
    with pytest.raises(ag.ConfigError, match="torque_limits must have 7 entries"):
        ag.Controller(pose_tree(robot), output_stage=ag.OutputStage(rate_hz=RATE_HZ, torque_limits=[1, 2]))
    with pytest.raises(ag.ConfigError, match="output_stage must be an OutputStage"):
        ag.Controller(pose_tree(robot), output_stage="yes")


def test_defaults_come_from_the_robot(robot):
    stage = ag.OutputStage(rate_hz=333.0).build(robot)
    np.testing.assert_array_equal(stage.torque_limits, robot.torque_limits)
    np.testing.assert_allclose(stage.safe_damping, 0.1 * robot.torque_limits)
    assert stage.stale_ticks >= 10 and stage.stale_ticks / 333.0 >= 0.010
    assert stage.max_step == pytest.approx(1000.0 / 333.0)


def test_commands_stay_within_the_limits_and_equal_the_composition_when_idle(robot):
    plain_robot = robot.copy()
    # the state is dictated, not physical, so the law may fight the rate limit for long: not a fault here
    staged = ag.Controller(pose_tree(robot), output_stage=ag.OutputStage(rate_hz=RATE_HZ, sustained_limit_share=1.0))
    plain = ag.Controller(pose_tree(plain_robot))
    rng = np.random.default_rng(4)
    previous = np.zeros(7)
    step = 1000.0 / RATE_HZ
    for k in range(1, 600):
        q = Q0 + 0.05 * np.sin(0.01 * k + np.arange(7)) + rng.normal(scale=1e-5, size=7)
        dq = 0.5 * np.cos(0.01 * k + np.arange(7)) + rng.normal(scale=1e-3, size=7)
        composed = plain.torque(q, dq, sequence=k)
        tau = staged.torque(q, dq, sequence=k)
        assert np.all(np.isfinite(tau))
        assert np.all(np.abs(tau) <= robot.torque_limits)
        assert np.max(np.abs(tau - previous)) <= step * (1 + 1e-12)
        if not staged.status["limiter_active"]:
            np.testing.assert_allclose(tau, composed, rtol=1e-12, atol=1e-12)
        previous = tau
    counts = staged.output_stage_counts
    assert counts["ticks"] == 599 and counts["safe_mode"] == 0 and counts["rate_limited"] > 0
    assert staged.fault_reason == ag.FaultReason.none
    assert plain.output_stage_counts is None and plain.status is None


def test_a_non_finite_state_is_held_on_the_dead_reckoning_then_released_and_latched_until_reset(robot):
    stage = ag.OutputStage(rate_hz=RATE_HZ)
    controller = ag.Controller(pose_tree(robot), output_stage=stage)
    for k in range(1, 200):
        held = controller.torque(Q0, np.zeros(7), sequence=k)
    bad = Q0.copy()
    bad[2] = np.nan
    reckoning = round(stage.reckoning_time * RATE_HZ)
    commands = []
    for k in range(reckoning):
        commands.append(controller.torque(bad, np.zeros(7), sequence=200 + k))
        telemetry = controller.telemetry()
        assert telemetry["output.dead_reckoned"] and telemetry["output.safe_mode"]
        assert controller.safe_phase == ag.SafePhase.hold
    assert controller.fault_reason == ag.FaultReason.non_finite_input
    # At rest on its targets the arm's command is g(q): the model's forward dynamics keep the
    # estimate there, so the hold commands what held the arm before the fault.
    np.testing.assert_allclose(np.array(commands), np.tile(held, (reckoning, 1)), atol=1e-6 * np.max(np.abs(held)))
    magnitudes = [np.max(np.abs(controller.torque(bad, np.zeros(7), sequence=300 + k))) for k in range(150)]
    assert controller.safe_phase == ag.SafePhase.released, "no measurement for reckoning_time: to the brakes"
    assert np.all(np.diff(magnitudes) <= 1e-12) and magnitudes[-1] == 0.0
    controller.torque(Q0, np.zeros(7), sequence=1000)
    assert controller.fault_reason == ag.FaultReason.non_finite_input, "latched"
    assert controller.safe_phase == ag.SafePhase.released, "a measurement does not take the arm back"
    controller.reset()
    controller.torque(Q0, np.zeros(7), sequence=1001)
    assert controller.fault_reason == ag.FaultReason.none
    assert controller.output_stage_counts["non_finite"] == reckoning + 150


def test_the_stop_button_holds_the_pose_until_reset(robot):
    controller = ag.Controller(pose_tree(robot), output_stage=ag.OutputStage(rate_hz=RATE_HZ))
    for k in range(1, 200):
        controller.torque(Q0, np.zeros(7), sequence=k)
    controller.stop()
    assert controller.fault_reason == ag.FaultReason.stop_requested
    q = Q0 + 0.01
    for k in range(200, 220):  # the rate limit lets the hold's torque rise by 1 N m a tick
        tau = controller.torque(q, np.zeros(7), sequence=k)
    stage = ag.OutputStage(rate_hz=RATE_HZ).build(robot)
    robot.update(q)
    np.testing.assert_allclose(tau, robot.gravity() + stage.hold_stiffness * (Q0 - q), atol=1e-9)
    assert controller.safe_phase == ag.SafePhase.hold
    controller.reset()
    controller.torque(Q0, np.zeros(7), sequence=221)
    assert controller.fault_reason == ag.FaultReason.none and controller.safe_phase == ag.SafePhase.none


class BrokenTask(ag.Task):
    """A task whose law gives a non-finite wrench from the start."""

    def jacobian(self):
        return np.eye(self.rows, self.robot.nv)

    def wrench(self):
        return np.full(self.rows, np.nan)


def test_a_law_fault_gives_damping_and_gravity(robot):
    tree = ag.Superposition([BrokenTask(robot, 3)], gravity_compensation=True)
    stage = ag.OutputStage(rate_hz=RATE_HZ, hold_time=0.05, settle_time=0.05)
    controller = ag.Controller(tree, output_stage=stage)
    dq = np.array([0.05, -0.1, 0.2, 0.0, -0.3, 0.1, 0.4])
    for k in range(1, 200):
        tau = controller.torque(Q0, dq, sequence=k)
    assert controller.fault_reason == ag.FaultReason.law_fault
    robot.update(Q0, dq)
    damping = stage.build(robot).safe_damping
    np.testing.assert_allclose(tau, robot.gravity() - damping * dq, atol=1e-9)
    assert (tau - robot.gravity()) @ dq <= 0.0, "the damping's power"


def test_the_watchdog_trips_on_a_frozen_sequence(robot):
    stage = ag.OutputStage(rate_hz=RATE_HZ)
    controller = ag.Controller(pose_tree(robot), output_stage=stage)
    stale_ticks = stage.build(robot).stale_ticks
    rng = np.random.default_rng(0)
    sequence = 0
    for _ in range(3000):
        sequence += rng.random() > 0.2
        controller.torque(Q0, np.zeros(7), sequence=sequence)
    assert controller.fault_reason == ag.FaultReason.none, "20 % loss rides through"
    for _ in range(stale_ticks):
        controller.torque(Q0, np.zeros(7), sequence=sequence)
    assert controller.fault_reason == ag.FaultReason.stale_state
    assert controller.output_stage_counts["stale"] >= 1


def test_stalled_is_a_warning(robot):
    controller = ag.Controller(pose_tree(robot, offset=(0.1, 0.0, 0.0)), output_stage=ag.OutputStage(rate_hz=RATE_HZ))
    ticks = math.ceil(0.5 * RATE_HZ)
    flags = []
    for k in range(1, ticks + 1):
        controller.torque(Q0, np.zeros(7), sequence=k)
        flags.append(controller.status["stalled"])
    assert flags[-1] and not any(flags[:-1])
    assert controller.telemetry()["output.stalled"]
    assert controller.fault_reason == ag.FaultReason.none


def test_standalone_stage_rate_limits_a_step(robot):
    stage = ag.OutputStage(rate_hz=RATE_HZ).build(robot)
    zero = np.zeros(7)
    step = np.full(7, 30.0)
    commands = np.array([stage.apply(step, zero, k, zero) for k in range(1, 40)])
    assert np.max(np.abs(np.diff(commands, axis=0))) <= stage.max_step * (1 + 1e-12)
    np.testing.assert_allclose(commands[-1], step)
    assert stage.counts.rate_limited == 29


# The joint-limit barrier.

def barrier_torque(robot, barrier, q, dq=None):
    robot.update(q, np.zeros(robot.nv) if dq is None else dq)
    return barrier.torque()


def test_barrier_is_zero_away_from_the_limits_and_pushes_away_from_them(robot):
    barrier = ag.JointLimitBarrier(robot)
    np.testing.assert_array_equal(barrier_torque(robot, barrier, Q0, np.ones(7)), 0.0)
    assert barrier.stored_energy == 0.0
    for joint in range(7):
        for side, sign in ((robot.lower_limits, 1.0), (robot.upper_limits, -1.0)):
            q = Q0.copy()
            q[joint] = side[joint]
            tau = barrier_torque(robot, barrier, q)
            assert tau[joint] == pytest.approx(sign * 0.2 * robot.torque_limits[joint])
            assert np.count_nonzero(tau) == 1
    assert barrier.telemetry()["active"].sum() == 1


def test_barrier_energy_is_the_integral_of_its_torque(robot):
    barrier = ag.JointLimitBarrier(robot, margin=0.2, stiffness=300.0)
    h = 1e-6
    for depth in (0.01, 0.1, 0.19, 0.25):
        q = Q0.copy()
        q[3] = robot.upper_limits[3] - 0.2 + depth
        tau = barrier_torque(robot, barrier, q)[3]
        energies = []
        for shift in (h, -h):
            shifted = q.copy()
            shifted[3] += shift
            barrier_torque(robot, barrier, shifted)
            energies.append(barrier.stored_energy)
        assert tau == pytest.approx(-(energies[0] - energies[1]) / (2 * h), rel=1e-6)


def test_barrier_is_passive_in_a_simulated_approach(robot):
    """The arm with gravity off and the barrier alone, moving joints 2 and 4 into their limits:
    M ddq + C dq = tau (semi-implicit Euler at 0.1 ms); kinetic energy + V only decreases."""
    barrier = ag.JointLimitBarrier(robot)
    q = Q0.copy()
    q[1] = robot.upper_limits[1] - 0.12
    q[3] = robot.lower_limits[3] + 0.12
    dq = np.zeros(7)
    dq[1], dq[3] = 1.0, -1.0
    dt = 1e-4
    energies = []
    for _ in range(3000):
        robot.update(q, dq)
        tau = barrier.torque()
        mass = robot.mass_matrix()
        energies.append(0.5 * dq @ mass @ dq + barrier.stored_energy)
        coriolis = robot.nonlinear_effects() - robot.gravity()
        dq = dq + dt * np.linalg.solve(mass, tau - coriolis)
        q = q + dt * dq
    assert max(energies) <= energies[0] * (1 + 1e-3)
    assert energies[-1] < 0.9 * energies[0], "the damper took energy out"
    assert q[1] < robot.upper_limits[1] and q[3] > robot.lower_limits[3], "turned back before the limits"


def test_barrier_composes_and_refuses_bad_parameters(robot):
    barrier = ag.JointLimitBarrier(robot)
    controller = ag.Controller(ag.Superposition([pose_tree(robot), barrier]))
    q = Q0.copy()
    q[5] = robot.upper_limits[5] - 0.05
    assert np.all(np.isfinite(controller.torque(q, np.zeros(7))))
    assert controller.telemetry()["task.joint_limits.energy"] > 0
    for margin in (0, -0.1, math.nan, 10.0):
        with pytest.raises(ag.ConfigError, match="margin"):
            ag.JointLimitBarrier(robot, margin=margin)
    with pytest.raises(ag.ConfigError, match="stiffness must have 7 entries"):
        ag.JointLimitBarrier(robot, stiffness=[1, 2])
    with pytest.raises(ag.ConfigError, match=r"damping\[0\]"):
        ag.JointLimitBarrier(robot, damping=-1.0)
    with pytest.raises(ag.ConfigError, match="stiffness"):
        ag.JointLimitBarrier(robot, stiffness="abc")
