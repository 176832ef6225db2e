"""agonist studio end to end: the simulated arm on the hardware plant behind the output stage, its
page served by viser, driven by a scripted client over the page's websocket as a browser drives
it, and loaded by Debian's headless chromium.

- a gain changed on the page reaches the running controller (its telemetry's storage stiffness
  on the retuned axes, and only those) and a push pressed on the page is in the recorded trace;
- an infeasible gain is refused on the page with the field and the value, and the run goes on;
- "save run" writes the run folder and report.html that ``agonist reproduce`` writes;
- the browser loads the page with no console error (warnings are allowed: the three.js that viser
  bundles warns of its own deprecated clock), and its screenshot shows the arm (pixels of the
  arm's colour) where the arm is drawn and not where it is hidden.
"""

import json
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from extras import needed
from test_html_report import chromium
from test_studio_remote import free_port, until

viser = needed("viser")

from agonist.app.studio.page import ARM_COLOUR, Page  # noqa: E402
from agonist.app.studio.remote import StudioClient  # noqa: E402
from agonist.app.studio.session import Session, StudioSettings  # noqa: E402


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    """A running session of the default settings and its page on a free port."""
    session = Session(StudioSettings(history=20.0)).start()
    page = Page(session, port=free_port(), out=tmp_path_factory.mktemp("studio"))
    yield session, page
    page.close()
    session.close()


def storage_stiffness(session: Session) -> np.ndarray:
    return session.snapshot().telemetry["task.end_effector.storage_stiffness"]


def test_a_gain_and_a_push_from_the_page_reach_the_run(studio):
    session, page = studio
    assert until(lambda: session.snapshot() is not None and session.time > 0.5)
    before = storage_stiffness(session).copy()
    with StudioClient(page.url) as client:
        client.set("profile", "end-effector translation")
        client.set("K0", 2000.0)
        client.press("apply gains")
        assert until(lambda: "gains applied" in page._message.content), page._message.content
        assert [profile.stiffness for profile in session.tasks["end_effector"].law.profiles[:3]] == [2000.0] * 3
        assert until(lambda: not np.allclose(storage_stiffness(session)[:3], before[:3]))
        np.testing.assert_allclose(storage_stiffness(session)[3:], before[3:], rtol=1e-9)  # rotation left alone
        client.set("push force [N]", 35.0)
        client.set("push direction", "-y")
        client.press("push")
        assert until(lambda: any(event.what.startswith("push") for event in session.events))
    time.sleep(0.5)
    trace = session.live.trace().result(timeout=10)
    pushed = trace["push_force"][np.linalg.norm(trace["push_force"], axis=1) > 0]
    np.testing.assert_allclose(pushed, np.tile([0.0, -35.0, 0.0], (len(pushed), 1)))
    assert len(pushed) == pytest.approx(0.3 * session.plan.rate, abs=2)  # the page's 0.3 s push
    assert session.status()["fault"] == "none" and session.live.error is None


def test_an_infeasible_gain_is_refused_on_the_page_with_the_field_and_the_run_goes_on(studio):
    session, page = studio
    stiffness = [profile.stiffness for profile in session.tasks["elbow"].law.profiles]
    with StudioClient(page.url) as client:
        client.set("profile", "elbow translation")
        elbow_x0 = 1e3 * session.gains("elbow", "translation")["linear_limit"]
        assert until(lambda: client.value("x0 [mm or mrad]") == pytest.approx(elbow_x0))  # the page showed it
        client.set("x_b [mm or mrad]", 1.0)  # below x0: the band would be empty
        client.press("apply gains")
        assert until(lambda: "refused" in page._message.content), page._message.content
    assert "elbow.translation.saturation" in page._message.content and "0.001" in page._message.content
    assert [profile.stiffness for profile in session.tasks["elbow"].law.profiles] == stiffness
    ticks = session.live.ticks
    assert until(lambda: session.live.ticks > ticks + 100) and session.live.error is None


def test_save_run_writes_the_run_folder_and_report(studio, tmp_path):
    session, page = studio
    with StudioClient(page.url) as client:
        client.press("save run")
        assert until(lambda: "saved:" in page._message.content, timeout=30), page._message.content
    report = page._message.content.split("saved: ", 1)[1].strip()
    folder = Path(report).parent
    summary = json.loads((folder / "run" / "summary.json").read_text())
    assert (folder / "run" / "trace.parquet").stat().st_size > 0 and (folder / "report.md").exists()
    assert summary["metrics"]["max_torque_rate_nm_per_s"] > 0 and summary["run"]["loop"] == "live"
    page_text = (folder / "report.html").read_text()
    assert "studio" in page_text and "studio.png" in page_text and (folder / "run" / "studio.png").stat().st_size


def arm_pixels(png) -> int:
    """Pixels near the arm's colour (shading darkens and lightens it) in a screenshot's 3D view:
    left of the control panel, below the browser's notice of software WebGL (orange too)."""
    import imageio.v3 as iio

    image = iio.imread(png)[160:, :1000, :3].astype(int)
    hue = image / np.maximum(image.max(axis=2, keepdims=True), 1)
    target = np.asarray(ARM_COLOUR) / max(ARM_COLOUR)
    return int(np.count_nonzero((np.abs(hue - target).max(axis=2) < 0.12) & (image.max(axis=2) > 80)))


#: The page has loaded: its control panel shows the gains' button (the scene arrives before it).
LOADED = "document.body.innerText.includes('apply gains')"


def test_a_headless_browser_loads_the_page_with_no_error_and_shows_the_arm(studio, tmp_path):
    from browser import Browser

    session, page = studio
    needed("imageio")
    with Browser(chromium(), tmp_path / "profile") as browser:
        browser.open(page.url)
        assert browser.until(LOADED), "the page did not load within 60 s"

        def pixels(name: str) -> int:
            browser.screenshot(tmp_path / name)
            return arm_pixels(tmp_path / name)

        # the scene fades in over frames, which software WebGL on a loaded machine draws slowly
        assert until(lambda: pixels("shown.png") > 2000, timeout=60), arm_pixels(tmp_path / "shown.png")
        shown = arm_pixels(tmp_path / "shown.png")
        for _geom, handle in page._meshes:
            handle.visible = False
        try:
            hidden = until(lambda: pixels("hidden.png") < shown / 20, timeout=20)
            if not hidden:  # a loaded machine can drop the page's websocket: the page again, from the server's scene
                browser.open(page.url)
                assert browser.until(LOADED), "the page did not load again within 60 s"
                hidden = until(lambda: pixels("hidden.png") < shown / 20, timeout=60)
            assert hidden, (shown, arm_pixels(tmp_path / "hidden.png"))
        finally:
            for _geom, handle in page._meshes:
                handle.visible = True
        assert not browser.errors, browser.errors  # warnings allowed: three.js's own deprecation notice is one


def test_agonist_studio_serves_the_page_until_ctrl_c(tmp_path):
    import os
    import signal
    import sys

    port = free_port()
    command = [sys.executable, "-c", "import sys; from agonist.app.cli import main; sys.exit(main())", "studio",
               "--port", str(port), "--out", str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        lines = []
        while not any(line.startswith("open http") for line in lines):
            line = process.stdout.readline()
            assert line, f"the studio ended: {process.stderr.read()[-2000:]}"
            lines.append(line)
        with StudioClient(f"http://127.0.0.1:{port}") as client:
            assert {"law", "K0", "push", "stop", "save run"} <= set(client.labels())
    finally:
        process.send_signal(signal.SIGINT)
        code = process.wait(30)
    assert code == 0, process.stderr.read()[-2000:]


@pytest.mark.paced
def test_a_franka_on_the_page_watched_then_commanded_through_libfranka():
    needed("pylibfranka")
    needed("franky_sim")
    from agonist.app.studio.franka_session import FrankaSession
    from agonist.robots import FrankySim

    with FrankySim() as robot:
        watched = FrankaSession(robot.address).start()
        page = Page(watched, port=free_port())
        try:
            with StudioClient(page.url) as client:
                assert "stop" in client.labels() and "K0" not in client.labels()  # no commands: no gains
                assert until(lambda: len(watched.snapshots) > 10)
                client.press("stop")
                assert until(lambda: any(event.what == "stop button" for event in watched.events))
        finally:
            page.close()
            watched.close()
        commanded = FrankaSession(robot.address, allow_commands=True).start()
        page = Page(commanded, port=free_port())
        try:
            assert until(lambda: commanded.snapshot() is not None and commanded.snapshot().telemetry, timeout=20)
            start = commanded.snapshot().q
            with StudioClient(page.url) as client:
                client.set("K0", 1500.0)
                client.press("apply gains")
                assert until(lambda: "gains applied" in page._message.content, timeout=60), page._message.content
                assert [p.stiffness for p in commanded.tasks["end_effector"].law.profiles[:3]] == [1500.0] * 3
                client.press("stop")
                assert until(lambda: commanded.status()["safe_phase"] in ("hold", "settled"))
            status = commanded.status()
            assert status["fault"] == "stop_requested" and status["libfranka_error"] is None
            assert np.abs(commanded.snapshot().q - start).max() < 0.05  # held where it was
        finally:
            page.close()
            commanded.close()
    assert commanded.error is None


def test_a_reset_builds_the_run_again_and_a_refused_one_leaves_it_running():
    session = Session(StudioSettings(paced=False, history=2.0)).start()
    try:
        assert until(lambda: session.live.ticks > 500)
        session.reset(law="papers", rule="original")
        assert session.config["law"]["kind"] == "papers" and session.config["run"]["rules"] == ["original"]
        assert until(lambda: session.live.ticks > 500) and session.live.error is None
        ticks = session.live.ticks
        with pytest.raises(ValueError, match="law must be one of"):
            session.reset(law="stiff")
        assert session.settings.law == "papers" and until(lambda: session.live.ticks > ticks + 500)
    finally:
        session.close()


def test_the_studio_refuses_commands_for_a_franka_it_was_not_given(capsys):
    from agonist.app.cli import main

    assert main(["studio", "--allow-commands"]) == 2
    assert "--allow-commands is for a Franka (--robot-ip IP)" in capsys.readouterr().err
    assert main(["studio", "--law", "stiff"]) == 2
    assert "invalid choice: 'stiff'" in capsys.readouterr().err


def test_hand_guiding_on_the_page_moves_the_target_with_a_push_on_the_flange_and_the_arm_stays():
    session = Session(StudioSettings(paced=False, hand_guiding=True, history=10.0)).start()
    try:
        assert until(lambda: session.time > 1.0)  # the observer's bias learnt, the soft start done
        before = session.snapshot().telemetry
        session.push("link7", [0.0, 20.0, 0.0], duration=0.5)
        assert until(lambda: session.time > 4.0)
        after = session.snapshot().telemetry
    finally:
        session.close()
    offset = after["task.end_effector.admittance_offset"] - before["task.end_effector.admittance_offset"]
    moved = after["task.end_effector.position"] - before["task.end_effector.position"]
    assert offset[1] > 0.02 and abs(offset[0]) < 0.2 * offset[1] and abs(offset[2]) < 0.2 * offset[1]
    assert moved[1] > 0.5 * offset[1], "the arm followed its moved target"
    assert not after["task.end_effector.admittance_engaged"] and session.status()["fault"] == "none"
