"""`agonist reproduce zones` on a short run: its table, the derivation written before the runs, no
tick with a link's true geometry inside the box with the zones (with and without pushes) while
the zone-free runs pass through it, tracking compared outside the box's shadow on the same ticks,
and a barrier that the derivation says cannot hold the pushes refused before anything runs."""

import json
import re

import numpy as np
import pytest

from agonist.app import registry
from agonist.app.cli import main
from agonist.app.harness import arm_on_path
from agonist.app.runs import read_trace
from agonist.app.studies import zones as study
from agonist.errors import ConfigError

SHORT = {"run.duration_s": 6.0}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("zones")
    config = registry.resolve("zones", SHORT)
    return config, out, registry.get("zones").run(config, out, False, workers=2)


def test_the_short_run_prints_its_table_with_no_tick_inside_the_box(short_run):
    config, out, result = short_run
    runs = {label: result.metrics[label] for label, _, _ in study.CASES}
    for label, zones, pushes in study.CASES:
        metrics = runs[label]
        summary = json.loads((out / study.folder(label) / "summary.json").read_text())["metrics"]
        assert summary["ticks_inside"] == metrics["ticks_inside"]
        assert (metrics["pushes"] > 0) == pushes
        if zones:
            assert metrics["ticks_inside"] == 0 and metrics["min_distance_mm"] > 0.0, label
            assert metrics["energy_bounded"], label
        else:
            assert metrics["ticks_inside"] > 0, f"{label}: the box is across the path"
        assert np.isfinite(metrics["rmse_ratio"]) and metrics["rmse_outside_shadow_mm"]["norm"] > 0.0
    assert runs["zone-free"]["rmse_ratio"] == runs["zone-free + pushes"]["rmse_ratio"] == 1.0
    assert runs["zones + pushes"]["max_barrier_force_n"] > 0.0, "the pushes drive a link into the barrier's margin"
    report = (out / "report.md").read_text()
    assert report.index("### The margin against the pushes") < report.index("### The box's shadow") \
        < report.index("| zones + pushes |")
    assert "Verdict: holds" in report and (out / "zone_distance.png").stat().st_size > 10_000
    assert result.metrics["barrier_margin"]["derivation"]["holds"]


def test_the_distance_is_measured_on_the_true_state(short_run):
    """The recorded per-tick distance is MuJoCo's on the trace's true q, not the capsules' clearance
    the controller saw through the noisy encoders."""
    config, out, _ = short_run
    trace = read_trace(out / study.folder("zones + pushes") / "trace.parquet")
    variant = study.case_config(config, study.CASES[2])
    world = arm_on_path.plant_from(variant["plant"]).world(arm_on_path.arm(config).path, 1000.0,
                                                          obstacles=arm_on_path._obstacles(variant))
    ticks = np.arange(0, len(trace), 97)
    again = world.geom_distances("keep_out", trace["q"][ticks]).min(axis=1)
    np.testing.assert_allclose(trace["truth.zone_distance"][ticks], again, atol=1e-12)
    believed = np.asarray(trace["task.zones.clearance"]).min(axis=1)
    assert not np.allclose(believed, trace["truth.zone_distance"]), "the controller's clearance is its own"


def test_the_shadow_holds_the_ticks_where_the_projection_moves_the_target():
    config, plan_ = arm_on_path.plan_arm(registry.resolve("zones", SHORT))
    hidden = study.shadow(config, plan_, 0.12)
    box = arm_on_path.zone_config.zones_from(config)[0]
    targets = plan_.references["flange"].positions
    near = np.array([box.signed_distance(point)[0] < 0.12 for point in targets])
    assert near.any() and np.all(hidden[near]), "every tick whose target is moved is in the shadow"
    widen = int(round(config["shadow"]["settle_s"] * plan_.rate))
    first = np.flatnonzero(near)[0]
    assert hidden[max(first - widen, 0)] and not hidden[first - widen - 1], "widened by settle_s"


def test_a_barrier_that_cannot_hold_the_pushes_is_refused_before_the_runs(tmp_path, capsys):
    config = registry.resolve("zones", {**SHORT, "zone_barrier.max_force_n": 50.0})
    refusal = r"zone_barrier \(margin_m = 0.05, max_force_n = 50\).*needs F_max > 2 P = 60 N"
    with pytest.raises(ConfigError, match=refusal):
        registry.get("zones").run(config, tmp_path, False, workers=1)
    assert not list(tmp_path.iterdir()), "nothing ran"
    assert main(["check", "zones", "--set", "zone_barrier.max_force_n=50"]) == 2
    assert re.search(refusal, capsys.readouterr().err)
    assert main(["check", "zones", "--set", "zone_barrier.margin_m=0.03"]) == 2
    needed = re.search(r"beyond delta = 30.0 mm: it needs delta >= ([0-9.]+) mm", capsys.readouterr().err)
    assert needed and float(needed.group(1)) > 30.0
    assert main(["check", "zones"]) == 0
    with pytest.raises(ConfigError, match="exactly one keep-out box"):
        study.keep_out_box({"zones": []})
