"""The studio's page, served by viser (the ``studio`` extra): the arm's geometry as MuJoCo reads
it, the targets as gizmos, the planned path, the controls of :class:`Session`, live plots and the
output stage's status.

viser was chosen over Pinocchio's meshcat viewer because it ships its built client in the wheel
(it works offline), and has transform gizmos, GUI widgets and uPlot time series in one package,
with Python callbacks. The page runs in threads of its own and reads the loop's snapshots; it
never holds the loop (agonist.sim.live)."""

from __future__ import annotations

import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Optional

import mujoco
import numpy as np
import viser

from agonist.app.studio.session import DEFAULT_RULES, LAWS, Session
from agonist.errors import ConfigError

#: How often the page redraws [Hz].
FRAME_RATE = 20.0
#: The seconds of history the plots show [s].
PLOT_SECONDS = 8.0
#: The points each plot's series holds at most: every so many snapshots (the torque rate: their largest).
PLOT_POINTS = 200
#: The interface's torque-rate limit drawn on the rate plot [N m/s] (libfranka's).
RATE_LIMIT_LINE = 1000.0
#: The arm's colour on the page, and an obstacle's.
ARM_COLOUR, OBSTACLE_COLOUR = (235, 120, 20), (200, 40, 40)
#: Where the page's camera starts, and what it looks at [m] (world frame).
CAMERA_POSITION, CAMERA_LOOK_AT = (1.5, -1.3, 1.1), (0.2, 0.0, 0.45)
#: Push directions offered (world frame).
DIRECTIONS = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
#: The profiles a gain edit may change: (task, kind).
PROFILES = {"end-effector translation": ("end_effector", "translation"),
            "end-effector rotation": ("end_effector", "rotation"), "elbow translation": ("elbow", "translation")}
#: The gain fields' labels (paper 000's symbols) and their unit scales on the page.
GAIN_LABELS = {"stiffness": ("K0", 1.0), "linear_limit": ("x0 [mm or mrad]", 1e3),
               "saturation": ("x_b [mm or mrad]", 1e3), "max_force": ("F_max [N or N m]", 1.0)}


def geometry(model: mujoco.MjModel) -> list:
    """(geom id, vertices [m], faces, colour) of what the page draws: the arm's visual geoms
    (neither contype nor conaffinity) where the model has some, else every geom but planes, and
    the world's own (an obstacle); meshes as MuJoCo read them, primitives as triangle meshes."""
    import trimesh

    geoms = [i for i in range(model.ngeom) if model.geom_type[i] != mujoco.mjtGeom.mjGEOM_PLANE]
    visual = [i for i in geoms if model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0]
    shapes = []
    world = [i for i in geoms if model.geom_bodyid[i] == 0 and i not in visual]
    for i in (visual + world) if visual else geoms:
        kind, size = int(model.geom_type[i]), model.geom_size[i]
        if kind == int(mujoco.mjtGeom.mjGEOM_MESH):
            mesh = model.geom_dataid[i]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            first, faces = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
            vertices, triangles = model.mesh_vert[start:start + count], model.mesh_face[first:first + faces]
        else:
            made = _primitive(trimesh, kind, size)
            if made is None:
                continue
            vertices, triangles = np.asarray(made.vertices), np.asarray(made.faces)
        name = model.geom(i).name
        colour = OBSTACLE_COLOUR if name.startswith("obstacle") or model.geom_bodyid[i] == 0 else ARM_COLOUR
        shapes.append((i, np.asarray(vertices, np.float32), np.asarray(triangles, np.uint32), colour))
    return shapes


def _primitive(trimesh, kind: int, size: np.ndarray):
    """A MuJoCo primitive geom of ``size`` (MuJoCo's half-sizes [m]) as a trimesh, None for a type not drawn."""
    geom = mujoco.mjtGeom
    if kind == int(geom.mjGEOM_SPHERE):
        return trimesh.creation.icosphere(2, size[0])
    if kind == int(geom.mjGEOM_CAPSULE):
        return trimesh.creation.capsule(2 * size[1], size[0])
    if kind == int(geom.mjGEOM_CYLINDER):
        return trimesh.creation.cylinder(size[0], 2 * size[1])
    if kind == int(geom.mjGEOM_BOX):
        return trimesh.creation.box(2 * size[:3])
    if kind == int(geom.mjGEOM_ELLIPSOID):
        return trimesh.creation.icosphere(2, 1.0).apply_scale(size[:3])
    return None


class Page:
    """The page of one :class:`Session` on ``host:port``; ``out`` is where "Save run" writes."""

    def __init__(self, session: Session, host: str = "127.0.0.1", port: int = 8080, out: Path = Path("runs/studio"),
                 allow_commands: bool = True):
        self.session, self.out, self.allow_commands = session, Path(out), allow_commands
        self.server = viser.ViserServer(host=host, port=port, label="agonist studio", verbose=False)
        self._stopping = threading.Event()
        self._history: list = []
        self._dragging = False
        self._build_gui()
        self._build_scene()
        self._thread = threading.Thread(target=self._draw_loop, name="agonist-studio-page", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def close(self) -> None:
        self._stopping.set()
        self._thread.join(2.0)
        self.server.stop()

    # the scene

    def _build_scene(self) -> None:
        scene, session = self.server.scene, self.session
        scene.reset()
        model = session.setup.world.model
        self._data = mujoco.MjData(model)
        self._model = model
        self._meshes = [(i, scene.add_mesh_simple(f"/arm/geom{i}", vertices, faces, color=colour))
                        for i, vertices, faces, colour in geometry(model)]
        scene.add_grid("/floor", width=2.0, height=2.0, cell_size=0.1)
        self.server.initial_camera.position = CAMERA_POSITION
        self.server.initial_camera.look_at = CAMERA_LOOK_AT
        ee = session.tasks["end_effector"]
        self._ee_gizmo = scene.add_transform_controls("/targets/end_effector", scale=0.25,
                                                      position=ee.target_position,
                                                      wxyz=_quaternion(ee.target_rotation), visible=self.allow_commands)
        self._ee_gizmo.on_update(lambda event: self._moved("end_effector", event))
        self._elbow_gizmo = None
        if "elbow" in session.tasks:
            elbow = session.tasks["elbow"]
            self._elbow_gizmo = scene.add_transform_controls("/targets/elbow", scale=0.15, disable_rotations=True,
                                                             position=elbow.target_position,
                                                             visible=self.allow_commands)
            self._elbow_gizmo.on_update(lambda event: self._moved("elbow", event))
        path = session.path_targets[0].position
        self._path = scene.add_spline_catmull_rom("/path", path[:: max(1, len(path) // 200)], closed=True,
                                                  thickness=0.004, color=(40, 90, 200), visible=False)
        self._draw_arm(session.setup.initial_q)

    def _moved(self, task: str, event) -> None:
        self._dragging = getattr(event, "phase", "") != "end"
        handle = event.target
        rotation = None
        if task == "end_effector":
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, np.asarray(handle.wxyz, float))
            rotation = rotation.reshape(3, 3)
        self._act(lambda: self.session.move_target(task, np.asarray(handle.position, float), rotation))
        self._path_choice.value = self.session.path

    def _draw_arm(self, q) -> None:
        data = self._data
        data.qpos[:] = q
        mujoco.mj_kinematics(self._model, data)
        quaternion = np.zeros(4)
        with self.server.atomic():
            for geom, handle in self._meshes:
                mujoco.mju_mat2Quat(quaternion, data.geom_xmat[geom])
                handle.position = data.geom_xpos[geom].copy()
                handle.wxyz = quaternion.copy()

    # the controls

    def _build_gui(self) -> None:
        gui, session = self.server.gui, self.session
        self._status = gui.add_markdown("starting")
        with gui.add_folder("Run"):
            self._law = gui.add_dropdown("law", tuple(LAWS), initial_value=session.settings.law)
            self._rule = gui.add_dropdown("rule", ("original", "antagonist", "continuous"),
                                          initial_value=session.config["run"]["rules"][0])
            self._path_choice = gui.add_dropdown("path", ("hold", "path"), initial_value=session.path)
            gui.add_button("reset").on_click(lambda _: self._reset())
            gui.add_button("stop", color="red").on_click(lambda _: self._act(session_call(self, "stop")))
            gui.add_button("save run").on_click(lambda _: self._act(self._save))
        self._law.on_update(lambda _: self._reset(rule=DEFAULT_RULES[self._law.value]))
        self._rule.on_update(lambda _: self._reset())
        self._path_choice.on_update(lambda _: self._act(lambda: self.session.follow(self._path_choice.value)))
        with gui.add_folder("Gains"):
            self._profile = gui.add_dropdown("profile", tuple(PROFILES))
            self._gain_inputs = {name: gui.add_number(label, initial_value=0.0, step=1e-3)
                                 for name, (label, _scale) in GAIN_LABELS.items()}
            gui.add_button("apply gains").on_click(lambda _: self._act(self._apply_gains))
        self._profile.on_update(lambda _: self._show_gains())
        self._show_gains()
        with gui.add_folder("Faults"):
            self._link = gui.add_dropdown("push link", tuple(session.links()),
                                          initial_value=_default_link(session))
            self._push_force = gui.add_number("push force [N]", initial_value=40.0, min=0.0, max=500.0, step=1.0)
            self._direction = gui.add_dropdown("push direction", tuple(DIRECTIONS), initial_value="+x")
            gui.add_button("push").on_click(lambda _: self._act(self._push))
            gui.add_button("obstacle").on_click(lambda _: self._reset(obstacle=not self.session.settings.obstacle))
            gui.add_button("frozen state").on_click(lambda _: self._act(session_call(self, "freeze")))
            gui.add_button("drop packets").on_click(lambda _: self._act(lambda: self.session.drop(0.2)))
            gui.add_button("target step").on_click(lambda _: self._act(session_call(self, "step_target")))
        if not self.allow_commands:
            for handle in (self._law, self._rule, self._path_choice, *self._gain_inputs.values()):
                handle.disabled = True
        self._message = gui.add_markdown("")
        self._plots = self._build_plots()

    def _build_plots(self) -> dict:
        gui = self.server.gui
        empty = np.zeros(2)
        with gui.add_folder("Plots"):
            return {
                "error": gui.add_uplot((empty,) * 4, ({"label": "t [s]"}, {"label": "x [mm]", "stroke": "red"},
                                                      {"label": "y [mm]", "stroke": "green"},
                                                      {"label": "z [mm]", "stroke": "blue"}),
                                       title="end-effector error", aspect=2.0),
                "rate": gui.add_uplot((empty,) * 3, ({"label": "t [s]"}, {"label": "max |dtau/dt| [N m/s]",
                                                                          "stroke": "black"},
                                                     {"label": "limit", "stroke": "red", "dash": [6, 4]}),
                                      title="joint torque rate", aspect=2.0),
                "energy": gui.add_uplot((empty,) * 4, ({"label": "t [s]"}, {"label": "kinetic + stored [J]",
                                                                            "stroke": "black"},
                                                       {"label": "external work [J]", "stroke": "blue"},
                                                       {"label": "excess [J]", "stroke": "red"}),
                                        title="energy balance", aspect=2.0),
                "phase": gui.add_uplot((empty,) * 7, ({"label": "t [s]"},
                                                      *({"label": axis, "stroke": colour} for axis, colour in
                                                        zip(("x", "y", "z", "rx", "ry", "rz"),
                                                            ("red", "green", "blue", "orange", "teal", "purple")))),
                                       title="FIC phase (diverging: axis + 0.8)", aspect=2.0),
            }

    def _act(self, call) -> None:
        """Runs a control; a refusal is shown on the page with its reason."""
        if not self.allow_commands:
            self._message.content = "**refused:** commands are off (start the studio with --allow-commands)"
            return
        try:
            result = call()
        except ConfigError as error:
            self._message.content = f"**refused:** {error}"
            return
        self._message.content = "" if result is None else str(result)

    def _reset(self, **changes) -> None:
        changes.setdefault("law", self._law.value)
        changes.setdefault("rule", self._rule.value if "rule" not in changes else changes["rule"])

        def reset() -> None:
            self.session.reset(**changes)
            self._history = []
            self._rule.value = self.session.config["run"]["rules"][0]
            self._path_choice.value = self.session.path
            self._build_scene()
            self._show_gains()

        self._act(reset)

    def _show_gains(self) -> None:
        task, kind = PROFILES[self._profile.value]
        try:
            table = self.session.gains(task, kind)
        except ConfigError as error:
            self._message.content = f"**refused:** {error}"
            return
        for name, (_label, scale) in GAIN_LABELS.items():
            self._gain_inputs[name].value = float(table[name]) * scale

    def _apply_gains(self) -> str:
        task, kind = PROFILES[self._profile.value]
        fields = {name: float(self._gain_inputs[name].value) / scale for name, (_label, scale) in GAIN_LABELS.items()}
        return f"gains applied: {self.session.set_gains(task, kind, **fields)}"

    def _push(self) -> None:
        force = float(self._push_force.value) * np.asarray(DIRECTIONS[self._direction.value], float)
        self.session.push(self._link.value, force)

    def _save(self) -> str:
        folder = self.out / datetime.now().strftime("%Y%m%d-%H%M%S")
        return f"saved: {self.session.save(folder)}"

    # the live view

    def _draw_loop(self) -> None:
        period = 1.0 / FRAME_RATE
        while not self._stopping.wait(period):
            try:
                self._draw()
            except Exception as error:  # a redraw that fails says why on the page and tries again
                self._message.content = f"**page error:** {error!r}"

    def _draw(self) -> None:
        session = self.session
        snapshots = list(session.live.snapshots)
        if not snapshots:
            return
        last = self._history[-1].tick if self._history else -1
        self._history.extend(snapshot for snapshot in snapshots if snapshot.tick > last)
        newest = self._history[-1]
        self._history = [s for s in self._history if s.time >= newest.time - PLOT_SECONDS]
        self._draw_arm(newest.q)
        if not self._dragging:
            ee = newest.telemetry
            self._ee_gizmo.position = ee["task.end_effector.target_position"]
            if self._elbow_gizmo is not None and "task.elbow.target_position" in ee:
                self._elbow_gizmo.position = ee["task.elbow.target_position"]
        self._path.visible = session.path == "path"
        if self._path_choice.value != session.path:  # a script or a target step changed it
            self._path_choice.value = session.path
        self._draw_plots()
        self._status.content = _status_text(session.status())

    def _draw_plots(self) -> None:
        step = max(1, len(self._history) // PLOT_POINTS)
        history = self._history[::step]
        t = np.array([s.time for s in history])
        error = 1e3 * np.array([s.telemetry["task.end_effector.error"][:3] for s in history])
        self._plots["error"].data = (t, *error.T)
        rates = np.array([max(s.max_torque_rate for s in self._history[i:i + step])
                          for i in range(0, len(self._history), step)])
        self._plots["rate"].data = (t, rates, np.full(len(t), RATE_LIMIT_LINE))
        stored = np.array([s.energy_kinetic + s.energy_controller for s in history])
        work = np.array([s.work_external for s in history])
        excess = stored - work - (stored[0] - work[0])
        self._plots["energy"].data = (t, stored, work, excess)
        phases = np.array([s.telemetry["task.end_effector.diverging"] for s in history], dtype=float)
        self._plots["phase"].data = (t, *(axis + 0.8 * phases[:, axis] for axis in range(phases.shape[1])))


def session_call(page: Page, name: str):
    """A control of the page's session by name, called without arguments."""
    return lambda: getattr(page.session, name)()


def _default_link(session: Session) -> str:
    """The link a push acts on by default: the elbow task's body where there is one."""
    links = session.links()
    frame = session.config["elbow"]["frame"]
    return frame if frame in links else links[len(links) // 2]


def _quaternion(rotation) -> np.ndarray:
    quaternion = np.zeros(4)
    mujoco.mju_mat2Quat(quaternion, np.asarray(rotation, float).reshape(9))
    return quaternion


def _status_text(status: dict) -> str:
    late = status["lateness_s"]
    return (f"**t = {status['time_s']:.2f} s** · fault: `{status['fault']}` · safe phase: `{status['safe_phase']}`  \n"
            f"limiter: {status['rate_limited_ticks']} rate-limited, {status['saturated_ticks']} saturated ticks · "
            f"stalled: {'yes' if status['stalled'] else 'no'} · "
            f"{'behind' if late > 0 else 'ahead of'} the wall clock by {abs(late) * 1e3:.1f} ms"
            + (f"  \n**loop stopped:** {status['loop_error']}" if status["loop_error"] else ""))


def serve(session: Session, host: str = "127.0.0.1", port: int = 8080, out: Path = Path("runs/studio"),
          allow_commands: bool = True, duration: Optional[float] = None) -> None:
    """Serves the page of ``session`` until Ctrl-C (or for ``duration`` [s]), the loop running."""
    session.start()
    page = Page(session, host, port, out, allow_commands)
    print(f"agonist studio: {session.describe()}\nopen {page.url} (Ctrl-C ends)", flush=True)
    try:
        end = None if duration is None else time.monotonic() + duration
        while end is None or time.monotonic() < end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        page.close()
        session.close()
