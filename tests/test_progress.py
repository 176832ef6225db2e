"""agonist.app.progress: a bar shows done of total, the time elapsed and the ETA."""

import io
import re

from agonist.app.progress import TICKS, ProgressBar


def shown(options: dict, calls) -> list:
    """The bar's lines after each ``(done, total)`` of ``calls`` (tqdm redraws with a carriage return)."""
    buffer = io.StringIO()
    with ProgressBar(file=buffer, mininterval=0, **options) as bar:
        for done, total in calls:
            bar(done, total)
    return [line.strip() for line in re.split(r"[\r\n]", buffer.getvalue()) if line.strip()]


def test_a_sweep_bar_shows_the_eta():
    lines = shown({"desc": "sweep crank", "unit": "run", "leave": True}, [(0, 12), (3, 12), (12, 12)])
    assert lines[0].startswith("sweep crank:") and "0/12" in lines[0] and "ETA ?" in lines[0]
    middle = next(line for line in lines if "3/12" in line)
    assert re.search(r"\[\d{2}:\d{2} elapsed, ETA \d{2}:\d{2}, ", middle), middle
    assert re.search(r"12/12 \[\d{2}:\d{2} elapsed, ETA 00:00", lines[-1]), lines[-1]


def test_a_simulation_bar_counts_ticks_in_thousands_with_the_eta():
    options = {key: value for key, value in TICKS.items() if key != "mininterval"}
    lines = shown(options, [(0, 20000), (5000, 20000)])
    assert re.search(r"5\.00k/20\.0k \[\d{2}:\d{2} elapsed, ETA (\d{2}:\d{2}|\?)", lines[-1]), lines[-1]


def test_a_bar_keeps_its_own_layout_when_given_one():
    lines = shown({"bar_format": "{n_fmt} of {total_fmt}"}, [(2, 4)])
    assert lines[-1] == "2 of 4"
