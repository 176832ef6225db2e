"""Videos of a run (the reproduction app's): the simulated arm replayed from a trace's joint
positions, rendered offscreen with MuJoCo, the reference path drawn in the scene as a dotted
line and the tracked point's trail as a solid line through it, written as an H.264 MP4 with imageio's bundled ffmpeg.

Rendering needs an offscreen OpenGL context: EGL (a GPU, or Mesa's software renderer), else
OSMesa. ``MUJOCO_GL=egl`` or ``MUJOCO_GL=osmesa`` picks one; without it both are tried.
"""

from __future__ import annotations

import copy
import importlib
import math
import os
from pathlib import Path
from typing import Any, Optional, Union

import mujoco
import numpy as np

from agonist.app.outputs import replacing
from agonist.errors import ConfigError
from agonist.validation import positive, whole

#: The reference path's colour (RGBA): a magenta no part of the project's models has.
PATH_RGBA = (1.0, 0.0, 1.0, 1.0)
#: The tracked point's trail colour (RGBA).
TRAIL_RGBA = (0.0, 0.8, 1.0, 1.0)
#: Sizes [pixels at the camera's point of interest]: the radius of the path's dots and their
#: spacing along it, and the radius of the trail's capsules. A trail that tracks the path runs
#: through the dots and shows between them.
PATH_DOT_PX, PATH_SPACING_PX, TRAIL_RADIUS_PX = 2.5, 9.0, 1.5
#: The most dots the reference path is drawn with (a longer path gets them further apart).
PATH_DOTS = 2000
#: The automatic camera's view direction [deg]: MuJoCo's free camera azimuth and elevation.
AZIMUTH_DEG, ELEVATION_DEG = 150.0, -20.0
#: The offscreen OpenGL backends tried in turn, as MUJOCO_GL names them.
BACKENDS = ("egl", "osmesa")
#: What to install for a video.
INSTALL = "pip install 'agonist[experiments]'"


def _writer_modules():
    """imageio (and its ffmpeg), or an ImportError saying how to install them."""
    try:
        import imageio.v2 as imageio

        importlib.import_module("imageio_ffmpeg")  # the ffmpeg binary imageio writes MP4 with
    except ImportError as error:
        raise ImportError(f"writing a video needs imageio and imageio-ffmpeg ({error.name} is missing): "
                          f"{INSTALL}") from error
    return imageio


def _backend(name: str):
    """The GLContext class of MuJoCo's offscreen backend ``name`` (egl or osmesa)."""
    return importlib.import_module(f"mujoco.{name}").GLContext


def gl_context(width: int, height: int):
    """A current offscreen OpenGL context of ``width`` x ``height`` pixels: the backend
    MUJOCO_GL names (egl or osmesa), else the first of BACKENDS that works; a RuntimeError
    listing why each failed when none does."""
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    backends = (chosen,) if chosen in BACKENDS else BACKENDS
    failures = []
    for backend in backends:
        try:
            context = _backend(backend)(width, height)
            context.make_current()
            return context
        except Exception as error:  # an import, a missing library or a display that will not open
            failures.append(f"{backend}: {type(error).__name__}: {error}")
    raise RuntimeError("no offscreen OpenGL for rendering a video (" + "; ".join(failures) + "); install EGL "
                       "(libegl1, with a GPU driver or Mesa) or OSMesa (libosmesa6), or set MUJOCO_GL=egl|osmesa")


def _points(owner: str, field: str, value) -> Optional[np.ndarray]:
    if value is None:
        return None
    points = np.asarray(value, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2 or not np.all(np.isfinite(points)):
        raise ConfigError(f"{owner}: {field} must be a finite M x 3 array [m] with M >= 2, "
                          f"got shape {points.shape}")
    return points


def _tracked(model: mujoco.MjModel, name: Optional[str]):
    """(kind, id) of the site or body called ``name`` (a site first), or None."""
    if name is None:
        return None
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if site >= 0:
        return "site", site
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body >= 0:
        return "body", body
    raise ConfigError(f"write_video: trail '{name}' is no site or body of the model")


def frame_indices(times: np.ndarray, fps: float) -> np.ndarray:
    """The samples of ``times`` [s] (increasing) shown at ``fps`` frames per second: for each
    frame time t_k = t_0 + k / fps up to the last sample, the last sample at or before it."""
    count = int(math.floor((times[-1] - times[0]) * fps + 1e-9)) + 1
    frame_times = times[0] + np.arange(count) / fps
    return np.clip(np.searchsorted(times, frame_times + 1e-12, side="right") - 1, 0, len(times) - 1)


def _camera(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, path: Optional[np.ndarray],
            camera: Union[None, str, int, dict]) -> mujoco.MjvCamera:
    """The camera: a model camera (name or id), or a free camera whose ``lookat``, ``distance``,
    ``azimuth`` and ``elevation`` default to framing every body over the run and the path."""
    view = mujoco.MjvCamera()
    if isinstance(camera, (str, int)) and not isinstance(camera, bool):
        index = camera if isinstance(camera, int) else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if not 0 <= index < model.ncam:
            raise ConfigError(f"write_video: camera {camera!r} is not a camera of the model ({model.ncam} cameras)")
        view.type, view.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, index
        return view
    if camera is not None and not isinstance(camera, dict):
        raise ConfigError(f"write_video: camera must be None, a camera name or id, or a dict, got {camera!r}")
    settings = dict(camera or {})
    unknown = sorted(set(settings) - {"lookat", "distance", "azimuth", "elevation"})
    if unknown:
        raise ConfigError(f"write_video: camera has unknown keys {unknown} (lookat, distance, azimuth, elevation)")
    seen = [path] if path is not None else []
    for configuration in q[np.linspace(0, len(q) - 1, min(len(q), 20)).astype(int)]:
        data.qpos[:] = configuration
        mujoco.mj_kinematics(model, data)
        seen.append(data.xpos[1:])
    points = np.vstack(seen) if seen else np.zeros((1, 3))
    low, high = points.min(axis=0), points.max(axis=0)
    radius = max(0.5 * float(np.linalg.norm(high - low)), 0.1)
    view.type = mujoco.mjtCamera.mjCAMERA_FREE
    view.lookat[:] = settings.get("lookat", 0.5 * (low + high))
    view.distance = settings.get("distance", 1.15 * radius / math.sin(math.radians(model.vis.global_.fovy) / 2))
    view.azimuth = settings.get("azimuth", AZIMUTH_DEG)
    view.elevation = settings.get("elevation", ELEVATION_DEG)
    return view


def pixel_size(model: mujoco.MjModel, view: mujoco.MjvCamera, height: int) -> float:
    """The length [m] one pixel spans at a free camera's point of interest (a fixed camera's:
    1/500 of the model's extent)."""
    if view.type != mujoco.mjtCamera.mjCAMERA_FREE:
        return float(model.stat.extent) / 500.0
    return 2.0 * view.distance * math.tan(math.radians(model.vis.global_.fovy) / 2) / height


def dots_along(points: np.ndarray, spacing: float, most: int = PATH_DOTS) -> np.ndarray:
    """Points every ``spacing`` [m] of arc length along the polyline ``points`` (M x 3 [m]),
    its first included; at most ``most`` of them (spaced further apart if needed)."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    count = min(int(arc[-1] / spacing + 1e-9) + 1, most)
    if count < 2:
        return points[:1]
    at = np.linspace(0.0, (count - 1) * max(spacing, arc[-1] / (most - 1)), count)
    at = at[at <= arc[-1] + 1e-12]
    return np.stack([np.interp(at, arc, points[:, axis]) for axis in range(3)], axis=1)


def _add_geom(scene: mujoco.MjvScene, kind, size, position, rgba) -> Optional[mujoco.MjvGeom]:
    """A new unlit (emission 1) geom at the end of ``scene``, or None when it has no room."""
    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.asarray(size, dtype=float), np.asarray(position, dtype=float),
                        np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    geom.emission = 1.0
    scene.ngeom += 1
    return geom


def _add_dots(scene: mujoco.MjvScene, points: np.ndarray, rgba, radius: float) -> None:
    """Adds a sphere of ``radius`` [m] at each of ``points`` (M x 3 [m]) to ``scene``."""
    for point in points:
        _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [radius, 0.0, 0.0], point, rgba)


def _add_polyline(scene: mujoco.MjvScene, points: np.ndarray, rgba, radius: float) -> None:
    """Adds ``points`` (M x 3 [m]) to ``scene`` as M - 1 capsules of ``radius`` [m]."""
    for start, end in zip(points[:-1], points[1:]):
        if not np.allclose(start, end):
            geom = _add_geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), rgba)
            if geom is not None:
                mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, start, end)


def _check_size(width: Any, height: Any) -> tuple:
    width, height = whole("write_video", "width", width, 16), whole("write_video", "height", height, 16)
    for field, value in (("width", width), ("height", height)):
        if value % 2:
            raise ConfigError(f"write_video: {field} must be even (H.264), got {value}")
    return width, height


def write_video(path, model: mujoco.MjModel, q, times, *, fps: float = 30.0, path_points=None,
                trail: Optional[str] = None, width: int = 640, height: int = 480,
                camera: Union[None, str, int, dict] = None) -> Path:
    """Writes the arm's motion as an H.264 MP4 at ``path``, atomically; returns the path.

    Args:
        path: the MP4 file to write.
        model: the simulated world's MuJoCo model (not changed).
        q: joint positions [rad], N x nq, one row per sample of ``times``; a run that diverged is
            shown up to its first row that is not finite.
        times: the samples' times [s], N, increasing; the video lasts times[-1] - times[0] and
            shows, at each frame time, the last sample at or before it.
        fps: frames per second [1/s], > 0.
        path_points: the reference path [m], M x 3, drawn as magenta dots (PATH_RGBA).
        trail: a site or body of ``model`` whose positions over the frames shown so far are drawn
            as a cyan line (TRAIL_RGBA).
        width, height: the frame size [pixels], even, >= 16.
        camera: a camera of the model (its name or id), or a dict of a free camera's ``lookat``
            [m], ``distance`` [m], ``azimuth`` and ``elevation`` [deg]; what it omits frames the
            arm over the run and the path.
    """
    imageio = _writer_modules()
    fps = positive("write_video", "fps", fps, "1/s")
    width, height = _check_size(width, height)
    q = np.asarray(q, dtype=float)
    times = np.asarray(times, dtype=float).ravel()
    if q.ndim != 2 or q.shape[1] != model.nq or len(q) != len(times) or len(q) == 0:
        raise ConfigError(f"write_video: q must be N x nq = N x {model.nq} with N = len(times) = {len(times)} > 0, "
                          f"got shape {q.shape}")
    if not (np.all(np.isfinite(times)) and np.all(np.diff(times) >= 0)):
        raise ConfigError("write_video: times [s] must be finite and non-decreasing")
    shown = int(np.argmin(np.all(np.isfinite(q), axis=1))) if not np.all(np.isfinite(q)) else len(q)
    if shown == 0:
        raise ConfigError("write_video: q [rad] has no finite first row to show")
    q, times = q[:shown], times[:shown]  # a run that diverged is shown up to its first non-finite row
    reference = _points("write_video", "path_points", path_points)
    model = copy.copy(model)  # the offscreen buffer is sized on a copy
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    tracked = _tracked(model, trail)
    data = mujoco.MjData(model)
    view = _camera(model, data, q, reference, camera)
    indices = frame_indices(times, fps)
    pixel = pixel_size(model, view, height)
    dots = None if reference is None else dots_along(reference, PATH_SPACING_PX * pixel)
    extra = (0 if dots is None else len(dots)) + (len(indices) if tracked else 0)
    scene = mujoco.MjvScene(model, maxgeom=model.ngeom + extra + 100)
    options, viewport = mujoco.MjvOption(), mujoco.MjrRect(0, 0, width, height)
    options.geomgroup[:] = 1  # every geom group: the project's models draw their collision geoms (group 3)
    pixels = np.empty((height, width, 3), dtype=np.uint8)
    context = gl_context(width, height)
    trail_points = []
    render = None
    try:
        render = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, render)
        with replacing(path) as temporary, imageio.get_writer(str(temporary), fps=fps, codec="libx264",
                                                              macro_block_size=2) as writer:
            for index in indices:
                data.qpos[:] = q[index]
                mujoco.mj_forward(model, data)
                mujoco.mjv_updateScene(model, data, options, None, view, mujoco.mjtCatBit.mjCAT_ALL, scene)
                if dots is not None:
                    _add_dots(scene, dots, PATH_RGBA, PATH_DOT_PX * pixel)
                if tracked:
                    kind, number = tracked
                    trail_points.append((data.site_xpos if kind == "site" else data.xpos)[number].copy())
                    if len(trail_points) > 1:
                        _add_polyline(scene, np.array(trail_points), TRAIL_RGBA, TRAIL_RADIUS_PX * pixel)
                mujoco.mjr_render(viewport, scene, render)
                mujoco.mjr_readPixels(pixels, None, viewport, render)
                writer.append_data(np.flipud(pixels))
    finally:
        if render is not None:
            render.free()
        context.free()
    return Path(path)


def write_run_video(path, world, trace, reference_positions=None, *, trail: Optional[str] = None,
                    **options: Any) -> Path:
    """:func:`write_video` of a run: the world's model (an :class:`agonist.sim.World`), the
    trace's ``q`` [rad] and ``time`` [s], the reference positions [m] (N x 3, e.g. a task's
    planned positions) as the path, and ``trail`` (a site or body, e.g. the end-effector's
    frame) as the trail; ``options`` are write_video's (fps, width, height, camera)."""
    return write_video(path, world.model, trace["q"], trace["time"], path_points=reference_positions,
                       trail=trail, **options)
