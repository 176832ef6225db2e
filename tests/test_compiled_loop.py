"""The compiled simulation loop (agonist._sim) against the Python loop on the same runs: the same
trace for everything it covers (scheduled targets, sensor noise, delay and drops, pushes, an
obstacle), and simulate()'s errors and interrupt handling on it."""

import numpy as np
import pytest

import agonist as ag
from agonist import sim

Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])
RATE, DURATION = 1000.0, 0.8
TICKS = int(RATE * DURATION)


class Idle:
    """A controller that is not an agonist one (the Python loop runs it): zero torque."""

    def torque(self, q, dq):
        return np.zeros(7)


def circle_schedules(robot, ee, elbow, radius=0.04):
    """The end-effector along a circle from its start pose, the elbow held where it starts."""
    robot.update(Q0)
    start = robot.frame_placement("flange")
    angle = 2 * np.pi * np.arange(TICKS) / RATE
    offset = radius * np.stack([np.cos(angle) - 1, np.sin(angle), np.zeros_like(angle)], axis=1)
    velocity = radius * 2 * np.pi * np.stack([-np.sin(angle), np.cos(angle), np.zeros_like(angle)], axis=1)
    return [sim.TargetSchedule(ee, start.translation + offset, start.rotation, velocity, np.zeros((TICKS, 3))),
            sim.TargetSchedule(elbow, robot.frame_position("link4"))]


def circle_run(obstacles=()) -> tuple:
    """The parts of a short circle on the LWR 4+ under the EE + elbow superposition: (world,
    superposition, the targets' schedules)."""
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(ag.Sigmoid(2000, 0.01, 0.012, 60),
                                                                ag.Sigmoid(60, 0.1, 0.6, 20),
                                                                damping=[20] * 3 + [2] * 3))
    elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ag.Sigmoid(1000, 0.02, 0.022, 30), damping=10))
    world = sim.World(ag.models.path("kuka_lwr4"), obstacles=obstacles, robot_gravity_compensation=True)
    return world, ag.Superposition([ee, elbow]), circle_schedules(robot, ee, elbow)


def arm_run(loop: str, sensors=None, pushes=(), obstacles=(), output_stage=None):
    """The circle of circle_run in the loop named (through a root Controller with the output
    stage given)."""
    world, tree, schedules = circle_run(obstacles)
    options = dict(sensors=sensors, pushes=pushes)
    controller = tree if output_stage is None else ag.Controller(tree, output_stage=output_stage)
    if loop == "compiled":
        return sim.simulate(world, controller, RATE, DURATION, Q0, targets=schedules, **options)
    return sim.simulate(world, controller, RATE, DURATION, Q0,
                        before_tick=lambda k, t: [schedule(k, t) for schedule in schedules], **options)


def assert_same_trace(compiled, python):
    assert compiled.meta["loop"] == "compiled" and python.meta["loop"] == "python"
    assert list(compiled.columns) == list(python.columns)
    for name in compiled.columns:
        assert compiled[name].shape == python[name].shape, name
        if name == "work_external":  # a dot product summed in another order: the last bits
            np.testing.assert_allclose(compiled[name], python[name], rtol=1e-12, atol=1e-12)
        else:
            assert np.array_equal(compiled[name], python[name], equal_nan=True), name


def test_compiled_loop_gives_the_python_loops_trace_with_ideal_sensors():
    compiled, python = arm_run("compiled"), arm_run("python")
    assert_same_trace(compiled, python)
    assert np.ptp(compiled["task.flange.target_position"][:, 1]) > 0.05  # the targets did move


def test_compiled_loop_gives_the_python_loops_trace_with_noise_delay_drops_and_pushes():
    def sensors():
        return sim.SensorModel(position_noise=1e-4, velocity_noise=1e-2, delay=2, drop_rate=0.2, seed=3)

    pushes = [sim.Push("link4", 0.2, 0.2, (30.0, -20.0, 0.0)), sim.Push("link6", 0.5, 0.1, (0.0, 15.0, 5.0))]
    compiled, python = arm_run("compiled", sensors(), pushes), arm_run("python", sensors(), pushes)
    assert_same_trace(compiled, python)
    held = np.all(compiled["q_measured"][1:] == compiled["q_measured"][:-1], axis=1)
    assert 0.1 < held.mean() < 0.3 and np.any(compiled["push_force"] != 0)


def test_compiled_loop_gives_the_python_loops_trace_against_an_obstacle():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    robot.update(Q0)
    in_the_way = robot.frame_position("flange") + np.array([-0.04, 0.04, 0.0])
    obstacles = [sim.Obstacle("sphere", (0.03,), tuple(in_the_way), name="ball")]
    compiled, python = arm_run("compiled", obstacles=obstacles), arm_run("python", obstacles=obstacles)
    assert_same_trace(compiled, python)
    assert compiled["contact_force"].max() > 0 and np.isfinite(compiled["contact_point"]).any()


def test_compiled_run_interrupted_between_chunks_keeps_what_it_finished():
    def interrupt(done, total):
        raise KeyboardInterrupt

    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    hold = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 50.0), np.full(7, 5.0)), target=Q0)
    world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
    trace = sim.simulate(world, ag.Superposition([hold]), RATE, 2.0, Q0, progress=interrupt)
    assert trace.meta["loop"] == "compiled" and trace.meta["interrupted"]
    assert 0 < len(trace) == trace.meta["ticks_completed"] < 2000 and np.all(np.isfinite(trace["q"]))


def test_compiled_run_of_a_task_without_target_raises_config_error():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(ag.Sigmoid(1000, 0.02, 0.022, 30)))
    world = sim.World(ag.models.path("kuka_lwr4"))
    with pytest.raises(ag.ConfigError, match="no target"):
        sim.simulate(world, ag.Superposition([ee]), RATE, 0.1, Q0)


def test_target_schedules_refuse_bad_input_clearly():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(ag.Sigmoid(1000, 0.02, 0.022, 30)))
    joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 1.0), np.full(7, 0.1)), target=Q0)
    with pytest.raises(ag.ConfigError, match="position must be 3 numbers or one row of 3 per tick"):
        sim.TargetSchedule(ee, np.zeros((10, 2)))
    with pytest.raises(ag.ConfigError, match="velocity must be finite, got a non-finite entry in row 4"):
        sim.TargetSchedule(ee, velocity=np.where(np.arange(30).reshape(10, 3) == 13, np.nan, 0.0))
    with pytest.raises(ag.ConfigError, match="rotation and angular_velocity are parts of a frame task"):
        sim.TargetSchedule(joints, rotation=np.eye(3))
    with pytest.raises(ag.ConfigError, match="task must be a FrameTask or a JointTask"):
        sim.TargetSchedule("flange", np.zeros(3))
    world = sim.World(ag.models.path("kuka_lwr4"))
    with pytest.raises(ag.ConfigError, match="covers fewer than the 100 ticks"):
        sim.simulate(world, ag.Superposition([ee]), RATE, 0.1, Q0, targets=[sim.TargetSchedule(ee, np.zeros((50, 3)))])
    with pytest.raises(ag.ConfigError, match="targets must be TargetSchedule objects"):
        sim.simulate(world, ag.Superposition([ee]), RATE, 0.1, Q0, targets=[np.zeros(3)])


def test_joint_schedule_moves_a_joint_task_in_both_loops():
    def run(loop):
        robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
        joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 80.0), np.full(7, 8.0)), target=Q0)
        path = Q0 + 0.2 * np.sin(np.arange(TICKS) / RATE)[:, None] * np.eye(7)[1]
        schedule = sim.TargetSchedule(joints, path, velocity=np.gradient(path, axis=0) * RATE)
        world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
        calls = dict(targets=[schedule]) if loop == "compiled" else dict(before_tick=schedule)
        return sim.simulate(world, ag.Superposition([joints]), RATE, DURATION, Q0, **calls)

    compiled, python = run("compiled"), run("python")
    assert_same_trace(compiled, python)
    assert compiled["q"][-1, 1] - Q0[1] > 0.05


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_a_decimated_trace_is_every_nth_row_of_the_full_one(loop):
    def run(record_every):
        robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
        joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 80.0), np.full(7, 8.0)), target=Q0 + 0.1)
        world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
        extra = {} if loop == "compiled" else dict(before_tick=lambda k, t: None)
        sensors = sim.SensorModel(position_noise=1e-4, delay=1, drop_rate=0.1, seed=1)
        return sim.simulate(world, ag.Superposition([joints]), RATE, 0.3, Q0, sensors=sensors,
                            record_every=record_every, **extra)

    full, decimated = run(1), run(7)
    assert decimated.meta["loop"] == loop and len(decimated) == -(-300 // 7)
    for name in full.columns:
        assert np.array_equal(full[name][::7], decimated[name], equal_nan=True), name


def test_a_periodic_schedule_repeats_its_rows():
    def run(periodic):
        robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
        joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 80.0), np.full(7, 8.0)), target=Q0)
        period = Q0 + 0.1 * np.sin(2 * np.pi * np.arange(250) / 250)[:, None] * np.eye(7)[3]
        rows = period if periodic else np.tile(period, (4, 1))
        world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
        return sim.simulate(world, ag.Superposition([joints]), RATE, 1.0, Q0,
                            targets=[sim.TargetSchedule(joints, rows, periodic=periodic)])

    periodic, tiled = run(True), run(False)
    assert periodic.meta["loop"] == "compiled"
    for name in periodic.columns:
        assert np.array_equal(periodic[name], tiled[name], equal_nan=True), name
    schedule = sim.TargetSchedule(ag.JointTask(ag.Robot.from_mjcf(ag.models.path("kuka_lwr4")),
                                               ag.LinearImpedance(np.ones(7), np.ones(7)), target=Q0),
                                  np.zeros((3, 7)), periodic=True)
    assert schedule.rows() > 10**9
    with pytest.raises(ag.ConfigError, match=r"simulate: record_every \[ticks\] must be a whole number >= 1, got 0"):
        sim.simulate(sim.World(ag.models.path("kuka_lwr4")), Idle(), RATE, 0.1, Q0, record_every=0)


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_a_lead_in_then_a_cycle_is_its_rows_written_out(loop):
    def run(rows, **options):
        robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
        joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 80.0), np.full(7, 8.0)), target=Q0)
        schedule = sim.TargetSchedule(joints, rows, **options)
        world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
        calls = dict(targets=[schedule]) if loop == "compiled" else dict(before_tick=schedule)
        return sim.simulate(world, ag.Superposition([joints]), RATE, 1.0, Q0, **calls)

    lead = Q0 + 0.05 * np.linspace(0.0, 1.0, 100)[:, None] * np.eye(7)[3]  # a ramp into the cycle's start
    cycle = Q0 + 0.05 * np.cos(2 * np.pi * np.arange(250) / 250)[:, None] * np.eye(7)[3]
    looped = run(np.vstack([lead, cycle]), periodic=True, repeat_from=100)
    written = run(np.vstack([lead, np.tile(cycle, (4, 1))]))
    assert looped.meta["loop"] == loop
    for name in looped.columns:
        assert np.array_equal(looped[name], written[name], equal_nan=True), name
    joints = ag.JointTask(ag.Robot.from_mjcf(ag.models.path("kuka_lwr4")), ag.LinearImpedance(np.ones(7), np.ones(7)),
                          target=Q0)
    with pytest.raises(ag.ConfigError, match="repeat_from = 350 must be a row of a periodic schedule"):
        sim.TargetSchedule(joints, np.vstack([lead, cycle]), periodic=True, repeat_from=350)
    with pytest.raises(ag.ConfigError, match="repeat_from = 5 must be a row of a periodic schedule"):
        sim.TargetSchedule(joints, np.vstack([lead, cycle]), repeat_from=5)


def test_events_and_sensor_faults_act_alike_in_both_loops():
    def run(loop):
        robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
        law = ag.LinearImpedance(np.full(7, 80.0), np.full(7, 8.0))
        joints = ag.JointTask(robot, law, target=Q0 + 0.05)
        world = sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
        sensors = sim.SensorModel(position_noise=1e-4, drop_rate=0.1, seed=2, frozen_from=600, nan_ticks=(300, 5))
        events = [(0.2, lambda: joints.set_target(Q0 - 0.05)), (0.25, lambda: joints.set_target(Q0))]
        extra = {} if loop == "compiled" else dict(before_tick=lambda k, t: None)
        return sim.simulate(world, ag.Superposition([joints]), RATE, DURATION, Q0, sensors=sensors, events=events,
                            **extra)

    compiled, python = run("compiled"), run("python")
    assert_same_trace(compiled, python)
    target, measured = compiled["task.joints.target"], compiled["q_measured"]
    assert np.all(np.isnan(measured[300:305])) and np.all(np.isfinite(measured[:300]))
    assert np.all(measured[600:] == measured[599]), "frozen: the last sample again"
    assert np.allclose(target[199], Q0 + 0.05) and np.allclose(target[200:250], Q0 - 0.05)
    assert np.allclose(target[250], Q0)


def test_both_loops_number_the_readings_alike_for_the_output_stages_watchdog():
    def sensors():  # packets lost and, from tick 500, none at all: the watchdog must see the same
        return sim.SensorModel(position_noise=1e-5, velocity_noise=1e-3, delay=1, drop_rate=0.2, seed=5,
                               frozen_from=500)

    stage = ag.OutputStage(rate_hz=RATE)
    compiled = arm_run("compiled", sensors(), output_stage=stage)
    python = arm_run("python", sensors(), output_stage=stage)
    assert_same_trace(compiled, python)
    safe = compiled["output.safe_mode"].astype(bool)
    built = stage.build(ag.Robot.from_mjcf(ag.models.path("kuka_lwr4")))
    assert not safe[:500].any() and safe[500 + built.stale_ticks]
    # With no state at all the safe mode holds on the dead reckoning for reckoning_time, then
    # releases the arm to its brakes: from then on the joints do not move.
    phase = compiled["output.safe_phase"].astype(int)
    released = int(np.argmax(phase == ag.SafePhase.released.value))
    assert 500 + built.stale_ticks < released <= 500 + built.stale_ticks + built.reckoning_time * RATE + 2
    assert np.all(compiled["output.dead_reckoned"][500 + built.stale_ticks + 1:released] == 1.0)
    assert np.all(compiled["q"][released + 1:] == compiled["q"][released + 1])


def crank_run(loop: str, sensors=None, pushes=()):
    """The crank of paper 002, short: the iiwa's hand on a radial spring-damper (the world's force
    sensor), its zero-force point moving round a circle, in the loop named."""
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_iiwa7"))
    q0 = np.array([0.3, 0.5, 0.0, -1.3, 0.0, 0.9, 0.0])
    robot.update(q0)
    hand = robot.frame_position("flange")
    ee = ag.FrameTask(robot, "flange", ag.LinearImpedance(np.full(3, 1500.0), np.full(3, 40.0)), axes=("x", "y", "z"))
    joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 10.0), np.full(7, 2.0)), target=q0)
    centre = hand - np.array([0.1, 0.0, 0.0])
    constraint = sim.RadialSpringDamper("link7", centre, radius=0.08, stiffness=2500.0, damping=40.0,
                                        offset=robot.frame_in_joint("flange").translation)
    world = sim.World(ag.models.path("kuka_iiwa7"), environments=[constraint])
    angle = 2 * np.pi * np.arange(TICKS) / RATE
    circle = sim.TargetSchedule(ee, centre + 0.1 * np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1))
    controller = ag.Superposition([ee, joints], gravity_compensation=True)
    calls = dict(targets=[circle]) if loop == "compiled" else dict(before_tick=circle)
    return sim.simulate(world, controller, RATE, DURATION, q0, sensors=sensors, pushes=pushes, **calls)


def test_compiled_loop_gives_the_python_loops_trace_on_the_crank_with_its_force_sensor():
    def sensors():
        return sim.SensorModel(position_noise=2e-5, velocity_noise=2e-3, force_noise=0.5, delay=1, drop_rate=0.1,
                               seed=4, nan_ticks=(500, 3))

    pushes = [sim.Push("link5", 0.3, 0.1, (0.0, 20.0, 0.0))]
    compiled, python = crank_run("compiled", sensors(), pushes), crank_run("python", sensors(), pushes)
    assert_same_trace(compiled, python)
    reading, measured = compiled["force_reading"], compiled["force_measured"]
    assert reading.max() > 20.0, "the constraint held the hand"
    assert np.all(np.isnan(measured[500:503])) and np.isfinite(measured[:500]).all()
    fresh = np.isfinite(measured) & (np.diff(compiled["q_measured"][:, 0], prepend=np.nan) != 0)
    assert 0.3 < np.std((measured - np.roll(reading, 1))[fresh][1:]) < 0.7, "the force noise, a tick late"
    assert compiled["work_external"][-1] != 0.0


def test_compiled_loop_gives_the_python_loops_trace_under_force_feedback_on_a_spring_damper():
    def run(loop):
        robot = ag.Robot.from_mjcf(ag.models.path("rotary_bench"))
        task = ag.JointTask(robot, ag.FractalImpedance([ag.Sigmoid(100.0, 0.1, 0.11, 15.0)], rule="antagonist"),
                            target=[0.0], name="axis")
        controller = ag.ForceFeedback(task, 5.0, sigma=0.01, control_period=1.0 / RATE)
        world = sim.World(ag.models.path("rotary_bench"), environments=[sim.JointSpringDamper("axis", 100.0, 189.7)])
        extra = {} if loop == "compiled" else dict(before_tick=lambda k, t: None)
        return sim.simulate(world, controller, RATE, 2.0, [0.0], sensors=sim.SensorModel(force_noise=0.01, seed=1),
                            **extra)

    compiled, python = run("compiled"), run("python")
    assert_same_trace(compiled, python)
    assert compiled["force_reading"][-200:].mean() == pytest.approx(5.0, abs=0.5), "the force fed back"


def test_an_environment_written_in_python_runs_in_the_python_loop():
    class Spring(sim.Environment):
        def bind(self, model):
            self.dof = 0

        def apply(self, model, data):
            data.qfrc_applied[self.dof] -= 5.0 * data.qpos[self.dof]

    robot = ag.Robot.from_mjcf(ag.models.path("rotary_bench"))
    hold = ag.JointTask(robot, ag.LinearImpedance([1.0], [0.5]), target=[0.0])
    world = sim.World(ag.models.path("rotary_bench"), environments=[Spring()])
    trace = sim.simulate(world, ag.Superposition([hold]), RATE, 0.5, [0.4])
    assert trace.meta["loop"] == "python" and abs(trace["q"][-1, 0]) < 0.4
    with pytest.raises(NotImplementedError, match="Environment.apply"):
        sim.Environment().apply(world.model, world.data)
