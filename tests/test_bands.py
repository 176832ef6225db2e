"""Multi-band profiles through Python (docs/theory.md, "Multi-band profiles"): random profiles keep
E' = F, E(0) = 0, E >= 0, the sides as given and the stated jumps; the FIC's energy stays bounded
on a unit mass; the sampled-data and rate-bound sizing work on them on the LWR 4+; bad bands name
the field and the value."""

import math

import numpy as np
import pytest

import agonist as ag
from agonist.design import force_rate_demand, size_for_rate
from agonist.design.sampled_data import SampledDataLaw, apply_sampled_data_law
from lwr_tree import POSTURES, table1_tree


def random_side(rng, stiffness, scale):
    """(x0, bands): 1 to 16 bands with plateaus of zero or random width, levels that rise or fall."""
    x0 = scale * rng.uniform(0.05, 0.5)
    end, level, bands = x0, stiffness * x0, []
    for _ in range(int(rng.integers(1, 17))):
        plateau = 0.0 if rng.uniform() < 0.3 else scale * rng.uniform(0.0, 0.3)
        rise = scale * rng.uniform(0.01, 0.4)
        level *= rng.uniform(0.3 if rng.uniform() < 0.2 else 1.0, 3.0)
        bands.append(ag.Band(end + plateau, end + plateau + rise, level))
        end = bands[-1].end  # the next band starts exactly where this one ends
    return x0, bands


def random_bands(seed):
    rng = np.random.default_rng(seed)
    stiffness, scale = rng.uniform(10.0, 5000.0), rng.uniform(0.005, 0.5)
    (x0, bands), (x0_negative, negative) = random_side(rng, stiffness, scale), random_side(rng, stiffness, scale)
    return ag.Bands(stiffness=stiffness, linear_limit=x0, bands=bands, shape=rng.uniform(2.0, 30.0),
                    negative_linear_limit=x0_negative, negative_bands=negative)


def breakpoints(profile):
    """Every breakpoint as a signed error: each side's x0, r_j and x_j."""
    x0, x0_negative = profile.side_linear_limits
    points = [x0, -x0_negative]
    for sign, bands in ((1.0, profile.bands), (-1.0, profile.negative_bands)):
        points += [sign * x for band in bands for x in (band.rise_start, band.end)]
    return np.array(points)


def narrowest_b(profile):
    return min((b.end - b.rise_start) / profile.shape for b in [*profile.bands, *profile.negative_bands])


@pytest.mark.parametrize("seed", range(20))
def test_random_bands_energy_is_the_integral_of_force_and_never_negative(seed):
    profile = random_bands(seed)
    e = np.linspace(-1.3 * profile.saturation, 1.3 * profile.saturation, 20001)
    h = 1e-4 * narrowest_b(profile)
    away = np.min(np.abs(e[:, None] - breakpoints(profile)[None, :]), axis=1) > 2 * h
    e = e[away & (e != 0.0)]
    derivative = (profile.energy(e + h) - profile.energy(e - h)) / (2 * h)
    tolerance = profile.peak_force * (h**2 / (6 * narrowest_b(profile) ** 2) + 1e-13 * np.abs(e) / h + 1e-12)
    assert np.all(np.abs(derivative - profile.force(e)) <= tolerance)
    assert profile.energy(0.0) == 0.0 and profile.force(0.0) == 0.0
    assert np.all(profile.energy(e) >= 0.0) and np.all(profile.force(e) * e >= 0.0)
    assert np.all(np.abs(profile.force(e)) <= profile.peak_force * (1 + 1e-15))


@pytest.mark.parametrize("seed", range(20))
def test_random_bands_jump_only_by_dF_exp_minus_S_at_each_band_end(seed):
    profile = random_bands(seed)
    for sign, x0, bands in ((1.0, profile.side_linear_limits[0], profile.bands),
                            (-1.0, profile.side_linear_limits[1], profile.negative_bands)):
        previous = profile.stiffness * x0
        # F is continuous at x0 and at a rise start after a plateau (r_j > x_{j-1}); a rise that
        # starts at the previous end takes that end's jump, checked below
        ends = [x0] + [band.end for band in bands[:-1]]
        for x in [x0] + [band.rise_start for band, end in zip(bands, ends) if band.rise_start > end]:
            below = np.nextafter(x, 0.0)
            assert profile.force(sign * x) == pytest.approx(profile.force(sign * below), abs=1e-9 * profile.peak_force)
        for band in bands:
            jump = sign * (profile.force(sign * band.end) - profile.force(sign * np.nextafter(band.end, 0.0)))
            stated = (band.level - previous) * math.exp(-profile.shape)
            assert jump == pytest.approx(stated, abs=1e-9 * profile.peak_force)
            assert profile.energy(sign * band.end) == pytest.approx(profile.energy(sign * np.nextafter(band.end, 0.0)),
                                                                    abs=1e-12 * profile.peak_force * band.end)
            previous = band.level


def test_one_band_from_the_linear_limit_is_the_sigmoid_and_one_side_is_odd():
    sigmoid = ag.Sigmoid(5000.0, 0.005, 0.006, 150.0)
    bands = ag.Bands(stiffness=5000.0, linear_limit=0.005, bands=[ag.Band(0.005, 0.006, 150.0)])
    e = np.linspace(-0.01, 0.01, 2001)
    assert np.array_equal(bands.force(e), sigmoid.force(e))
    np.testing.assert_allclose(bands.energy(e), sigmoid.energy(e), atol=1e-13 * 150 * 0.02)
    assert bands.max_slope == sigmoid.max_slope and bands.peak_force == sigmoid.peak_force
    assert np.array_equal(bands.force(-e), -bands.force(e)) and np.array_equal(bands.energy(-e), bands.energy(e))
    assert bands.kind == "bands" and sigmoid.bands == [] and sigmoid.side_linear_limits == (0.005, 0.005)


def test_properties_and_repr_name_both_sides():
    p = ag.Bands(stiffness=100.0, linear_limit=0.06, bands=[ag.Band(0.06, 0.3, 40.0), ag.Band(0.4, 0.6, 100.0)],
                 shape=8.0, negative_linear_limit=0.03, negative_bands=[ag.Band(0.05, 0.2, 20.0)])
    assert (p.stiffness, p.linear_limit, p.saturation, p.shape) == (100.0, 0.03, 0.6, 8.0)
    assert p.peak_force == p.max_force == 100.0
    assert p.max_slope == pytest.approx(max(100.0, (40 - 6) / (0.24 / 8), 60 / (0.2 / 8), 17 / (0.15 / 8)))
    low, high = p.slope_range(1.0)
    assert low == 0.0 and high == pytest.approx(p.max_slope)
    assert p.force(-0.04) == -3.0, "the negative side's plateau at K0 x0 = 3 N"
    assert repr(p).startswith("Bands(stiffness=100, linear_limit=0.06, bands=[Band(rise_start=0.06, end=0.3, level=40)")
    assert "negative_bands=[Band(rise_start=0.05, end=0.2, level=20)]" in repr(p)
    assert [b.level for b in p.negative_bands] == [20.0]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("rule", ["original", "antagonist", "continuous"])
def test_bound_holds_on_random_bands(rule, seed):
    """|h| <= peak + D |v| on random and adversarial inputs over both sides of random bands."""
    profile, rng = random_bands(100 + seed), np.random.default_rng(seed)
    reach = 1.5 * profile.saturation
    fic = ag.FractalImpedance([profile], rule=rule, rest_band=1e-2, damping=2.0, hold_period=1e-3, delay_ticks=1.0)
    for _ in range(5000):
        e = rng.choice([rng.uniform(-reach, reach), rng.uniform(-0.1, 0.1) * reach])
        de = rng.choice([rng.uniform(-1, 1) * reach, 1e-2, -1e-2, -np.sign(e) * rng.uniform(0, 5) * reach])
        v = rng.uniform(-2, 2)
        h = fic.update([e], [de], [v])[0]
        assert abs(h) <= (profile.peak_force + 2.0 * abs(v)) * (1 + 1e-12)


@pytest.mark.parametrize("rule", ["original", "antagonist", "continuous"])
def test_unit_mass_energy_bounded_with_bands(rule):
    """The FIC's storage plus the kinetic energy never exceeds the initial 32 J (eq. 2 per band)."""
    profile = ag.Bands(stiffness=100.0, linear_limit=0.1, bands=[ag.Band(0.1, 0.15, 10.0), ag.Band(0.2, 0.25, 15.0)],
                       negative_linear_limit=0.08, negative_bands=[ag.Band(0.1, 0.25, 12.0)])
    dt = 2 * math.pi / math.sqrt(profile.stiffness) / 400
    fic = ag.FractalImpedance([profile], rule=rule, rest_band=1e-2)
    x, v, largest = 0.0, 8.0, 0.0
    for _ in range(40000):
        force = fic.update([-x], [-v], [v])[0]
        v += force * dt
        x += v * dt
        largest = max(largest, 0.5 * v * v + fic.stored_energy[0])
        assert math.isfinite(force)
    assert largest <= 32.0 * 1.01


def test_sizing_widens_every_band_to_the_bound():
    p = ag.Bands(stiffness=5000.0, linear_limit=0.005,
                 bands=[ag.Band(0.005, 0.006, 60.0), ag.Band(0.008, 0.012, 150.0)])
    for rule in ("original", "antagonist", "continuous"):
        widened = ag.widen_for_sampling(p, rule, 1e-3, 2.0, 0.02)
        assert widened.feasible and widened.gain_after <= 0.02 * (1 + 1e-9) < widened.gain_before
        q = widened.profile
        assert q.kind == "bands" and q.stiffness == p.stiffness and q.shape == p.shape
        assert [b.level for b in q.bands] == [b.level for b in p.bands]
        assert q.bands[0].rise_start == 0.005 and q.saturation > p.saturation
        assert ag.loop_gain(ag.max_axis_slope(q, rule), 1e-3, 2.0) == pytest.approx(widened.gain_after)


def test_rate_demand_scans_both_sides_and_sizing_meets_the_target():
    p = ag.Bands(stiffness=5000.0, linear_limit=0.005, bands=[ag.Band(0.005, 0.006, 60.0)],
                 negative_linear_limit=0.005, negative_bands=[ag.Band(0.005, 0.02, 60.0), ag.Band(0.03, 0.031, 150.0)])
    demand, amplitude = force_rate_demand(p, 2.0)
    assert amplitude < 0, "the negative side's stronger band demands the most"
    scan = np.geomspace(1e-5, 0.1, 400000)
    scanned = max(np.max(np.abs(p.force(sign * scan)) ** 1.5 / np.sqrt(scan * 2.0)) for sign in (1, -1))
    assert demand == pytest.approx(scanned, rel=2e-3) and demand >= scanned * (1 - 1e-12)
    for share in (0.5, 0.05):
        sized, reason = size_for_rate(p, 2.0, share * demand, max_band=0.2)
        assert force_rate_demand(sized, 2.0)[0] <= share * demand * (1 + 1e-9), reason
        assert sized.kind == "bands" and sized.stiffness <= p.stiffness and sized.max_force <= p.max_force
        assert sized.saturation <= 0.2 + 1e-12


def test_the_sampled_data_law_sizes_a_bands_elbow_on_the_lwr():
    robot, ee, elbow, tree = table1_tree()
    bands = ag.Bands(stiffness=5000.0, linear_limit=0.01,
                     bands=[ag.Band(0.01, 0.011, 30.0), ag.Band(0.02, 0.021, 50.0)],
                     negative_linear_limit=0.008, negative_bands=[ag.Band(0.01, 0.012, 40.0)])
    for axis in range(3):
        elbow.law.retune(axis, bands)
    report = apply_sampled_data_law(tree, SampledDataLaw(period=1e-3, assumed_delay_ticks=1), POSTURES)
    rows = [row for row in report.axes if row.task == "elbow"]
    for axis, row in enumerate(rows):
        sized = elbow.law.profiles[axis]
        assert sized.kind == "bands" and row.gain_after <= row.max_gain * (1 + 1e-9) and row.feasible
        assert row.saturation_after > row.saturation_before == bands.saturation
        assert [b.level for b in sized.negative_bands] == [40.0]


@pytest.mark.parametrize(
    "kwargs, words",
    [  # bands as (rise_start, end, level): the parameters hold no bound objects past the test
        (dict(stiffness=-1.0), "Bands: stiffness (K0) must be finite and >= 0, got -1"),
        (dict(linear_limit=0.0), "positive.linear_limit (x0) must be finite and > 0, got 0"),
        (dict(bands=[]), "positive.bands (count) must be between 1 and 16, got 0"),
        (dict(bands=[(0.01, 0.02, 1.0)] * 17), "positive.bands (count) must be between 1 and 16, got 17"),
        (dict(bands=[(0.005, 0.02, 10.0)]), "positive.bands[0].rise_start (r) must be finite and >= 0.01"),
        (dict(negative_bands=[(0.01, 0.02, 10.0), (0.015625, 0.03, 1.0)]),
         "negative.bands[1].rise_start (r) must be finite and >= 0.02 (the previous band's end), got 0.015625"),
        (dict(bands=[(0.02, 0.02, 10.0)]), "positive.bands[0].end (x) must be finite and > rise_start 0.02"),
        (dict(negative_bands=[(0.01, 0.02, float("nan"))]), "negative.bands[0].level (F) must be finite and > 0"),
        (dict(shape=0.0), "shape (S) must be finite and > 0, got 0"),
    ],
)
def test_bad_bands_name_the_field_and_value(kwargs, words):
    given = dict(stiffness=100.0, linear_limit=0.01, bands=[(0.01, 0.02, 10.0)]) | kwargs
    given = {name: [ag.Band(*band) for band in value] if name.endswith("bands") else value
             for name, value in given.items()}
    with pytest.raises(ag.ConfigError) as info:
        ag.Bands(**given)
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)
