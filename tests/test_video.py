"""agonist.app.reports.video: a 1 s figure-of-8 run rendered offscreen with MuJoCo and written as an MP4 that
decodes, has a frame per 1/fps of the run at the size asked, shows the arm moving, and draws the
reference path and the tracked point's trail in their colours."""

import sys

import mujoco
import numpy as np
import pytest

from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from extras import needed
from offscreen import require_offscreen_opengl

video = needed("agonist.app.reports.video")
imageio = needed("imageio.v2")

DURATION_S, FPS, WIDTH, HEIGHT = 1.0, 30.0, 320, 240


@pytest.fixture(scope="module")
def offscreen_opengl():
    """A skip where there is no offscreen OpenGL (a failure in CI: .ci/run installs EGL)."""
    require_offscreen_opengl()


@pytest.fixture(scope="module")
def short_run(offscreen_opengl):
    """A 1 s figure-of-8 run with one rule, where a video can be rendered: (config, plan, RuleRun)."""
    config = registry.resolve("figure8", {"run.duration_s": DURATION_S, "run.rules": ["antagonist"]})
    plan = arm_on_path.plan(config, Robot.from_mjcf(models.path(config["run"]["robot"])))
    return config, plan, arm_on_path.simulate_rule(config, plan, "antagonist")


def frames_of(path) -> np.ndarray:
    with imageio.get_reader(str(path)) as reader:
        return np.array([frame for frame in reader])


def near(frames: np.ndarray, rgba, tolerance: int = 60) -> np.ndarray:
    """Which pixels are within ``tolerance`` of the colour ``rgba`` (0..1) in every channel."""
    target = np.round(np.asarray(rgba[:3]) * 255).astype(int)
    return np.all(np.abs(frames.astype(int) - target) <= tolerance, axis=-1)


def test_the_video_of_a_run_shows_its_path_and_trail(short_run, tmp_path):
    config, plan, result = short_run
    frame = config["end_effector"]["frame"]
    path = video.write_run_video(tmp_path / "run.mp4", result.world, result.trace, plan.references[frame].positions,
                                 trail=frame, fps=FPS, width=WIDTH, height=HEIGHT)
    assert path == tmp_path / "run.mp4" and path.stat().st_size > 0
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name], "written through a temporary file"
    frames = frames_of(path)
    duration = result.trace["time"][-1] - result.trace["time"][0]
    assert abs(len(frames) - duration * FPS) <= 1
    assert frames.shape[1:] == (HEIGHT, WIDTH, 3)
    assert near(frames[-1], video.PATH_RGBA).sum() > 20, "the reference path is drawn in its colour"
    assert near(frames[-1], video.TRAIL_RGBA).sum() > 20, "the end-effector's trail is drawn in its colour"
    assert near(frames[0], video.TRAIL_RGBA).sum() < near(frames[-1], video.TRAIL_RGBA).sum(), "the trail grows"


def test_the_arm_moves_between_the_first_and_the_last_frame(short_run, tmp_path):
    _, _, result = short_run
    q, times = result.trace["q"], result.trace["time"]
    frames = frames_of(video.write_video(tmp_path / "arm.mp4", result.world.model, q, times, fps=FPS, width=WIDTH,
                                         height=HEIGHT))
    assert np.abs(frames[0].astype(int) - frames[-1]).sum(axis=-1).max() > 100, "the arm's pixels change"
    still = frames_of(video.write_video(tmp_path / "still.mp4", result.world.model, np.repeat(q[:1], len(q), 0),
                                        times, fps=FPS, width=WIDTH, height=HEIGHT))
    moved = np.abs(frames[0].astype(int) - frames[-1]).sum()
    assert np.abs(still[0].astype(int) - still[-1]).sum() < moved / 10, "a still arm gives (nearly) still frames"


@pytest.mark.parametrize("duration, fps", [(0.5, 30.0), (1.0, 24.0), (0.999, 30.0), (2.0, 7.0)])
def test_frame_indices_show_the_last_sample_at_or_before_each_frame_time(duration, fps):
    times = np.arange(int(round(duration * 1000))) / 1000.0
    indices = video.frame_indices(times, fps)
    assert len(indices) == int(np.floor((times[-1] - times[0]) * fps + 1e-9)) + 1
    assert abs(len(indices) - duration * fps) <= 1
    frame_times = np.arange(len(indices)) / fps
    assert np.all(times[indices] <= frame_times + 1e-12)
    assert np.all(np.diff(indices) > 0)
    following = np.minimum(indices + 1, len(times) - 1)
    assert np.all((times[following] > frame_times) | (following == indices))


BAD = {
    "q of the wrong width": ({"q": np.zeros((5, 3))}, ["q", "(5, 3)"]),
    "times of another length": ({"times": np.arange(4) / 1000.0}, ["q", "len(times) = 4"]),
    "decreasing times": ({"times": -np.arange(5) / 1000.0}, ["times"]),
    "fps 0": ({"fps": 0}, ["fps", "0"]),
    "an odd width": ({"width": 321}, ["width", "321"]),
    "a tiny height": ({"height": 8}, ["height", "8"]),
    "a path of 2-D points": ({"path_points": np.zeros((4, 2))}, ["path_points", "(4, 2)"]),
    "an unknown trail": ({"trail": "nowhere"}, ["trail", "nowhere"]),
    "q not finite from the start": ({"q": np.full((5, 7), np.nan)}, ["q", "finite"]),
    "an unknown camera": ({"camera": "nowhere"}, ["camera", "nowhere"]),
    "a camera with an unknown key": ({"camera": {"zoom": 2}}, ["camera", "zoom"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_a_config_error_naming_the_field_and_value(case, tmp_path):
    model = mujoco.MjModel.from_xml_path(str(models.path("kuka_lwr4")))
    arguments = {"q": np.zeros((5, model.nq)), "times": np.arange(5) / 1000.0}
    change, words = BAD[case]
    arguments.update(change)
    q, times = arguments.pop("q"), arguments.pop("times")
    with pytest.raises(ConfigError) as raised:
        video.write_video(tmp_path / "bad.mp4", model, q, times, **arguments)
    for word in words:
        assert word in str(raised.value), (case, str(raised.value))
    assert not (tmp_path / "bad.mp4").exists()


def test_without_imageio_the_error_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    with pytest.raises(ImportError, match=r"pip install 'agonist\[experiments\]'"):
        video.write_video(tmp_path / "x.mp4", None, np.zeros((2, 7)), np.arange(2.0))


def test_without_an_offscreen_opengl_the_error_names_each_backend(monkeypatch):
    def refuse(name):
        raise ImportError(f"no mujoco.{name} here")

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(video, "_backend", refuse)
    with pytest.raises(RuntimeError) as raised:
        video.gl_context(64, 64)
    for backend in video.BACKENDS:
        assert f"{backend}: ImportError: no mujoco.{backend} here" in str(raised.value)
    assert "MUJOCO_GL" in str(raised.value)


def test_path_dots_are_evenly_spaced_along_the_arc():
    corner = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, 0.4, 0.0]])  # 0.7 m of arc
    dots = video.dots_along(corner, 0.05)
    assert len(dots) == 15 and np.allclose(dots[0], corner[0])
    along = np.concatenate([dots[dots[:, 1] == 0][:, 0], 0.3 + dots[dots[:, 1] > 0][:, 1]])
    assert np.allclose(np.diff(along), 0.05)
    capped = video.dots_along(corner, 1e-6, most=8)
    assert len(capped) == 8 and np.allclose(capped[-1], corner[-1])


def test_a_run_that_diverged_is_shown_up_to_its_first_non_finite_row(offscreen_opengl, tmp_path):
    model = mujoco.MjModel.from_xml_path(str(models.path("kuka_lwr4")))
    times = np.arange(0.0, 1.0, 0.01)
    q = np.outer(times, np.ones(model.nq))
    q[60:] = np.nan
    frames = frames_of(video.write_video(tmp_path / "diverged.mp4", model, q, times, fps=10, width=64, height=48))
    assert abs(len(frames) - 0.6 * 10) <= 1 and np.all(np.isfinite(frames))
