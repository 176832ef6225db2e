"""The simulation layer on the project's own models in real MuJoCo: the loop's rate and hold,
sensors, pushes, environments, the energy monitor, traces, and clear errors."""

import numpy as np
import pinocchio as pin
import pytest

import agonist as ag
from agonist import sim
from agonist.app.analysis import energy_balance

Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])


class Counting:
    """A controller that counts its calls and returns a torque that changes every tick."""

    def __init__(self, joints):
        self.calls, self.joints = 0, joints

    def torque(self, q, dq, force=None):
        self.calls += 1
        return np.full(self.joints, 0.1 * self.calls)


def hold_still_controller(robot):
    return ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.zeros(7), np.zeros(7)), target=Q0)],
                            gravity_compensation=True)


def test_exact_gravity_compensation_holds_the_arm_still():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    world = sim.World(ag.models.path("kuka_lwr4"))
    trace = sim.simulate(world, hold_still_controller(robot), rate=1000, duration=1.0, initial_q=Q0)
    assert np.abs(trace["q"] - Q0).max() < 1e-5
    uncompensated = sim.simulate(world, ag.Superposition([ag.JointTask(
        robot, ag.LinearImpedance(np.zeros(7), np.zeros(7)), target=Q0)]), rate=1000, duration=0.2, initial_q=Q0)
    assert np.abs(uncompensated["q"][-1] - Q0).max() > 1e-2, "without compensation the arm falls"


@pytest.mark.parametrize("rate, duration", [(1000.0, 0.25), (333.3, 0.3), (200.0, 0.5)])
def test_loop_calls_the_controller_duration_times_rate_and_holds_its_torque(rate, duration):
    inertia = 10.0
    world = sim.World(ag.models.path("rotary_bench"), timestep=1.0 / (4 * rate))
    controller = Counting(1)
    trace = sim.simulate(world, controller, rate=rate, duration=duration, initial_q=[0.0])
    assert controller.calls == round(duration * rate) == len(trace)
    torques = trace["torque_command"][:, 0]
    np.testing.assert_allclose(trace["torque_applied"][:, 0], torques)
    held = np.concatenate([[0.0], np.cumsum(torques[:-1]) / rate / inertia])  # each torque for a whole period
    np.testing.assert_allclose(trace["dq"][:, 0], held, rtol=1e-9, atol=1e-12)


TWO_SLIDERS = """
<mujoco>
  <option timestep="0.00025" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="left" pos="0 -0.5 0"><joint name="left" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/></body>
    <body name="right" pos="0 0.5 0"><joint name="right" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/></body>
  </worldbody>
  <actuator><motor joint="left"/><motor joint="right"/></actuator>
</mujoco>
"""


def test_scheduled_push_moves_the_named_body_and_no_other(tmp_path):
    path = tmp_path / "sliders.xml"
    path.write_text(TWO_SLIDERS)
    world = sim.World(path)
    push = sim.Push("left", start=0.1, duration=0.2, force=(4.0, 0.0, 0.0))

    class Idle:
        def torque(self, q, dq):
            return np.zeros(2)

    trace = sim.simulate(world, Idle(), rate=1000, duration=0.5, initial_q=[0.0, 0.0], pushes=[push])
    left, right = trace["q"][:, 0], trace["q"][:, 1]
    assert np.all(right == 0.0)
    assert np.all(left[trace["time"] <= 0.1] == 0.0)
    np.testing.assert_allclose(trace["dq"][-1, 0], 4.0 * 0.2, atol=4.0 * 0.00025)  # impulse / mass, +-1 step
    assert np.all(trace["push_force"][(trace["time"] > 0.1) & (trace["time"] < 0.3), 0] == 4.0)
    np.testing.assert_allclose(trace["work_external"][-1], 0.5 * trace["dq"][-1, 0] ** 2, rtol=1e-3)
    with pytest.raises(ag.ConfigError, match="unknown body 'middle'; bodies: world, left, right"):
        sim.simulate(world, Idle(), rate=1000, duration=0.1, initial_q=[0, 0],
                     pushes=[sim.Push("middle", 0, 1, (1, 0, 0))])


def test_sensor_delay_noise_and_drops_act_as_configured():
    rng = np.random.default_rng(0)
    truth = rng.normal(size=(4000, 3))
    delayed = sim.SensorModel(delay=3)
    out = np.array([delayed.read(q, q).q for q in truth])
    np.testing.assert_array_equal(out[3:], truth[:-3])
    np.testing.assert_array_equal(out[:3], np.repeat(truth[:1], 3, axis=0))
    noisy = sim.SensorModel(position_noise=0.01, velocity_noise=0.2, seed=5)
    samples = [noisy.read(np.zeros(3), np.zeros(3)) for _ in range(4000)]
    q_std = np.std([s.q for s in samples])
    dq_std = np.std([s.dq for s in samples])
    assert abs(q_std - 0.01) < 0.0005 and abs(dq_std - 0.2) < 0.01
    dropping = sim.SensorModel(drop_rate=0.3, seed=2)
    out = np.array([dropping.read(q, q).q for q in truth])
    held = np.all(out[1:] == out[:-1], axis=1)
    assert abs(held.mean() - 0.3) < 0.03
    assert all(any(np.array_equal(row, t) for t in truth[: i + 2]) for i, row in enumerate(out[:50]))
    with pytest.raises(ag.ConfigError, match="drop_rate"):
        sim.SensorModel(drop_rate=1.0)
    with pytest.raises(ag.ConfigError, match="delay"):
        sim.SensorModel(delay=-1)


def test_loop_delivers_delayed_readings():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    world = sim.World(ag.models.path("kuka_lwr4"))
    trace = sim.simulate(world, ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.zeros(7), np.zeros(7)),
                                                               target=Q0)]),
                         rate=1000, duration=0.1, initial_q=Q0, sensors=sim.SensorModel(delay=2))
    np.testing.assert_array_equal(trace["q_measured"][2:], trace["q"][:-2])


ROTARY = ag.Sigmoid(stiffness=100.0, linear_limit=0.1, saturation=0.11, max_force=15.0)


def rotary_run(damping, duration=20.0, rule="antagonist"):
    robot = ag.Robot.from_mjcf(ag.models.path("rotary_bench"))
    law = ag.FractalImpedance([ROTARY], rule=rule, rest_band=1e-2, damping=damping, hold_period=1e-3)
    controller = ag.Superposition([ag.JointTask(robot, law, target=[0.0])])
    world = sim.World(ag.models.path("rotary_bench"))
    return sim.simulate(world, controller, rate=1000, duration=duration, initial_q=[0.05], initial_dq=[1.5])


@pytest.mark.parametrize("rule", ["original", "antagonist"])
def test_one_dof_fic_energy_bounded_and_decaying_with_damping(rule):
    free = rotary_run(damping=0.0, rule=rule)
    total = free["energy_kinetic"] + free["energy_controller"]
    np.testing.assert_allclose(free["energy_kinetic"], 0.5 * 10.0 * free["dq"][:, 0] ** 2, rtol=1e-12)
    assert total.max() <= total[0] * 1.01 + 1e-6
    balance = energy_balance(free)
    assert balance.bounded and np.allclose(balance.total, total)
    crossings = np.count_nonzero(np.diff(np.sign(free["q"][:, 0])))
    assert crossings >= 5, "it oscillates"
    damped = rotary_run(damping=20.0, rule=rule)
    damped_total = damped["energy_kinetic"] + damped["energy_controller"]
    assert damped_total.max() <= damped_total[0] * 1.01 + 1e-6
    assert abs(damped_total[-1]) < 1e-3 * damped_total[0] < abs(total[-1]) + 1e-3 * damped_total[0]


def test_energy_monitor_agrees_with_pinocchio():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    world = sim.World(ag.models.path("kuka_lwr4"))
    trace = sim.simulate(world, ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.full(7, 20.0), np.ones(7)),
                                                               target=Q0 + 0.2)]), rate=1000, duration=0.5,
                         initial_q=Q0, initial_dq=np.full(7, 0.3))
    model = pin.buildModelFromMJCF(str(ag.models.path("kuka_lwr4")))  # Pinocchio's Python, independently
    data = model.createData()
    for k in range(0, len(trace), 50):
        q, dq = trace["q"][k], trace["dq"][k]
        robot.update(q, dq)
        kinetic = 0.5 * dq @ robot.mass_matrix() @ dq  # with the armature, as MuJoCo counts it
        potential = pin.computePotentialEnergy(model, data, q)
        assert trace["energy_kinetic"][k] == pytest.approx(kinetic, rel=1e-9, abs=1e-12)
        assert trace["energy_potential"][k] - trace["energy_potential"][0] == pytest.approx(
            potential - pin.computePotentialEnergy(model, data, trace["q"][0]), abs=1e-9)


def test_environments_welded_and_unilateral():
    def bench(environment, torque, q0=0.0, duration=3.0):
        class Constant:
            def torque(self, q, dq, force=None):
                return np.array([torque])

        world = sim.World(ag.models.path("rotary_bench"), environments=[environment])
        return sim.simulate(world, Constant(), rate=1000, duration=duration, initial_q=[q0])

    welded = bench(sim.JointSpringDamper("axis", stiffness=100.0, damping=63.2), torque=5.0, duration=4.0)
    assert welded["q"][-1, 0] == pytest.approx(0.05, abs=1e-4)
    assert welded["force_reading"][-1] == pytest.approx(5.0, abs=1e-2)
    contact = bench(sim.JointSpringDamper("axis", 500.0, 0.0, contact_angle=0.5, unilateral=True), torque=5.0,
                    duration=2.0)
    before = contact["q"][:, 0] < 0.5
    assert np.all(contact["force_reading"][before] == 0.0) and contact["force_reading"].max() > 5.0
    assert np.all(contact["force_reading"] >= 0.0), "a unilateral contact only pushes"
    with pytest.raises(ag.ConfigError, match="unknown joint 'wheel'"):
        sim.World(ag.models.path("rotary_bench"), environments=[sim.JointSpringDamper("wheel", 1.0, 0.0)])
    with pytest.raises(ag.ConfigError, match="stiffness"):
        sim.JointSpringDamper("axis", -1.0, 0.0)


def test_radial_constraint_reads_the_outward_force():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_iiwa7"))
    q = np.array([0.3, 0.5, 0.0, -1.3, 0.0, 0.9, 0.0])
    robot.update(q)
    flange = robot.frame_position("flange")
    center = flange - np.array([0.1, 0.0, 0.0])  # the flange 0.1 m outside a 0.08 m circle
    constraint = sim.RadialSpringDamper("link7", center=center, radius=0.08, stiffness=2500.0, damping=40.0,
                                        offset=robot.frame_in_joint("flange").translation)
    world = sim.World(ag.models.path("kuka_iiwa7"), environments=[constraint])
    trace = sim.simulate(world, hold_still_controller_for(robot, q), rate=1000, duration=0.01, initial_q=q)
    assert trace["force_reading"][0] == pytest.approx(2500.0 * 0.02, rel=1e-6)
    assert trace["dq"][-1] @ trace["dq"][-1] > 0, "the constraint pushes the arm"


def hold_still_controller_for(robot, q):
    return ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.zeros(7), np.zeros(7)), target=q)],
                            gravity_compensation=True)


def pushed_noisy_run(seed):
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    world = sim.World(ag.models.path("kuka_lwr4"))
    pushes = sim.random_pushes("link4", duration=0.6, seed=seed, mean_interval=0.1, start=0.0)
    controller = ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.full(7, 50.0), np.full(7, 5.0)),
                                                target=Q0)], gravity_compensation=True)
    return sim.simulate(world, controller, rate=1000, duration=0.6, initial_q=Q0,
                        sensors=sim.SensorModel(position_noise=1e-4, velocity_noise=1e-3, seed=seed), pushes=pushes)


def test_same_seed_same_trace():
    first, again, other = pushed_noisy_run(3), pushed_noisy_run(3), pushed_noisy_run(4)
    assert energy_balance(first, gravity_compensated=True).bounded, "pushes do the only work"
    assert first.columns.keys() == again.columns.keys()
    for name in first.columns:
        np.testing.assert_array_equal(first[name], again[name], err_msg=name)
    assert not np.array_equal(first["q"], other["q"])
    assert np.abs(first["push_force"]).max() > 0


def test_pushes_along_a_fixed_direction_keep_the_random_times_and_magnitudes():
    drawn = sim.random_pushes("link7", duration=5.0, seed=2, mean_interval=0.3, start=0.0)
    down = sim.random_pushes("link7", duration=5.0, seed=2, mean_interval=0.3, start=0.0, direction=[0, 0, -2.0])
    assert len(down) == len(drawn) > 5
    for random, fixed in zip(drawn, down):
        assert (fixed.start, fixed.duration) == (random.start, random.duration)
        assert np.linalg.norm(fixed.force) == pytest.approx(np.linalg.norm(random.force))
        np.testing.assert_allclose(np.asarray(fixed.force) / np.linalg.norm(fixed.force), [0.0, 0.0, -1.0])
    with pytest.raises(ag.ConfigError, match="direction must not be zero"):
        sim.random_pushes("link7", duration=1.0, seed=0, direction=[0, 0, 0])


def test_a_marker_obstacle_is_passed_through_and_its_distance_measured():
    """A box the arm's geometry starts inside of: as an obstacle it pushes the arm out; as a marker
    (collides=False) it makes no contact, and mj_geomDistance reads the links' depth in it."""
    path = ag.models.path("kuka_lwr4")
    robot = ag.Robot.from_mjcf(path)
    robot.update(Q0)
    elbow = robot.frame_placement("link4").translation
    box = {"shape": "box", "size": (0.05, 0.05, 0.05), "position": tuple(elbow), "name": "box"}
    runs = {}
    for collides in (True, False):
        world = sim.World(path, obstacles=[sim.Obstacle(**box, collides=collides)], robot_gravity_compensation=True)
        runs[collides] = world, sim.simulate(world, hold_still_controller_for(robot, Q0), 1000.0, 0.2, Q0)
    world, trace = runs[False]
    assert trace["contact_force"].max() == 0.0
    assert runs[True][1]["contact_force"].max() > 0.0
    distances = world.geom_distances("box", trace["q"])
    names = [world.model.body(world.model.geom_bodyid[g]).name for g in world.arm_collision_geoms()]
    assert distances.shape == (len(trace), len(names)) and "link4" in names
    assert distances[:, names.index("link4")].max() < 0.0, "the elbow's geometry stays inside the marker"
    assert distances[:, names.index("link0")].min() > 0.3, "the base is far from it"
    with pytest.raises(ag.ConfigError, match="unknown geom 'nose'"):
        world.geom_distances("nose", Q0)


def test_interrupted_run_keeps_what_it_finished():
    class Interrupting(Counting):
        def torque(self, q, dq, force=None):
            if self.calls == 120:
                raise KeyboardInterrupt
            return super().torque(q, dq)

    trace = sim.simulate(sim.World(ag.models.path("rotary_bench")), Interrupting(1), rate=1000, duration=1.0,
                         initial_q=[0.0])
    assert len(trace) == 120 and trace.meta["interrupted"] and trace.meta["ticks_completed"] == 120
    assert np.all(np.isfinite(trace["q"]))


def test_bad_input_is_refused_clearly():
    world = sim.World(ag.models.path("rotary_bench"))
    with pytest.raises(ag.ConfigError, match="above the physics rate"):
        sim.simulate(world, Counting(1), rate=8000, duration=1.0, initial_q=[0.0])
    with pytest.raises(ag.ConfigError, match="not a whole number of physics steps"):
        sim.simulate(world, Counting(1), rate=333.3, duration=1.0, initial_q=[0.0])
    with pytest.raises(ag.ConfigError, match=r"simulate: duration \[s\] must be finite and > 0, got 0.0"):
        sim.simulate(world, Counting(1), rate=1000, duration=0.0, initial_q=[0.0])
    with pytest.raises(ag.ConfigError, match="size entries must be finite and > 0"):
        sim.Obstacle("box", (0.1, -0.2, 0.1), (0.5, 0, 0.3))
    with pytest.raises(ag.ConfigError, match="shape must be one of"):
        sim.Obstacle("cone", (0.1,), (0.5, 0, 0.3))
    with pytest.raises(ag.ConfigError, match="does not exist"):
        sim.World("/nonexistent/arm.xml")
    with pytest.raises(ag.ConfigError, match="unknown body 'nose'"):
        world.body_id("nose")
    with pytest.raises(ag.ConfigError, match="q must have 1 entries"):
        sim.simulate(world, Counting(1), rate=1000, duration=0.1, initial_q=[0.0, 1.0])


class _AntiDamped(ag.Task):
    """A joint law that feeds the measured velocity back with the wrong sign: it injects energy."""

    def __init__(self, robot, gain: float = 2.0):
        super().__init__(robot, 1, name="anti_damped")
        self.gain = gain

    def jacobian(self):
        return np.eye(1)

    def wrench(self):
        return self.gain * self.robot.dq


def test_the_energy_monitor_says_no_to_a_law_that_injects_energy():
    robot = ag.Robot.from_mjcf(ag.models.path("rotary_bench"))
    world = sim.World(ag.models.path("rotary_bench"))
    trace = sim.simulate(world, ag.Superposition([_AntiDamped(robot)]), rate=1000, duration=2.0, initial_q=[0.0],
                         initial_dq=[0.5])
    balance = energy_balance(trace)
    assert not balance.bounded and balance.excess > 10 * balance.tolerance, (balance.excess, balance.tolerance)
    assert trace["energy_kinetic"][-1] > 2 * trace["energy_kinetic"][0], "the kinetic energy grew"
