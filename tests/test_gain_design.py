"""FIC gains designed for an arm and a rate (agonist.design.gain_design), re-checked here
independently on the project's Kuka models and, when the example-robot-data wheel is installed,
the Panda URDF: the torque budget holds and binds, K_0 follows the bandwidth, every slope meets
the sampled-data law's bound (and that law keeps the profiles), bad input is refused."""

import json
import math
import pathlib
import sys

import numpy as np
import pytest

import agonist as ag
from agonist.control import GainDesign, design_gains
from agonist.design.gain_design import profile_parameters
from agonist.design.sampled_data import SampledDataLaw, apply_sampled_data_law
from agonist.planning import LWR4_FIGURE_EIGHT_POSTURE
from extras import arm_file

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

KUKAS = {"kuka_lwr4": ("flange", "link4"), "kuka_iiwa7": ("flange", "link4"), "kuka_iiwa14": ("flange", "link4")}
ROWS = {"end_effector.translation": ("end_effector", slice(0, 3)),
        "end_effector.rotation": ("end_effector", slice(3, 6)), "elbow.translation": ("elbow", slice(0, 3))}


def panda_urdf() -> pathlib.Path:
    return arm_file("panda")


def inner_postures(robot, count, seed=0):
    """``count`` random postures in the middle half of every joint's range."""
    low, high = robot.lower_limits, robot.upper_limits
    return low + (high - low) * (0.25 + 0.5 * np.random.default_rng(seed).random((count, robot.nq)))


def kuka(name="kuka_lwr4"):
    robot = ag.Robot.from_mjcf(ag.models.path(name))
    postures = np.vstack([LWR4_FIGURE_EIGHT_POSTURE, inner_postures(robot, 3)]) if name == "kuka_lwr4" \
        else inner_postures(robot, 4)
    return robot, postures


def task_jacobians(robot, design: GainDesign, q):
    robot.update(q)
    frames = {"end_effector": design.end_effector, "elbow": design.elbow}
    return {kind.name: robot.frame_jacobian(frames[ROWS[kind.name][0]])[ROWS[kind.name][1]] for kind in design.kinds}


def effective_masses(robot, design: GainDesign, postures, joints=None):
    """1 / diag(J M^-1 J^T) per kind and axis, smallest over the postures (on ``joints`` only)."""
    joints = np.arange(robot.nv) if joints is None else np.asarray(joints)
    masses = {}
    for q in postures:
        jacobians = task_jacobians(robot, design, q)
        inverse = np.linalg.inv(robot.mass_matrix()[np.ix_(joints, joints)])
        for name, jacobian in jacobians.items():
            j = jacobian[:, joints]
            masses[name] = np.minimum(masses.get(name, np.inf), 1.0 / np.diag(j @ inverse @ j.T))
    return masses


def worst_shares(robot, design: GainDesign, postures):
    """sum_k |J_kj| F_max(k) / tau_max_j for every posture and joint."""
    shares = []
    for q in postures:
        torque = sum(np.abs(jacobian).T @ np.full(3, design.profile(name).max_force)
                     for name, jacobian in task_jacobians(robot, design, q).items())
        shares.append(torque / robot.torque_limits)
    return np.array(shares)


def law_on_design(robot, design: GainDesign, rule, postures):
    """The report of the design's own law applied to paper 000's two tasks with its profiles."""
    robot.update(postures[0])
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(design.end_effector_translation,
                                                                design.end_effector_rotation, rule=rule), name="ee")
    elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(design.elbow_translation, rule=rule),
                         name="elbow")
    return apply_sampled_data_law(ag.Superposition([ee, elbow]), design.law, postures)


@pytest.mark.parametrize("name", list(KUKAS))
def test_saturated_axes_stay_within_the_share_and_the_largest_binds(name):
    robot, postures = kuka(name)
    design = design_gains(robot, *KUKAS[name], postures, 1000.0, torque_share=0.6)
    shares = worst_shares(robot, design, postures)
    assert shares.max() <= 0.6 * (1 + 1e-12)
    assert shares.max() == pytest.approx(0.6, rel=1e-9)  # it binds: no F_max could grow alone
    posture, joint = np.unravel_index(np.argmax(shares), shares.shape)
    assert (design.binding_posture, design.binding_joint) == (posture, robot.joint_names[joint])
    assert design.worst_share == pytest.approx(0.6, rel=1e-12)


def test_weights_set_the_ratio_of_the_forces_to_their_standalone_maxima():
    robot, postures = kuka()
    weights = {"end_effector.translation": 1.0, "end_effector.rotation": 0.5, "elbow.translation": 0.25}
    design = design_gains(robot, "flange", "link4", postures, 1000.0, weights=weights)
    ratios = {kind.name: kind.profile.max_force / kind.max_force_alone for kind in design.kinds}
    for name, weight in weights.items():
        assert ratios[name] == pytest.approx(design.scale * weight, rel=1e-12)
    for kind in design.kinds:  # a standalone maximum is the largest of that kind alone within the share
        alone = kind.max_force_alone
        shares = [np.abs(task_jacobians(robot, design, q)[kind.name]).sum(axis=0) * alone / robot.torque_limits
                  for q in postures]
        assert np.max(shares) == pytest.approx(design.torque_share, rel=1e-9)


def test_stiffness_follows_the_bandwidth_on_the_lightest_axis():
    robot, postures = kuka()
    design = design_gains(robot, "flange", "link4", postures, 1000.0, bandwidth_hz=2.0, rotation_bandwidth_hz=3.0)
    masses = effective_masses(robot, design, postures)
    for kind in design.kinds:
        frequency = 3.0 if kind.name.endswith("rotation") else 2.0
        np.testing.assert_allclose(kind.effective_mass_min, masses[kind.name], rtol=1e-10)
        assert kind.profile.stiffness == pytest.approx(masses[kind.name].min() * (2 * math.pi * frequency) ** 2,
                                                       rel=1e-10)
        assert kind.bandwidth_hz == pytest.approx(frequency, rel=1e-10)
        assert kind.profile.stiffness * kind.profile.linear_limit < kind.profile.max_force


def test_a_given_stiffness_is_kept_and_the_others_come_from_the_bandwidth():
    robot, postures = kuka()
    design = design_gains(robot, "flange", "link4", postures, 1000.0, bandwidth_hz=2.0,
                          stiffness={"end_effector.rotation": 20.0})
    assert design.end_effector_rotation.stiffness == 20.0
    assert design.end_effector_translation.stiffness == pytest.approx(
        design.kinds[0].design_mass * (4 * math.pi) ** 2, rel=1e-12)


@pytest.mark.parametrize("rule", ["antagonist", "original"])
def test_every_slope_meets_the_sampled_data_bound_and_the_law_keeps_the_profiles(rule):
    robot, postures = kuka()
    design = design_gains(robot, "flange", "link4", postures, 1000.0, rule=rule)
    law = SampledDataLaw(period=1e-3, assumed_delay_ticks=1, position_noise=1e-5, velocity_noise=1e-3)
    masses = effective_masses(robot, design, postures)
    for kind in design.kinds:
        slope = ag.max_axis_slope(kind.profile, rule)
        for axis, mass in enumerate(masses[kind.name]):
            rows = [task_jacobians(robot, design, q)[kind.name][axis] for q in postures]
            noise_gain = max(np.abs(row).max() * np.linalg.norm(row) for row in rows)
            bound, _ = law.axis_max_gain(mass, noise_gain, ag.loop_gain(2 * kind.profile.stiffness, 1e-3, mass))
            assert ag.loop_gain(slope, 1e-3, mass) <= bound * (1 + 1e-9)
    report = law_on_design(robot, design, rule, postures)
    assert report.feasible
    for axis in report.axes:
        assert axis.saturation_after == axis.saturation_before, axis
    assert report.loop_gain_after == pytest.approx(design.loop_gain, rel=1e-6)


@pytest.mark.parametrize("max_torque_rate", [None, 1000.0])
def test_a_one_band_template_is_the_sigmoid(max_torque_rate):
    robot, postures = kuka()
    sigmoids = design_gains(robot, "flange", "link4", postures, 1000.0, max_torque_rate=max_torque_rate)
    banded = design_gains(robot, "flange", "link4", postures, 1000.0, max_torque_rate=max_torque_rate,
                          bands={name: ((0.0, 1.0, 1.0),) for name in ROWS})
    errors = np.concatenate([-np.geomspace(1e-5, 2.0, 200), np.geomspace(1e-5, 2.0, 200)])
    for sigmoid, bands in zip(sigmoids.kinds, banded.kinds):
        assert (sigmoid.profile.kind, bands.profile.kind) == ("sigmoid", "bands")
        np.testing.assert_allclose(bands.profile.force(errors), sigmoid.profile.force(errors), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(bands.profile.energy(errors), sigmoid.profile.energy(errors), rtol=1e-9,
                                   atol=1e-15)


@pytest.mark.parametrize(("rule", "max_torque_rate"), [("antagonist", None), ("continuous", 1000.0)])
def test_a_band_template_is_designed_within_the_budget_and_the_law_keeps_it(rule, max_torque_rate):
    robot, postures = kuka()
    template = ((0.0, 0.4, 0.6), (0.7, 1.0, 1.0))
    sigmoids = design_gains(robot, "flange", "link4", postures, 1000.0, rule=rule, max_torque_rate=max_torque_rate)
    design = design_gains(robot, "flange", "link4", postures, 1000.0, rule=rule, max_torque_rate=max_torque_rate,
                          bands={"end_effector.translation": template, "elbow.translation": template})
    assert [kind.profile.kind for kind in design.kinds] == ["bands", "sigmoid", "bands"]
    budget = {kind.name: kind.max_force_alone for kind in sigmoids.kinds}
    for kind in design.kinds:
        assert kind.profile.peak_force <= budget[kind.name]
        assert all(a <= bound * (1 + 1e-9) for a, bound in zip(kind.gain, kind.max_gain)), kind.name
    assert worst_shares(robot, design, postures).max() <= design.torque_share * (1 + 1e-9)
    for kind in (design.kinds[0], design.kinds[2]):
        levels = [band.level for band in kind.profile.bands]
        assert levels[0] == pytest.approx(0.6 * levels[1], rel=1e-12), "the template's levels, shares of F_max"
        if max_torque_rate is None:  # (the rate bound then lowers K_0 and F_max, and keeps x_0)
            assert kind.profile.linear_limit == pytest.approx(0.5 * levels[1] / kind.profile.stiffness, rel=1e-9), \
                "x_0 from the linear force share, as for a sigmoid"
    report = law_on_design(robot, design, rule, postures)
    assert report.feasible
    for axis in report.axes:
        assert axis.saturation_after == pytest.approx(axis.saturation_before, rel=1e-12), axis
    parameters = profile_parameters(design.end_effector_translation)
    rebuilt = ag.Bands(**(parameters | {"bands": [ag.Band(*entry) for entry in parameters["bands"]]}))
    errors = np.linspace(-0.3, 0.3, 601)
    np.testing.assert_array_equal(rebuilt.force(errors), design.end_effector_translation.force(errors))
    assert json.loads(json.dumps(design.as_dict()))["kinds"][0]["profile"]["bands"] == parameters["bands"]
    with pytest.raises(ag.ConfigError, match="end_effector.translation, elbow.translation have multi-band"):
        design.as_toml()


def scanned_demand(profile, mass):
    """max over amplitudes A of F(A)^(3/2) / sqrt(A m), on a fine grid up to twice the band."""
    amplitudes = np.geomspace(1e-6, 2.0 * profile.saturation, 20000)
    return float(np.max(np.asarray(profile.force(amplitudes)) ** 1.5 / np.sqrt(amplitudes * mass)))


def joint_demands(robot, design: GainDesign, postures):
    """Per posture and joint: sum over the kinds of ||(J_aj D_a)_a|| with D_a on the axis's m_eff."""
    masses = effective_masses(robot, design, postures)
    demands = {kind.name: np.array([scanned_demand(kind.profile, m) for m in masses[kind.name]])
               for kind in design.kinds}
    return np.array([sum(np.linalg.norm(jacobian * demands[name][:, None], axis=0)
                         for name, jacobian in task_jacobians(robot, design, q).items()) for q in postures])


@pytest.mark.parametrize("rule", ["continuous", "antagonist"])
def test_the_rate_bound_keeps_the_joints_demand_within_the_budget_and_the_law_keeps_the_profiles(rule):
    robot, postures = kuka()
    free = design_gains(robot, "flange", "link4", postures, 1000.0, rule=rule)
    rated = design_gains(robot, "flange", "link4", postures, 1000.0, rule=rule, max_torque_rate=1000.0,
                         rate_share=0.8)
    assert free.rate_bound is None
    assert joint_demands(robot, free, postures).max() > 800.0  # the bound has something to do on the LWR 4+
    assert joint_demands(robot, rated, postures).max() <= 800.0 * 1.01
    assert rated.rate_bound.demand_after <= rated.rate_bound.budget
    for before, after in zip(free.kinds, rated.kinds):
        assert after.profile.stiffness <= before.profile.stiffness
        assert after.profile.max_force <= before.profile.max_force
        assert after.profile.saturation >= before.profile.saturation
    assert worst_shares(robot, rated, postures).max() <= rated.worst_share * (1 + 1e-9)
    report = law_on_design(robot, rated, rule, postures)
    assert report.feasible
    assert [axis.rate_reason for axis in report.axes] == ["kept"] * 9
    assert json.loads(json.dumps(rated.as_dict()))["rate_bound"]["max_torque_rate"] == 1000.0


def test_a_lower_rate_gives_a_lower_or_equal_stiffness_where_the_bound_binds():
    """Without encoder noise the bound is the stability and motion bound, K_0 <= a m_eff / (2 T^2).
    (The noise bound alone, 60 N m/s per sigma_q, allows a K_0 that grows with T.)"""
    robot, postures = kuka()
    designs = [design_gains(robot, "flange", "link4", postures, rate, bandwidth_hz=40.0, position_noise=0.0)
               for rate in (1000.0, 500.0, 200.0)]
    for name in ("end_effector.translation", "end_effector.rotation", "elbow.translation"):
        stiffness = [design.profile(name).stiffness for design in designs]
        assert all(lower <= higher for lower, higher in zip(stiffness[1:], stiffness[:-1])), (name, stiffness)
        assert stiffness[-1] < stiffness[0]
        capped = [kind for design in designs for kind in design.kinds if kind.name == name and "capped" in
                  kind.stiffness_reason]
        assert capped and all(kind.profile.stiffness == pytest.approx(kind.stiffness_bound) for kind in capped)


@pytest.mark.parametrize("scale", [0.3, 2.5])
def test_scaling_the_torque_limits_scales_the_max_forces(scale):
    robot, postures = kuka()
    scaled = ag.Robot(robot.model.copy(), robot.torque_limits * scale)
    design = design_gains(robot, "flange", "link4", postures, 1000.0, bandwidth_hz=4.0)
    other = design_gains(scaled, "flange", "link4", postures, 1000.0, bandwidth_hz=4.0)
    for kind, scaled_kind in zip(design.kinds, other.kinds):
        assert scaled_kind.profile.max_force == pytest.approx(scale * kind.profile.max_force, rel=1e-12)
        assert scaled_kind.profile.stiffness == pytest.approx(kind.profile.stiffness, rel=1e-12)


def test_the_toml_fragment_round_trips_to_the_same_sigmoids():
    robot, postures = kuka()
    for elbow in ("link4", None):
        design = design_gains(robot, "flange", elbow, postures, 1000.0)
        tables = tomllib.loads(design.as_toml())
        assert tables["end_effector"]["frame"] == "flange"
        assert ("elbow" in tables) == (elbow is not None)
        for kind in design.kinds:
            task, axis = kind.name.split(".")
            parsed = ag.Sigmoid(**tables[task][axis])
            for field in ("stiffness", "linear_limit", "saturation", "max_force", "shape"):
                assert getattr(parsed, field) == getattr(kind.profile, field), (kind.name, field)
    assert design.elbow_translation is None and len(design.kinds) == 2
    json.dumps(design.as_dict())


def test_the_design_leaves_the_robots_state_as_it_was():
    robot, postures = kuka()
    q, dq = postures[1], np.linspace(-0.1, 0.1, robot.nv)
    robot.update(q, dq)
    design_gains(robot, "flange", "link4", postures, 1000.0)
    np.testing.assert_array_equal(robot.q, q)
    np.testing.assert_array_equal(robot.dq, dq)


def test_the_panda_urdf_skips_the_fingers_and_says_it_has_no_armature():
    robot = ag.Robot.from_urdf(panda_urdf())
    postures = inner_postures(robot, 4)
    postures[:, 7:] = 0.0
    design = design_gains(robot, "panda_hand", "panda_link4", postures, 1000.0)
    assert set(design.joint_share) == {f"panda_joint{i}" for i in range(1, 8)}
    assert any("no armature" in note for note in design.notes)
    assert any("panda_finger_joint1" in note for note in design.notes)
    shares = worst_shares(robot, design, postures)
    assert shares.max() == pytest.approx(0.5, rel=1e-9) and shares.max() <= 0.5 * (1 + 1e-12)
    masses = effective_masses(robot, design, postures, joints=range(7))
    for kind in design.kinds:
        np.testing.assert_allclose(kind.effective_mass_min, masses[kind.name], rtol=1e-10)


@pytest.mark.parametrize(("arguments", "words"), [
    ({"torque_share": 0.0}, ["torque_share", "0"]),
    ({"torque_share": 1.5}, ["torque_share", "1.5"]),
    ({"torque_share": math.nan}, ["torque_share", "nan"]),
    ({"rate_hz": 0.0}, ["rate_hz", "0"]),
    ({"end_effector": "hand"}, ["end_effector", "'hand'"]),
    ({"elbow": "link9"}, ["elbow", "'link9'"]),
    ({"postures": np.zeros((2, 6))}, ["postures", "(2, 6)"]),
    ({"postures": np.full((1, 7), 3.0)}, ["postures[0]", "joint1", "3"]),
    ({"bandwidth_hz": -1.0}, ["bandwidth_hz", "-1"]),
    ({"stiffness": {"wrist.rotation": 10.0}}, ["stiffness", "'wrist.rotation'"]),
    ({"stiffness": {"end_effector.rotation": 0.0}}, ["stiffness['end_effector.rotation']", "0"]),
    ({"linear_force_share": 1.0}, ["linear_force_share", "1"]),
    ({"delay_ticks": 0.5}, ["delay_ticks", "0.5"]),
    ({"rule": "fractal"}, ["rule", "'fractal'"]),
    ({"max_torque_rate": -1.0}, ["max_torque_rate", "-1"]),
    ({"max_torque_rate": 1000.0, "rate_share": 1.5}, ["rate_share", "1.5"]),
    ({"bands": {"wrist.rotation": ((0, 1, 1),)}}, ["bands", "'wrist.rotation'"]),
    ({"bands": {"elbow.translation": ()}}, ["bands['elbow.translation']", "1 to 16"]),
    ({"bands": {"elbow.translation": ((0, 1, 1.5),)}}, ["bands['elbow.translation'][0].level", "1.5"]),
    ({"bands": {"elbow.translation": ((0, 0.6, 0.5), (0.4, 1, 1))}}, ["bands['elbow.translation'][1]", "0.4"]),
    ({"bands": {"elbow.translation": ((0, 1),)}}, ["bands['elbow.translation'][0]", "(rise_start, end, level)"]),
])
def test_bad_input_is_refused_naming_the_field_and_the_value(arguments, words):
    robot, postures = kuka()
    call = {"end_effector": "flange", "elbow": "link4", "postures": postures, "rate_hz": 1000.0} | arguments
    with pytest.raises(ag.ConfigError) as error:
        design_gains(robot, call.pop("end_effector"), call.pop("elbow"), call.pop("postures"), call.pop("rate_hz"),
                     **call)
    for word in words:
        assert word in str(error.value), (word, str(error.value))


def test_an_infinite_torque_limit_is_refused_naming_the_joint():
    robot, postures = kuka()
    limits = robot.torque_limits.copy()
    limits[3] = np.inf
    with pytest.raises(ag.ConfigError, match="joint4.*torque_limits.*inf"):
        design_gains(ag.Robot(robot.model.copy(), limits), "flange", "link4", postures, 1000.0)


def test_the_gravity_share_is_the_largest_over_the_postures_and_warns_past_the_budget():
    robot, postures = kuka()
    shares = []
    for q in postures:
        robot.update(q)
        shares.append(np.abs(robot.gravity()) / robot.torque_limits)
    design = design_gains(robot, "flange", "link4", postures, 1000.0)
    assert design.gravity_share == pytest.approx(np.max(shares), rel=1e-12)
    assert not any(note.startswith("WARNING") for note in design.notes)
    weak = ag.Robot(robot.model.copy(), robot.torque_limits * 0.9 * design.gravity_share / 0.5)
    assert any("cannot carry the arm" in note for note in design_gains(weak, "flange", "link4", postures,
                                                                       1000.0).notes)


@pytest.mark.parametrize("rate", [1000.0, 100.0])
def test_the_toml_fragment_passes_the_experiment_configs_checks(rate):
    """At 100 Hz the LWR's rotation band would end beyond pi: its F_max is lowered so that it ends
    inside (a rotation error never exceeds pi), and the other kinds still use the whole budget."""
    from agonist.app.config import merge, packaged
    from agonist.app.config.schema import validate

    robot, postures = kuka()
    design = design_gains(robot, "flange", "link4", postures, rate)
    defaults = packaged("figure8")
    validate(merge(defaults, tomllib.loads(design.as_toml()), "design"), defaults, "design", "figure8")
    assert design.end_effector_rotation.saturation <= math.pi
    assert (rate == 100.0) == any("inside pi" in note for note in design.notes)
    assert worst_shares(robot, design, postures).max() == pytest.approx(design.torque_share, rel=1e-9)
