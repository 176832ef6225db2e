"""agonist.robots.franka against franky-sim, a MuJoCo FR3 that serves libfranka's network protocol
on a loopback address, driven through pylibfranka (Franka Robotics' own binding): the FIC holds
the arm within Franka's rules as libfranka received the commands, the robot's O_T_EE is agonist's
forward kinematics of the same frame, and a server that goes away mid-run ends the run with
libfranka's error and the record kept."""

import warnings

import numpy as np
import pytest

from agonist import Controller, FractalImpedance, FrameTask, Robot, Sigmoid, Superposition, describe_arm
from agonist.errors import ConfigError, RobotError
from agonist.robots import FRANKA_RATE_HZ, FRANKA_TORQUE_RATE, FrankaLoop, FrankySim, fr3_urdf, franka_output_stage
from agonist.robots.franka_checks import MODEL_TOLERANCE, model_differences, model_mismatch
from extras import needed

#: a loop paced by franky-sim's clock: run alone (pyproject's markers)
pytestmark = pytest.mark.paced


@pytest.fixture
def server():
    needed("pylibfranka")
    needed("franky_sim")
    with FrankySim() as robot:
        yield robot


def _fr3():
    """The FR3 of franky-sim's own URDF, described for both models (its fingers locked)."""
    needed("franky_sim")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = describe_arm(fr3_urdf())
    return arm, Robot.load(arm.path)


def _holding_controller(robot, frame):
    task = FrameTask(robot, frame, FractalImpedance.pose(
        translation=Sigmoid(stiffness=1000.0, linear_limit=0.01, saturation=0.05, max_force=20.0),
        rotation=Sigmoid(stiffness=20.0, linear_limit=0.1, saturation=0.5, max_force=5.0)))
    return task, Controller(Superposition([task]), output_stage=franka_output_stage(robot))


class Held:
    """The FR3 connected with the holding controller, its target where the end-effector is plus
    ``offset`` [m]: ``arm``, ``robot``, ``task``, ``loop``, ``q0`` [rad], ``position`` and
    ``rotation`` (the target's)."""

    def __init__(self, server, offset=(0.0, 0.0, 0.0), **loop_options):
        self.arm, self.robot = _fr3()
        self.task, controller = _holding_controller(self.robot, self.arm.end_effector)
        self.loop = FrankaLoop(controller, server.address, realtime="ignore", **loop_options)
        self.q0 = np.array(self.loop.state().q)
        self.robot.update(self.q0)
        self.position = self.robot.frame_position(self.arm.end_effector) + np.asarray(offset)
        self.rotation = self.robot.frame_rotation(self.arm.end_effector).copy()
        self.task.set_target(self.position, self.rotation)


def test_the_fic_holds_the_simulated_fr3_within_frankas_rules(server):
    held = Held(server)
    robot, loop, q0 = held.robot, held.loop, held.q0
    record = loop.run(1.5).arrays()
    assert record["time"][-1] >= 1.5
    assert len(record["time"]) >= 0.9 * 1.5 * FRANKA_RATE_HZ
    torque = record["torque"]
    assert np.all(np.isfinite(torque)) and np.all(np.abs(torque) <= robot.torque_limits + 1e-9)
    step = FRANKA_TORQUE_RATE / FRANKA_RATE_HZ
    assert np.all(np.abs(torque[0]) <= step + 1e-9), "the first command starts from zero"
    assert np.all(np.abs(np.diff(torque, axis=0)) <= step + 1e-9), "1000 N m/s as libfranka received it"
    assert np.abs(record["q"] - q0).max() < 2e-3  # [rad]: held under the arm's own gravity compensation
    assert str(loop.state().robot_mode).endswith("Idle")


def _angle(first: np.ndarray, second: np.ndarray) -> float:
    """The angle between two rotations [rad], from ||R1 - R2||_2 = 2 sin(angle / 2) (well
    conditioned near zero, where arccos of the trace is not)."""
    return float(2.0 * np.arcsin(min(np.linalg.norm(first - second, ord=2) / 2.0, 1.0)))


def test_the_robots_end_effector_pose_is_agonists_kinematics_over_random_postures(server):
    """O_T_EE in every RobotState of moves to random postures is agonist's forward kinematics of
    the same frame at that state's q (to 1e-6 m and rad): frames and conventions agree. (Both
    sides read the same URDF here, so this checks frames, not the model.) Each move ends at its
    posture, within Franka's rate."""
    arm, robot = _fr3()
    loop = FrankaLoop(_holding_controller(robot, arm.end_effector)[1], server.address, realtime="ignore")
    rng = np.random.default_rng(7)
    low, high = robot.lower_limits, robot.upper_limits
    for _ in range(3):
        goal = low + (high - low) * rng.uniform(0.25, 0.75, 7)
        record = loop.move_to(goal, peak_speed_rad_s=1.0, settle_s=0.3).arrays()
        assert np.abs(record["q"][-1] - goal).max() < 0.01  # [rad]
        assert np.abs(np.diff(record["torque"], axis=0)).max() <= FRANKA_TORQUE_RATE / FRANKA_RATE_HZ + 1e-9
        for q, pose in zip(record["q"][::100], record["end_effector_pose"][::100]):
            pose = pose.reshape(4, 4).T  # libfranka's matrices are column-major
            robot.update(q)
            np.testing.assert_allclose(pose[:3, 3], robot.frame_position(arm.end_effector), atol=1e-6)
            assert _angle(pose[:3, :3], robot.frame_rotation(arm.end_effector)) < 1e-6


def test_a_move_outside_the_joint_limits_is_refused_before_it_starts(server):
    held = Held(server)
    goal = held.q0.copy()
    goal[3] = held.robot.upper_limits[3] + 0.1
    with pytest.raises(ConfigError, match=r"goal\[3\] = .* outside joint 'fr3_joint4''s limits"):
        held.loop.move_to(goal)
    assert str(held.loop.state().robot_mode).endswith("Idle"), "nothing was commanded"


def test_the_robots_model_is_compared_with_the_controllers(server):
    """load_model() against the controller's model: the FR3's own passes (franky-sim serves no
    gravity, which is said rather than compared); one whose masses are 30 % off is refused."""
    arm, robot = _fr3()
    loop = FrankaLoop(_holding_controller(robot, arm.end_effector)[1], server.address, realtime="ignore")
    differences = loop.model_differences(arm.end_effector)
    assert differences["gravity"] is None and model_mismatch(differences) == []
    heavier = robot.scaled(1.0, 1.3)
    model = loop.robot.load_model()
    wrong = model_differences(model, loop.state(), heavier, arm.end_effector)
    assert wrong["mass_matrix"] > MODEL_TOLERANCE["mass_matrix"]
    assert any(problem.startswith("mass_matrix") for problem in model_mismatch(wrong))
    longer = model_differences(model, loop.state(), robot.scaled(1.05, 1.0), arm.end_effector)
    assert longer["jacobian"] > MODEL_TOLERANCE["jacobian"]


def test_a_dry_run_computes_every_command_and_sends_zero_torque(server):
    held = Held(server, offset=(0.0, 0.0, 0.05))
    q0 = held.q0
    record = held.loop.run(0.5, dry_run=True).arrays()
    assert not record["torque"].any() and np.abs(record["computed"]).max() > 2.0
    assert np.abs(record["echoed"]).max() < 1e-6 and np.abs(record["q"] - q0).max() < 2e-3


def test_a_server_that_goes_away_ends_the_run_with_libfrankas_error_and_the_record_kept(server):
    loop = Held(server).loop

    def stop_the_server(elapsed):
        if elapsed > 0.3:
            server.stop()

    record = loop.run(5.0, before_tick=stop_the_server)
    assert record.error is not None and not record.interrupted
    with pytest.raises(RobotError, match="recovering from an error: NetworkException"):  # the server is gone
        loop.recover()
    assert 0.3 <= record.time[-1] < 5.0 and len(record.q) > 200
    assert len({len(column) for column in record.arrays().values()}) == 1, "every column ends at the same tick"


def test_write_once_passes_a_step_as_it_is(server):
    """pylibfranka's writeOnce neither limits the rate nor filters: a 3 N m step sent arrives in
    the robot's tau_J_d as a 3 N m step, so the output stage is what keeps Franka's rate."""
    pylibfranka = needed("pylibfranka")
    control, echoed = pylibfranka.Robot(server.address, pylibfranka.RealtimeConfig.kIgnore).start_torque_control(), []
    for tick in range(60):
        state, _ = control.readOnce()
        echoed.append(state.tau_J_d[6])
        command = pylibfranka.Torques([0.0] * 6 + [3.0 if tick >= 30 else 0.0])
        command.motion_finished = tick == 59
        control.writeOnce(command)
    assert np.max(np.abs(np.diff(echoed))) == pytest.approx(3.0)


#: How many ticks old a command franky-sim's tau_J_d may echo, at most.
ECHO_LAG_TICKS = 5


def test_a_target_that_jumps_reaches_the_robot_within_1000_n_m_per_s(server):
    held = Held(server)
    task, loop, start, rotation = held.task, held.loop, held.position, held.rotation

    def jump(elapsed):
        if elapsed >= 0.3:
            task.set_target(start + np.array([0.0, 0.1, 0.0]), rotation)  # 100 mm at once

    record = loop.run(1.0, before_tick=jump).arrays()
    sent, echoed = record["torque"], record["echoed"]
    assert np.abs(sent).max() > 2.0, "the jump asked for a force"
    assert np.abs(np.diff(sent, axis=0)).max() <= FRANKA_TORQUE_RATE / FRANKA_RATE_HZ + 1e-9
    # what the robot received is what was sent: each echo is one of the last few commands
    # (franky-sim's state echoes a command 0-2 ticks old; its numbers are float32)
    for tick in range(ECHO_LAG_TICKS, len(echoed)):
        window = sent[tick - ECHO_LAG_TICKS:tick]
        assert np.abs(window - echoed[tick]).max(axis=1).min() < 1e-4, tick


def test_collision_thresholds_are_set_before_the_run(server):
    held = Held(server, collision_torque_nm=[80.0] * 4 + [11.0] * 3, collision_force_n=150.0)
    assert held.loop.run(0.2).error is None


def test_a_controller_without_franka_rules_is_refused_before_connecting():
    needed("pylibfranka")
    arm, robot = _fr3()
    task = _holding_controller(robot, arm.end_effector)[0]
    with pytest.raises(ConfigError, match="output stage"):
        FrankaLoop(Controller(Superposition([task])), "127.0.0.1", realtime="ignore")
    held = _holding_controller(robot, arm.end_effector)[1]
    with pytest.raises(ConfigError, match="realtime must be one of.*'sometimes'"):
        FrankaLoop(held, "127.0.0.1", realtime="sometimes")
    with pytest.raises(ConfigError, match="together, or neither"):
        FrankaLoop(held, "127.0.0.1", realtime="ignore", collision_torque_nm=80.0)


def test_ctrl_c_presses_the_stop_the_arm_holds_its_pose_then_settles_and_the_motion_finishes(server):
    held = Held(server, offset=(0.0, 0.0, 0.05))  # the target 50 mm away: the arm moves towards it
    stage = franka_output_stage(held.robot, hold_time=0.5, settle_time=0.3)
    controller = Controller(Superposition([held.task]), output_stage=stage)
    loop = held.loop

    def interrupt(elapsed):
        if elapsed > 0.1:
            raise KeyboardInterrupt

    record = loop.run(5.0, before_tick=interrupt, controller=controller)
    torque, times = np.asarray(record.torque), np.asarray(record.time)
    flange = np.array([np.reshape(pose, (4, 4)).T[:3, 3] for pose in record.end_effector_pose])
    stopped = int(np.argmax(times > 0.1))
    assert record.interrupted and record.error is None and controller.fault_reason.name == "stop_requested"
    assert 0.1 + 0.5 + 0.3 <= times[-1] < 1.2, "held for hold_time, settled over settle_time, then finished"
    assert np.linalg.norm(flange[-1] - flange[stopped]) < 0.01, "held where it was, not at the target 50 mm away"
    assert np.abs(torque).max() > 2.0
    assert np.all(np.abs(np.diff(torque, axis=0)) <= FRANKA_TORQUE_RATE / FRANKA_RATE_HZ + 1e-9)
    assert str(loop.state().robot_mode).endswith("Idle")


def test_a_before_tick_that_returns_true_stops_as_ctrl_c_does_and_keep_bounds_the_record(server):
    held = Held(server)
    stage = franka_output_stage(held.robot, hold_time=0.3, settle_time=0.2)
    controller = Controller(Superposition([held.task]), output_stage=stage)
    seen = []

    record = held.loop.run(5.0, before_tick=lambda elapsed: elapsed > 0.1, controller=controller,
                           after_tick=lambda rows: seen.append((len(rows.time), rows.time[-1])), keep=100)
    assert not record.interrupted and record.error is None and controller.fault_reason.name == "stop_requested"
    assert 0.1 + 0.3 + 0.2 <= record.time[-1] < 1.0, "held for hold_time, settled over settle_time, then finished"
    assert len(record.time) == 100 and len(seen) > 500, "the record keeps the last 100 ticks of every one"
    assert [length for length, _ in seen[:3]] == [1, 2, 3] and seen[-1][1] == record.time[-1]
    assert np.all(np.diff(np.asarray(record.time)) > 0)
    held.loop.close()
    with pytest.raises(RobotError, match="the connection was closed"):
        held.loop.state()


def test_a_guided_task_reads_the_robots_own_force_estimate_every_tick(server):
    from agonist import Admittance

    arm, robot = _fr3()
    task = FrameTask(robot, arm.end_effector, FractalImpedance.pose(
        translation=Sigmoid(stiffness=1000.0, linear_limit=0.01, saturation=0.05, max_force=20.0),
        rotation=Sigmoid(stiffness=20.0, linear_limit=0.1, saturation=0.5, max_force=5.0)), name="hand")
    task.set_admittance(Admittance(period=1.0 / FRANKA_RATE_HZ))
    unguided, _ = _holding_controller(robot, arm.end_effector)
    loop = FrankaLoop(Controller(Superposition([task]), output_stage=franka_output_stage(robot)), server.address,
                      realtime="ignore")
    robot.update(np.array(loop.state().q))
    task.set_target(robot.frame_position(arm.end_effector), robot.frame_rotation(arm.end_effector).copy())
    with pytest.raises(ConfigError, match="admittance"):
        loop.run(0.1, guided=unguided)
    columns = loop.run(0.4, guided=task).columns()
    assert len(columns["external_force"]) == len(columns["time"]) and columns["external_force"].shape[1] == 6
    np.testing.assert_array_equal(columns["task.hand.interaction_force"], columns["external_force"][:, :3])
