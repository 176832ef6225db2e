"""The barrier's margin against a push (agonist.design.zone_margin): the stopping depth is where the
net work of the barrier against the push takes the entry energy, a push stronger than the
barrier is refused, the margin needed grows with the entry speed, and on the LWR 4+ in MuJoCo a
link pushed into a box from rest stops within the derived depth: outside the box where the
derivation holds, inside it where the push beats F_max."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import agonist as ag
from agonist import sim
from agonist.control import zones
from agonist.design.dynamics import effective_masses
from agonist.design.zone_margin import barrier_margin, required_margin, stopping_depth

Q0 = np.array([0.0, -0.504214054, 0.0, 1.29267212, 0.0, -0.995640629, 0.0])
DOWN = [0.0, 0.0, -1.0]


def net_work(depth: float, push: float, max_force: float, stiffness: float) -> float:
    """integral_0^depth (min(k s, F_max) - P) ds, by quadrature."""
    return quad(lambda s: min(stiffness * s, max_force) - push, 0.0, depth, points=[max_force / stiffness])[0]


@pytest.mark.parametrize("energy, push, max_force, stiffness", [(2.0, 30.0, 200.0, 4000.0), (0.5, 10.0, 40.0, 4000.0),
                                                                 (0.0, 20.0, 100.0, 2000.0), (3.0, 0.0, 80.0, 500.0)])
def test_the_stopping_depth_is_where_the_net_work_takes_the_entry_energy(energy, push, max_force, stiffness):
    depth = stopping_depth(energy, push, max_force, stiffness)
    assert net_work(depth, push, max_force, stiffness) == pytest.approx(energy, abs=1e-9)
    assert depth >= push / stiffness, "it stops past the depth where the barrier balances the push"


def test_with_the_default_stiffness_the_margin_needs_twice_the_push():
    energy, push = 2.0, 30.0
    for max_force in (61.0, 100.0, 300.0):
        delta = required_margin(energy, push, max_force)
        assert net_work(delta, push, max_force, max_force / delta) == pytest.approx(energy, rel=1e-9)
    assert required_margin(energy, push, 2 * push) == math.inf
    assert stopping_depth(energy, push, 0.9 * push, 1000.0) == math.inf


def _margin(robot, **options):
    world = sim.World(ag.models.path("kuka_lwr4"))
    settings = {"push_force": 30.0, "push_duration": 0.1, "margin": 0.05, "max_force": 200.0, **options}
    postures, speeds = np.stack([Q0, Q0 + 0.1]), np.stack([np.zeros(7), np.full(7, 0.3)])
    return barrier_margin(robot, "link7", world.model.body("link7").ipos, DOWN, postures, speeds, **settings)


def test_a_push_stronger_than_the_barrier_is_refused():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    held = _margin(robot)
    assert held.holds and held.problem() is None
    beaten = _margin(robot, push_force=60.0, max_force=50.0)
    assert not beaten.holds and "does not exceed the push" in beaten.problem()
    short = _margin(robot, margin=0.01)
    assert not short.holds and "needs delta >=" in short.problem()
    assert "Verdict: holds" in held.lines()[-1]


def test_the_margin_grows_with_the_entry_speed():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    found = [_margin(robot, push_duration=tau) for tau in (0.0, 0.05, 0.1, 0.2)]
    speeds = [margin.entry_speed_m_per_s for margin in found]
    assert speeds == sorted(speeds) and speeds[0] < speeds[-1]
    assert [m.required_margin_m for m in found] == sorted(m.required_margin_m for m in found)
    for margin in found:
        assert margin.entry_energy_j == pytest.approx(0.5 * margin.effective_mass_kg * margin.entry_speed_m_per_s**2)
        assert margin.entry_speed_m_per_s == pytest.approx(
            margin.path_speed_m_per_s + margin.push_force_n * margin.push_duration_s / margin.effective_mass_kg)
    robot.update(Q0)
    world = sim.World(ag.models.path("kuka_lwr4"))
    row = np.array(DOWN) @ robot.frame_jacobian("link7", world.model.body("link7").ipos)[:3]
    mass = effective_masses(row[None], robot.mass_matrix())[0]
    assert min(found[0].effective_mass_range_kg) <= mass <= max(found[0].effective_mass_range_kg)


def _pushed_into_a_box(push: float, max_force: float, margin: float, gap: float) -> tuple:
    """The LWR 4+ (its own gravity compensation) under the barrier alone, link7 pushed down from rest
    with a constant ``push`` towards a box whose top is ``margin + gap`` below link7's geometry:
    (the links' smallest true distance to the box per tick [m], the derived stopping depth)."""
    path = ag.models.path("kuka_lwr4")
    robot = ag.Robot.from_mjcf(path)
    robot.update(Q0)
    frame = robot.frame_placement("link7").translation
    half = np.array([0.15, 0.15, 0.05])
    probe = sim.World(path, obstacles=[sim.Obstacle("box", half, frame - [0, 0, 1.0], name="probe", collides=False)])
    link7 = [probe.model.body(probe.model.geom_bodyid[g]).name for g in probe.arm_collision_geoms()].index("link7")
    below = 1.0 - half[2] - probe.geom_distances("probe", Q0)[0, link7]  # how far link7's geometry reaches below it
    centre = frame - np.array([0.0, 0.0, below + margin + gap + half[2]])
    world = sim.World(path, obstacles=[sim.Obstacle("box", half, centre, name="box", collides=False)],
                      robot_gravity_compensation=True)
    barrier = ag.ZoneBarrier(robot, sim.fit_capsules(world), [zones.box(centre, half)], margin=margin,
                             max_force=max_force)
    trace = sim.simulate(world, ag.Superposition([barrier]), 1000.0, 1.5, Q0,
                         pushes=[sim.Push("link7", 0.0, 1.5, (0.0, 0.0, -push))])
    distance = world.geom_distances("box", trace["q"]).min(axis=1)
    assert distance[0] == pytest.approx(margin + gap, abs=1e-6)
    # From rest, the push alone does work on the way to the margin: E = P gap.
    return distance, stopping_depth(push * gap, push, max_force, max_force / margin)


def test_a_link_pushed_towards_a_box_stops_within_the_derived_depth_in_mujoco():
    distance, depth = _pushed_into_a_box(push=30.0, max_force=100.0, margin=0.05, gap=0.03)
    assert depth < 0.05, "the derivation holds"
    assert distance.min() > 0.0, "the link stays out of the box"
    assert 0.05 - distance.min() <= depth, "no deeper into the margin than derived"


def test_a_push_stronger_than_f_max_drives_the_link_into_the_box_in_mujoco():
    distance, depth = _pushed_into_a_box(push=30.0, max_force=25.0, margin=0.05, gap=0.03)
    assert depth == math.inf
    assert distance.min() < 0.0
