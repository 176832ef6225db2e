"""Placing paper 000's paths on any arm: the reach, the found nominal postures and the placed
figure-of-8 and line, checked against MuJoCo's own kinematics of the same file."""

import numpy as np
import pytest

from agonist import Robot, models
from agonist.errors import ConfigError
from agonist.planning import FigureEight, Line, PosturalOptimizer
from agonist.planning.placement import (
    WORKING_DISTANCE,
    find_nominal_postures,
    paper_reach,
    place,
    reach,
)
from agonist.sim import World


@pytest.mark.parametrize("name", ["kuka_lwr4", "kuka_iiwa7"])
def test_reach_is_the_chain_of_joint_anchors_in_mujoco(name):
    """The reach: the summed distances between the anchors of joints 2..7 and the flange at the
    zero posture, here taken from MuJoCo's kinematics of the same file."""
    world = World(models.path(name))
    world.reset(np.zeros(7))
    anchors = [world.data.xanchor[j] for j in range(1, 7)]
    flange = world.frame_poses("flange", np.zeros((1, 7)))[0][0]
    expected = sum(np.linalg.norm(b - a) for a, b in zip(anchors, anchors[1:] + [flange]))
    assert reach(Robot.from_mjcf(models.path(name)), "flange") == pytest.approx(expected, rel=1e-12)


def test_found_postures_are_ranked_inside_the_limits_and_in_front():
    robot = Robot.from_mjcf(models.path("kuka_iiwa7"))
    found = find_nominal_postures(robot, "flange", count=4, candidates=500, seed=2)
    assert len(found) == 4
    assert [p.score for p in found] == sorted((p.score for p in found), reverse=True)
    for posture in found:
        assert np.all(posture.q >= robot.lower_limits) and np.all(posture.q <= robot.upper_limits)
        robot.update(posture.q)
        np.testing.assert_allclose(robot.frame_position("flange"), posture.position, atol=1e-12)
    best = found[0]
    assert best.position[0] > 0.5 * WORKING_DISTANCE * best.reach  # in front of the base
    again = find_nominal_postures(robot, "flange", count=4, candidates=500, seed=2)
    np.testing.assert_array_equal(again[0].q, best.q)
    with pytest.raises(ConfigError, match="count = 0"):
        find_nominal_postures(robot, "flange", count=0)


def test_the_placed_paths_keep_paper_000s_shape_at_the_arms_scale():
    robot = Robot.from_mjcf(models.path("kuka_iiwa7"))
    nominal = find_nominal_postures(robot, "flange", count=1, candidates=300)[0]
    placed = place(robot, "flange", nominal.q)
    np.testing.assert_allclose(placed.centre, nominal.position, atol=1e-12)
    np.testing.assert_allclose(placed.rotation, nominal.rotation, atol=1e-12)
    assert placed.scale == min(1.0, nominal.reach / paper_reach())
    half = place(robot, "flange", nominal.q, centre=[0.5, 0.0, 0.4], scale=0.5)
    eight, line = half.figure_eight(), half.line()
    assert eight.amplitude_z == 0.5 * FigureEight().amplitude_z and eight.amplitude_y == 0.5 * FigureEight().amplitude_y
    assert line.stroke == 0.5 * Line().stroke
    positions = eight.sample(np.linspace(0, eight.period, 400, endpoint=False))[0]
    np.testing.assert_allclose(positions.mean(axis=0), [0.5, 0.0, 0.4], atol=1e-12)
    np.testing.assert_allclose(np.ptp(positions, axis=0), [0.0, 2 * eight.amplitude_y, 2 * eight.amplitude_z],
                               rtol=1e-3)
    with pytest.raises(ConfigError, match="scale must be finite and > 0"):
        place(robot, "flange", nominal.q, scale=0.0)


def test_the_best_posture_tracks_the_placed_eight():
    """The posture optimiser follows the placed 8 from the found posture: the flange stays on the
    path within the optimiser's tolerance (MuJoCo's FK of the planned q)."""
    path = models.path("kuka_iiwa7")
    robot = Robot.from_mjcf(path)
    nominal = find_nominal_postures(robot, "flange", count=1)[0]
    eight = place(robot, "flange", nominal.q).figure_eight()
    times = np.arange(0, eight.period, 0.01)
    track = PosturalOptimizer(robot, "flange", nominal=nominal.q).track(eight, times, q_start=nominal.q)
    truth = World(path).frame_poses("flange", track.q)[0]
    assert np.linalg.norm(truth - eight.sample(times)[0], axis=1).max() < 1e-3
