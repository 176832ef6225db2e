"""Property-based tests of the configuration layer: any generated ``--set`` or TOML file either
passes validation or ``agonist check`` exits 2 with one line naming the field; a few valid
generated configurations also run, briefly."""

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agonist.app import registry
from agonist.app.cli import main
from agonist.app.config import flatten

EXPERIMENTS = sorted(registry.experiments())
FIELDS = {name: sorted(flatten(registry.get(name).defaults())) for name in EXPERIMENTS}
CHECKS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

words = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_-0123456789", min_size=1, max_size=12)
scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12), st.booleans(),
                    words, st.sampled_from(["full", "auto", "preset", "papers", "original", "box"]))
values = st.one_of(scalars, st.lists(scalars, max_size=8))


def toml_value(value) -> str:
    """``value`` written as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return ("nan" if math.isnan(value) else "inf" if value > 0 else "-inf") if not math.isfinite(value) \
            else repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(key)} = {toml_value(item)}" for key, item in value.items()) + "}"
    return str(value)


def _non_finite(value) -> bool:
    """A NaN or an infinity, or a list holding one: no field of any configuration takes it."""
    if isinstance(value, list):
        return any(_non_finite(item) for item in value)
    return isinstance(value, float) and not math.isfinite(value)


@st.composite
def overrides(draw):
    """(experiment, dotted field of it or a near miss, a value)."""
    name = draw(st.sampled_from(EXPERIMENTS))
    path = draw(st.one_of(st.sampled_from(FIELDS[name]), st.sampled_from(FIELDS[name]).map(lambda p: p + "x")))
    return name, path, draw(values)


def assert_checked(capsys, code: int, path: str) -> None:
    captured = capsys.readouterr()
    assert code in (0, 2), captured
    assert "Traceback" not in captured.err
    if code == 2:
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1, lines
        assert path in lines[0], (path, lines[0])
    else:
        assert captured.out.strip().startswith("agonist: OK")


@CHECKS
@given(overrides())
def test_any_set_passes_or_is_refused_in_one_line_naming_the_field(capsys, override):
    name, path, value = override
    code = main(["check", name, "--set", f"{path}={toml_value(value)}"])
    assert_checked(capsys, code, path)
    if path not in FIELDS[name] or _non_finite(value):  # what no field accepts must be refused
        assert code == 2, (name, path, value)
    if code == 0:
        config = registry.resolve(name, {path: value})
        assert flatten(config)[path] == value or (isinstance(value, int) and flatten(config)[path] == float(value))


@CHECKS
@given(st.sampled_from(EXPERIMENTS).flatmap(
    lambda name: st.tuples(st.just(name), st.dictionaries(st.sampled_from(FIELDS[name]), values, min_size=1,
                                                          max_size=3))))
def test_any_toml_file_passes_or_is_refused_in_one_line_naming_a_field(capsys, tmp_path_factory, generated):
    name, fields = generated
    tables: dict = {}
    for path, value in fields.items():
        table, _, key = path.rpartition(".")
        tables.setdefault(table, {})[key] = value
    lines = [f'experiment = "{name}"'] + [f"{key} = {toml_value(value)}" for key, value in tables.pop("", {}).items()]
    for table, entries in tables.items():
        lines += [f"[{table}]"] + [f"{key} = {toml_value(value)}" for key, value in entries.items()]
    path = tmp_path_factory.mktemp("toml") / "generated.toml"
    path.write_text("\n".join(lines) + "\n")
    code = main(["check", str(path)])
    captured = capsys.readouterr()
    assert code in (0, 2) and "Traceback" not in captured.err
    if code == 2:
        message = captured.err.strip().splitlines()
        assert len(message) == 1
        assert any(field in message[0] for field in fields) or "not valid TOML" in message[0], message


valid_figure8 = st.fixed_dictionaries({
    "run.rate_hz": st.sampled_from([250.0, 500.0, 1000.0]),
    "run.duration_s": st.floats(0.02, 0.06),
    "run.rules": st.sampled_from([["original"], ["antagonist"]]),
    "run.seed": st.integers(0, 2**32 - 1),
    "end_effector.translation.stiffness": st.floats(1000.0, 8000.0),
    "law.damping_translation": st.floats(0.0, 50.0),
    "plant.preset": st.sampled_from(["papers", "hardware"]),
})


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(valid_figure8)
def test_valid_generated_configurations_run(capsys, tmp_path_factory, generated):
    arguments = [item for path, value in generated.items() for item in ("--set", f"{path}={toml_value(value)}")]
    out = tmp_path_factory.mktemp("run")
    assert main(["check", "figure8", *arguments]) == 0
    assert main(["reproduce", "figure8", *arguments, "--out", str(out), "--no-progress"]) == 0
    rule = generated["run.rules"][0]
    summary = json.loads((out / rule / "summary.json").read_text())
    assert summary["config"]["run"]["rate_hz"] == generated["run.rate_hz"]
    assert (out / "report.md").is_file()
    capsys.readouterr()


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_packaged_fields_reset_to_their_defaults_are_accepted(capsys, name):
    defaults = flatten(registry.get(name).defaults())
    arguments = [item for path, value in defaults.items() for item in ("--set", f"{path}={toml_value(value)}")]
    assert main(["check", name, *arguments]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("name, reason", [("singularity", "LWR 4+'s figure-of-8 posture"),
                                          ("crank", "written for the packaged KUKA models")])
def test_an_experiment_written_for_given_arms_refuses_another_at_check_with_the_reason(name, reason, capsys):
    from agonist.app.cli import main

    assert main(["check", name, "--set", "run.robot=panda"]) == 2
    error = capsys.readouterr().err
    assert "field 'run.robot' = \"panda\"" in error and reason in error, error
