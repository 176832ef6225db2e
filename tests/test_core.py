"""The core through its Python bindings: profiles, the fractal impedance controller, the linear
impedance and pose errors, with the errors Python users see."""

import math

import numpy as np
import pytest

import agonist as ag

EE = dict(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)


def test_profile_accepts_floats_and_arrays_of_any_shape():
    p = ag.Sigmoid(**EE)
    e = np.linspace(-0.01, 0.01, 12).reshape(3, 4)
    assert p.force(e).shape == (3, 4)
    assert np.array_equal(p.force(e), np.vectorize(p.force)(e))
    assert np.array_equal(p.energy(e), np.vectorize(p.energy)(e))
    assert isinstance(p.force(0.001), float)


def test_energy_derivative_is_force_in_every_branch():
    p = ag.Sigmoid(**EE)
    e = np.concatenate([np.linspace(1e-4, 0.0049, 7), np.linspace(0.00501, 0.00599, 9), [0.007, 0.1]])
    e = np.concatenate([e, -e])
    step = 1e-9
    derivative = (p.energy(e + step) - p.energy(e - step)) / (2 * step)
    np.testing.assert_allclose(derivative, p.force(e), atol=1e-5 * p.peak_force)


def test_profile_properties_and_repr():
    p = ag.Sigmoid(**EE, shape=10.0)
    assert (p.stiffness, p.linear_limit, p.saturation, p.max_force, p.shape) == (5000, 0.005, 0.006, 150, 10)
    assert p.max_slope == pytest.approx(10 * 125 / 0.001)
    assert "Sigmoid(stiffness=5000" in repr(p)
    linear = ag.Linear(300.0)
    assert math.isinf(linear.max_force) and linear.force(2.0) == 600.0 and linear.kind == "linear"


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(EE, stiffness=-1.0), "stiffness (K0)"),
        (dict(EE, linear_limit=0.0), "linear_limit (x0)"),
        (dict(EE, saturation=0.004), "saturation (xb)"),
        (dict(EE, max_force=-5.0), "max_force (F_max)"),
        (dict(EE, max_force=float("nan")), "max_force (F_max)"),
        (dict(EE, shape=0.0), "shape (S)"),
    ],
)
def test_invalid_profile_names_field_and_value(kwargs, field):
    with pytest.raises(ag.ConfigError, match=re_escape(field)) as info:
        ag.Sigmoid(**kwargs)
    assert isinstance(info.value, ValueError)
    bad = [v for k, v in kwargs.items() if EE.get(k, 20.0) != v or k == "shape"]
    assert any(f"got {value:g}" in str(info.value) or "nan" in str(info.value) for value in bad)


def re_escape(text):
    import re

    return re.escape(text)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(rule="antagonistic"), "rule"),
        (dict(rest_band=-0.1), "rest_band"),
        (dict(damping=float("inf")), "damping"),
        (dict(hold_period=-1e-3), "hold_period"),
        (dict(delay_ticks=-1.0), "delay_ticks"),
    ],
)
def test_invalid_fic_options_name_the_field(kwargs, field):
    with pytest.raises(ag.ConfigError, match=field):
        ag.FractalImpedance([ag.Sigmoid(**EE)], **kwargs)


def test_pose_and_position_factories():
    fic = ag.FractalImpedance.pose(ag.Sigmoid(**EE), ag.Sigmoid(100, 0.057, 0.63, 100), rule="original")
    assert len(fic) == 6 and fic.rule == "original"
    assert [p.stiffness for p in fic.profiles] == [5000] * 3 + [100] * 3
    elbow = ag.FractalImpedance.position(ag.Sigmoid(5000, 0.01, 0.011, 50), rest_band=1e-2)
    assert len(elbow) == 3 and list(elbow.rest_band) == [1e-2] * 3


def test_options_per_axis_and_configure():
    fic = ag.FractalImpedance.pose(ag.Sigmoid(**EE), ag.Sigmoid(100, 0.057, 0.63, 100), damping=[40] * 3 + [0.5] * 3,
                                   rest_phase="unchanged")
    assert list(fic.damping) == [40] * 3 + [0.5] * 3 and fic.rest_phase == "unchanged"
    fic.update([0.004] * 6, [1.0] * 6)
    peak = fic.peak_error.copy()
    fic.configure(4, damping=2.0, rest_band=0.02)
    assert fic.damping[4] == 2.0 and fic.rest_band[4] == 0.02 and fic.damping[3] == 0.5
    assert list(fic.peak_error) == list(peak), "configuring keeps the state"
    with pytest.raises(ag.ConfigError, match="delay_ticks"):
        fic.configure(0, delay_ticks=-1.0)
    with pytest.raises(ag.ConfigError, match="axis"):
        fic.configure(6, damping=1.0)
    with pytest.raises(ag.ConfigError, match="damping must have 6 entries"):
        ag.FractalImpedance.pose(ag.Sigmoid(**EE), ag.Sigmoid(100, 0.057, 0.63, 100), damping=[1.0, 2.0])
    with pytest.raises(ag.ConfigError, match="rest_phase"):
        ag.FractalImpedance.position(ag.Sigmoid(**EE), rest_phase="sometimes")


def test_bound_holds_through_python():
    """|h| <= peak + D |v| on random and adversarial inputs, both rules, with and without the hold."""
    rng = np.random.default_rng(7)
    for rule in ("original", "antagonist"):
        for hold in (0.0, 1e-3):
            profile = ag.Sigmoid(**EE)
            fic = ag.FractalImpedance([profile], rule=rule, rest_band=1e-2, damping=2.0, hold_period=hold,
                                      delay_ticks=1.0)
            for _ in range(20000):
                e = rng.choice([rng.uniform(-0.02, 0.02), rng.uniform(-1, 1)])
                de = rng.choice([rng.uniform(-1, 1), 1e-2, -1e-2, -np.sign(e) * rng.uniform(0, 5)])
                v = rng.uniform(-2, 2)
                h = fic.update([e], [de], [v])[0]
                assert abs(h) <= (profile.peak_force + 2.0 * abs(v)) * (1 + 1e-12)


def test_strict_rest_band_through_python():
    fic = ag.FractalImpedance([ag.Sigmoid(**EE)], rest_band=1e-2)
    fic.update([0.004], [1.0])
    fic.update([0.0039], [-1e-2])
    assert not fic.diverging[0], "|de| = v_rest is moving"
    fic.update([0.0038], [-0.5e-2])
    assert fic.diverging[0], "|de| < v_rest is at rest"


def test_widening_through_python():
    ee = ag.Sigmoid(**EE)
    widened = ag.widen_for_sampling(ee, "antagonist", 1e-3, 2.0, 0.02)
    assert widened.feasible and widened.profile.saturation > ee.saturation
    assert widened.gain_after <= 0.02 * (1 + 1e-9) < widened.gain_before
    slope = ag.max_axis_slope(widened.profile, "antagonist")
    assert ag.loop_gain(slope, 1e-3, 2.0) == pytest.approx(widened.gain_after)
    assert not ag.widen_for_sampling(ee, "antagonist", 1e-3, 0.2, 0.02).feasible, "2 K0 T^2 / m = 0.05 > 0.02"


def test_switch_force_antagonist_continuous_original_jumps():
    p = ag.Sigmoid(**EE)
    x_max = 0.005 + 2 * 0.001 / 20
    for rule, expected in (("antagonist", p.force(x_max)), ("original", 2 * p.energy(x_max) / x_max)):
        fic = ag.FractalImpedance([p], rule=rule)
        for e in np.linspace(0.0, x_max, 11)[1:]:
            fic.update([e], [1.0])
        assert fic.diverging[0] and fic.peak_error[0] == x_max
        h = fic.update([x_max], [-1.0])[0]
        assert not fic.diverging[0]
        assert h == pytest.approx(expected, rel=1e-12)
    assert p.force(x_max) == pytest.approx(133.1, abs=0.05)
    assert 2 * p.energy(x_max) / x_max == pytest.approx(28.3, abs=0.05)


def test_non_finite_input_gives_finite_output_and_latches_fault():
    fic = ag.FractalImpedance.pose(ag.Sigmoid(**EE), ag.Sigmoid(100, 0.057, 0.63, 100))
    e = np.full(6, 0.004)
    e[1], e[4] = np.nan, np.inf
    h = fic.update(e, np.zeros(6))
    assert np.all(np.isfinite(h)) and h[1] == 0.0 and h[4] == 0.0 and h[0] != 0.0
    assert fic.fault
    assert np.all(np.isfinite(fic.stored_energy))
    fic.clear_fault()
    assert not fic.fault
    fic.update(np.zeros(6), np.zeros(6), velocity=np.full(6, np.nan))
    assert fic.fault
    fic.reset()
    assert not fic.fault and np.all(fic.peak_error == 0)


def test_wrong_sizes_raise_naming_the_argument():
    fic = ag.FractalImpedance.position(ag.Sigmoid(**EE))
    with pytest.raises(ag.ConfigError, match="error must have 3 entries, got 2"):
        fic.update([0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ag.ConfigError, match="velocity must have 3 entries, got 4"):
        fic.update(np.zeros(3), np.zeros(3), np.zeros(4))
    with pytest.raises(ag.ConfigError, match="axis"):
        fic.retune(3, ag.Sigmoid(**EE))


def test_damping_uses_the_measured_velocity():
    fic = ag.FractalImpedance([ag.Linear(0.0)], damping=4.0)
    assert fic.update([0.0], [0.0], velocity=[0.5])[0] == pytest.approx(-2.0)
    assert fic.update([0.0], [1.0])[0] == pytest.approx(4.0), "default velocity is -error_rate"


def test_retune_keeps_state():
    fic = ag.FractalImpedance([ag.Sigmoid(**EE)])
    fic.update([0.0055], [1.0])
    fic.retune(0, ag.Sigmoid(**dict(EE, stiffness=2000.0)))
    assert fic.peak_error[0] == 0.0055 and fic.profiles[0].stiffness == 2000.0


def simulate_unit_mass(rule, damping, periods=100.0):
    """A unit mass pushed from the origin at 8 m/s away from a still target, semi-implicit Euler."""
    profile = ag.Sigmoid(100.0, 0.1, 0.2, 15.0)
    period = 2 * math.pi / math.sqrt(profile.stiffness)
    dt = period / 400
    fic = ag.FractalImpedance([profile], rule=rule, rest_band=1e-2, damping=damping)
    if rule == "continuous":  # an overdamped axis can stall off its profile: the restart, timed by dt, re-arms it
        fic.configure(0, hold_period=dt, restart_rate=10.0)
    x, v = 0.0, 8.0
    totals = []
    for _ in range(int(periods * period / dt)):
        force = fic.update([-x], [-v], [v])[0]
        v += force * dt
        x += v * dt
        totals.append(0.5 * v * v + fic.stored_energy[0])
    return 0.5 * 8.0**2, np.array(totals)


@pytest.mark.parametrize("rule", ["original", "antagonist", "continuous"])
def test_unit_mass_energy_bounded_and_decays_with_damping(rule):
    initial, free = simulate_unit_mass(rule, damping=0.0)
    assert np.all(np.isfinite(free))
    assert free.max() <= initial * 1.01
    _, damped = simulate_unit_mass(rule, damping=2.0)
    assert damped.max() <= initial * 1.01
    assert abs(damped[-1]) < 1e-6 * initial


def test_linear_impedance_law_diagonal_and_matrix():
    k, b = np.array([1800.0, 1800.0, 2000.0]), np.array([43.3, 31.68, 37.19])
    e, v = np.array([0.01, -0.02, 0.005]), np.array([0.1, 0.2, -0.3])
    diagonal = ag.LinearImpedance(k, b)
    full = ag.LinearImpedance(np.diag(k), np.diag(b))
    np.testing.assert_allclose(diagonal.update(e, v), k * e - b * v, rtol=1e-14)
    np.testing.assert_allclose(full.update(e, v), k * e - b * v, rtol=1e-14)
    assert diagonal.stored_energy == pytest.approx(0.5 * e @ (k * e))
    assert not diagonal.fault
    assert np.all(diagonal.update([np.nan, 0, 0], [0, 0, 0]) == 0) and diagonal.fault


def test_linear_impedance_rejects_non_positive_definite_and_bad_shapes():
    with pytest.raises(ag.ConfigError, match="stiffness \\(K\\) must be positive semidefinite"):
        ag.LinearImpedance([[1.0, 0.0], [0.0, -1.0]], [1.0, 1.0])
    with pytest.raises(ag.ConfigError, match="damping \\(B\\) must be symmetric"):
        ag.LinearImpedance([1.0, 1.0], [[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(ag.ConfigError, match="damping \\(B\\) rows"):
        ag.LinearImpedance([1.0, 1.0], [1.0, 1.0, 1.0])
    with pytest.raises(ag.ConfigError, match="3 dimensions"):
        ag.LinearImpedance(np.ones((2, 2, 2)), [1.0, 1.0])


def rotation(axis_angle):
    angle = np.linalg.norm(axis_angle)
    if angle == 0:
        return np.eye(3)
    k = np.asarray(axis_angle) / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def test_orientation_error_inverts_the_world_frame_rotation():
    rng = np.random.default_rng(1)
    for _ in range(200):
        measured = rotation(rng.normal(size=3))
        w = rng.normal(size=3)
        w *= rng.uniform(0, 3.0) / np.linalg.norm(w)
        np.testing.assert_allclose(ag.orientation_error(rotation(w) @ measured, measured), w, atol=1e-9)
        np.testing.assert_allclose(ag.rotation_log(rotation(w)), w, atol=1e-9)
    with pytest.raises(ag.ConfigError, match="mode"):
        ag.orientation_error(np.eye(3), np.eye(3), mode="quaternion")


def test_euler_error_is_wrapped_and_pose_error_stacks():
    yaw = rotation([0, 0, 3.0])
    error = ag.orientation_error(rotation([0, 0, -3.0]), yaw, mode="euler_xyz")
    assert error[2] == pytest.approx(2 * math.pi - 6.0)
    assert ag.wrap_angle(-math.pi) == pytest.approx(math.pi)
    e = ag.pose_error(np.array([1.0, 2, 3]), rotation([0.1, 0, 0]), np.array([0.0, 2, 3]), np.eye(3))
    np.testing.assert_allclose(e, [1, 0, 0, 0.1, 0, 0], atol=1e-12)


def test_fic_needs_at_least_one_profile():
    with pytest.raises(ag.ConfigError, match="profiles must have"):
        ag.FractalImpedance([])
