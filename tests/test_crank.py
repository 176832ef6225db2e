"""Paper 002 in short runs: the crank's conflict with and without projection, the constraint's
normal force, the planar arm's nullspace claim, and bad cases refused."""

import pytest

import agonist as ag
from agonist.app import registry
from agonist.app.studies.paper002 import planar_point, point


def crank(**case):
    return point(registry.resolve("crank", {"run.revolutions": 2, **{f"case.{k}": v for k, v in case.items()}}))


def test_one_d_nullspace_projection_conflicts_less_than_superposition():
    superposition = crank(composition="superposition", nullspace=1, condition="standard")
    projection = crank(composition="identity", nullspace=1, condition="standard")
    assert superposition["finite"] and projection["finite"]
    assert projection["radial_rmse_mm"] < 0.5 * superposition["radial_rmse_mm"]
    assert superposition["mean_radius_mm"] < projection["mean_radius_mm"] <= 101.0, \
        "the joint impedance pulls the superimposed hand inwards"


def test_constrained_projection_presses_with_the_expected_normal_force():
    constrained = crank(composition="mass", nullspace=1, condition="fast", constrained=True)
    assert constrained["mean_normal_force_n"] == pytest.approx(20.93, abs=1.5)
    assert constrained["normal_force_rmse_n"] < 3.0


def test_fic_composition_runs_and_tracks():
    fic = crank(composition="fic", nullspace=4, condition="fast")
    assert fic["finite"] and fic["radial_rmse_mm"] < 30.0


def test_planar_zero_d_nullspace_conflicts_more_than_one_d():
    config = registry.resolve("planar", {"run.rate_hz": 500.0})  # 250 Hz is unstable with Table IV's gains
    zero, _ = planar_point({**config, "case": {"nullspace": 0}})
    one, _ = planar_point({**config, "case": {"nullspace": 1}})
    assert zero["x_rmse_mm"] > 2 * one["x_rmse_mm"]


@pytest.mark.parametrize("override, text", [
    ({"case.composition": "inverse"}, "'case.composition' = \"inverse\": must be one of"),
    ({"case.nullspace": 2}, "'case.nullspace' = 2: must be one of 1, 4"),
    ({"case.condition": "slow"}, "'case.condition' = \"slow\": must be one of"),
])
def test_bad_cases_are_refused(override, text):
    with pytest.raises(ag.ConfigError, match=text):
        point(registry.resolve("crank", override))


def test_frankas_damped_nullspace_sits_between_projection_and_superposition():
    """Franka's example projects the joint impedance with a damped pseudo-inverse (lambda 0.2): as
    lambda -> 0 it is the W = I projector, as lambda grows it lets the whole joint torque through
    (superposition). Its conflict with the crank lies between the two."""
    names = ("identity", "franka", "superposition")
    runs = {name: crank(composition=name, nullspace=1, condition="fast") for name in names}
    assert all(run["finite"] for run in runs.values())
    projected, damped, superimposed = (runs[name]["radial_rmse_mm"] for name in names)
    assert projected < damped < superimposed
