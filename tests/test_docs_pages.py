"""The results pages of the documentation site are the run's own output (agonist.app.reports.docs_pages)."""

import json
import re

import pytest
from PIL import Image

from agonist.app.cli import main
from agonist.app.experiment import RunResult
from agonist.app.reports.docs_pages import caption, command_line, figure_name, promote_headings, write_page


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A short figure-of-8 run, one rule, written as a docs page by the command line."""
    root = tmp_path_factory.mktemp("docs_page")
    out, docs = root / "run", root / "docs"
    argv = ["reproduce", "figure8", "--duration", "2", "--rule", "antagonist", "--out", str(out),
            "--no-progress", "--docs", str(docs)]
    assert main(argv) == 0
    return out, docs


def test_the_page_holds_the_runs_metrics(short_run):
    out, docs = short_run
    page = (docs / "figure8.md").read_text()
    metrics = json.loads((out / "antagonist" / "summary.json").read_text())["metrics"]
    for axis in "xyz":
        assert f"| {metrics['ee_rmse_mm'][axis]:.2f} |" in page
    assert f"{metrics['max_torque_rate_nm_per_s']:.0f}" in page
    assert page.startswith("# figure8\n")
    assert (out / "report.md").read_text().split("\n", 1)[1].strip() in page


def test_the_page_names_the_command_without_docs_and_the_revision(short_run):
    out, docs = short_run
    page = (docs / "figure8.md").read_text()
    command = re.search(r"`(agonist reproduce [^`]*)`", page).group(1)
    assert "--docs" not in command and "--rule antagonist" in command and "--duration 2" in command
    revision = json.loads((out / "antagonist" / "summary.json").read_text())["git_revision"]
    assert f"revision `{revision}`" in page


def test_the_page_shows_every_figure_the_run_drew(short_run):
    out, docs = short_run
    page = (docs / "figure8.md").read_text()
    drawn = sorted(path.relative_to(out) for path in out.rglob("*.png"))
    assert drawn
    for path in drawn:
        name = "-".join(path.parts)
        with Image.open(docs / "figure8" / name) as copied, Image.open(out / path) as drawn_image:
            assert copied.format == "PNG" and copied.size == drawn_image.size
        assert f"](figure8/{name})" in page


def test_a_rewrite_removes_the_figures_of_the_previous_run(tmp_path):
    (tmp_path / "docs" / "demo").mkdir(parents=True)
    stale = tmp_path / "docs" / "demo" / "old.png"
    stale.write_bytes(b"old")
    figure = tmp_path / "out" / "a" / "new.png"
    figure.parent.mkdir(parents=True)
    Image.new("RGB", (4, 3), (10, 200, 30)).save(figure)
    result = RunResult({"a": {"value": 1}}, "## demo\n\n### part\n\n| value |\n|---|\n| 1 |\n", [figure])
    page = write_page("demo", result, tmp_path / "docs", "agonist reproduce demo", tmp_path / "out",
                      revision="abc", versions={})
    assert not stale.exists()
    with Image.open(tmp_path / "docs" / "demo" / "a-new.png") as copied:
        assert copied.size == (4, 3) and copied.convert("RGB").getpixel((1, 1)) == (10, 200, 30)
    text = page.read_text()
    assert text.startswith("# demo\n") and "\n## part\n" in text and "| 1 |" in text


def test_an_interrupted_run_is_refused(tmp_path):
    result = RunResult({"a": {"interrupted": True}}, "## demo\n", [])
    with pytest.raises(ValueError, match="interrupted"):
        write_page("demo", result, tmp_path, "agonist reproduce demo", revision="abc", versions={})
    assert not (tmp_path / "demo.md").exists()


def test_command_line_drops_only_the_docs_option():
    argv = ["reproduce", "line", "--docs", "d", "--rate", "333.3"]
    assert command_line(argv) == "agonist reproduce line --rate 333.3"
    assert command_line(["reproduce", "line", "--docs=d"]) == "agonist reproduce line"


def test_headings_move_up_one_level_outside_code():
    title, body = promote_headings("## name\n\n### table\n\n```\n## kept\n```\n#### deeper\n")
    assert title == "name"
    assert body.splitlines() == ["## table", "", "```", "## kept", "```", "### deeper"]
    assert promote_headings("no heading\n") == (None, "no heading")


def test_figure_names_are_flat_and_captioned(tmp_path):
    path = tmp_path / "original" / "end_effector.png"
    assert figure_name(path, tmp_path) == "original-end_effector.png"
    assert figure_name(path, tmp_path / "elsewhere") == "end_effector.png"
    assert caption("original-end_effector.png") == "original: end effector"
    assert caption("torques.png") == "torques"


def test_the_figure8_page_holds_the_numbers_a_rerun_gives(tmp_path):
    """The results page of paper 000's figure-of-8 against a full rerun (about 10 s): its table is
    the report the run prints, to the last digit shown, so a change of the numbers cannot leave the
    page stale."""
    from pathlib import Path

    from agonist.app import registry

    experiment = registry.get("figure8")
    report = experiment.run(experiment.resolve({}), tmp_path, False).report
    page = (Path(__file__).resolve().parents[1] / "docs" / "results" / "figure8.md").read_text()
    table = [line for line in report.splitlines() if line.startswith("|")]
    assert table and table == [line for line in page.splitlines() if line.startswith("|")], \
        "docs/results/figure8.md is stale: rerun agonist reproduce figure8 --docs docs/results"
