"""Ctrl-C with a real SIGINT: `agonist reproduce figure8` interrupted while its second rule runs
keeps the first rule's results whole, writes the interrupted rule's summary marked so, says so
in its report and exit code, and leaves no partial file (every file is written by a rename)."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: PNG files start with this signature and end with an IEND chunk (its 4 type bytes + CRC).
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_END = b"IEND\xaeB`\x82"


def strict_json(path: Path):
    """The file's JSON, refusing the bare NaN/Infinity that Python's json would accept."""
    def refuse(constant):
        raise ValueError(f"{path}: bare {constant} is not JSON")
    return json.loads(path.read_text(), parse_constant=refuse)


def wait_for(path: Path, process: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        if process.poll() is not None:
            pytest.fail(f"the run ended (exit {process.returncode}) before {path} was written")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"{path} was not written within {timeout_s} s")
        time.sleep(0.02)


def test_sigint_mid_run_keeps_what_finished_and_says_so(tmp_path):
    out = tmp_path / "figure8"
    # a shell without job control starts background jobs with SIGINT ignored, and a child inherits
    # that (Python then installs no KeyboardInterrupt handler): the run gets the default, as at a terminal
    process = subprocess.Popen([sys.executable, "-m", "agonist.app.cli", "reproduce", "figure8", "--out", str(out),
                                "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    rules = ["original", "antagonist"]
    wait_for(out / rules[0] / "summary.json", process, timeout_s=300)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, f"exit {process.returncode}\n{stdout}\n{stderr}"
    assert "Traceback" not in stderr, stderr

    finished = strict_json(out / rules[0] / "summary.json")
    assert not finished["interrupted"], "the rule that finished before the signal is whole"
    report = (out / "report.md").read_text()
    assert "interrupted" in report.lower(), report
    assert "NO (interrupted)" in report, "the run the signal stopped reads as no pass"
    stopped = out / rules[1] / "summary.json"
    if stopped.exists():  # the signal came while the second rule ran (not before it began)
        summary = strict_json(stopped)
        assert summary["interrupted"] and summary["run"]["interrupted"]
        assert summary["run"]["ticks_completed"] < summary["run"]["ticks"]

    leftovers = [path for path in out.rglob("*") if ".tmp" in path.name]
    assert not leftovers, f"partial files left: {leftovers}"
    for figure in out.rglob("*.png"):
        data = figure.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and data.endswith(PNG_END), f"{figure} is truncated"
    for summary in out.rglob("summary.json"):
        strict_json(summary)
