"""The studio's page, served by viser (the ``studio`` extra): the arm's geometry as MuJoCo reads
it, the targets as gizmos, the planned path, the controls of :class:`Session`, live plots and the
output stage's status.

viser was chosen over Pinocchio's meshcat viewer because it ships its built client in the wheel
(it works offline), and has transform gizmos, GUI widgets and uPlot time series in one package,
with Python callbacks. The page runs in threads of its own and reads the loop's snapshots; it
never holds the loop (agonist.sim.live)."""

from __future__ import annotations

import sys
import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Optional

import mujoco
import numpy as np
import viser

from agonist.app.studio.session import DEFAULT_RULES, LAWS
from agonist.errors import ConfigError

#: How often the page redraws [Hz].
FRAME_RATE = 20.0
#: The seconds of history the plots show [s].
PLOT_SECONDS = 8.0
#: The points each plot's series holds at most: every so many snapshots (the torque rate: their largest).
PLOT_POINTS = 200
#: The width of the plots' panel, docked on the page's left [px].
PLOTS_WIDTH_PX = 430
#: How long a thread holds Python's lock before the loop's thread may take it [s] (Python's default: 5 ms).
SWITCH_INTERVAL_S = 5e-5
#: The interface's torque-rate limit drawn on the rate plot [N m/s] (libfranka's).
RATE_LIMIT_LINE = 1000.0


def _last(groups: list, read) -> np.ndarray:
    return np.array([read(group[-1]) for group in groups], dtype=float)


def _energy(groups: list) -> tuple:
    stored = _last(groups, lambda s: s.energy_kinetic + s.energy_controller)
    work = _last(groups, lambda s: s.work_external + s.work_reference)
    return stored, work, _last(groups, lambda s: s.energy_balance)


#: The plots the page can draw: name -> (title, (series label, colour) per series, the series
#: from the snapshots' history in groups of consecutive snapshots, one point per group).
PLOTS = {
    "error": ("end-effector error [mm]", (("x", "red"), ("y", "green"), ("z", "blue")),
              lambda groups: 1e3 * _last(groups, lambda s: s.telemetry["task.end_effector.error"][:3]).T),
    "rate": ("joint torque rate [N m/s]", (("max |dtau/dt|", "black"), ("limit", "red")),
             lambda groups: (np.array([max(s.max_torque_rate for s in group) for group in groups]),
                             np.full(len(groups), RATE_LIMIT_LINE))),
    "energy": ("energy balance [J]", (("kinetic + stored", "black"), ("external + targets' work", "blue"),
                                      ("injected", "red")), _energy),
    "phase": ("FIC phase (diverging: axis + 0.8)",
              tuple(zip(("x", "y", "z", "rx", "ry", "rz"), ("red", "green", "blue", "orange", "teal", "purple"))),
              lambda groups: tuple(axis + 0.8 * phase for axis, phase in enumerate(
                  _last(groups, lambda s: s.telemetry["task.end_effector.diverging"]).T))),
    "force": ("external force, the robot's estimate [N]", (("x", "red"), ("y", "green"), ("z", "blue")),
              lambda groups: _last(groups, lambda s: s.external_force).T),
}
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
    """The page of a :class:`Session` (or a :class:`~agonist.app.studio.franka_session.FrankaSession`)
    on ``host:port``, with the controls and plots the session offers (its ``controls`` and
    ``plots``); ``out`` is where "save run" writes."""

    def __init__(self, session, host: str = "127.0.0.1", port: int = 8080, out: Path = Path("runs/studio")):
        self.session, self.out = session, Path(out)
        self.controls = session.controls
        # the loop's thread needs Python's lock between two chunks: the page's threads hand it over
        # after SWITCH_INTERVAL_S instead of Python's 5 ms (restored by close())
        self._switch_interval = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL_S)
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
        sys.setswitchinterval(self._switch_interval)

    # the scene

    def _build_scene(self) -> None:
        scene, session = self.server.scene, self.session
        scene.reset()
        model = session.world.model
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
                                                      wxyz=_quaternion(ee.target_rotation),
                                                      visible="targets" in self.controls)
        self._ee_gizmo.on_update(lambda event: self._moved("end_effector", event))
        self._elbow_gizmo = None
        if "elbow" in session.tasks:
            elbow = session.tasks["elbow"]
            self._elbow_gizmo = scene.add_transform_controls("/targets/elbow", scale=0.15, disable_rotations=True,
                                                             position=elbow.target_position,
                                                             visible="targets" in self.controls)
            self._elbow_gizmo.on_update(lambda event: self._moved("elbow", event))
        self._path = None
        if session.path_targets:
            path = session.path_targets[0].position
            self._path = scene.add_spline_catmull_rom("/path", path[:: max(1, len(path) // 200)], closed=True,
                                                      thickness=0.004, color=(40, 90, 200), visible=False)
        self._draw_arm(session.initial_q)

    def _moved(self, task: str, event) -> None:
        self._dragging = getattr(event, "phase", "") != "end"
        handle = event.target
        rotation = None
        if task == "end_effector":
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, np.asarray(handle.wxyz, float))
            rotation = rotation.reshape(3, 3)
        self._act(lambda: self.session.move_target(task, np.asarray(handle.position, float), rotation))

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
        gui, session, controls = self.server.gui, self.session, self.controls
        self._status = gui.add_markdown("starting")
        with gui.add_folder("Run"):
            if "law" in controls:
                self._law = gui.add_dropdown("law", tuple(LAWS), initial_value=session.settings.law)
                self._rule = gui.add_dropdown("rule", ("original", "antagonist", "continuous"),
                                              initial_value=session.config["run"]["rules"][0])
                self._law.on_update(lambda _: self._reset(rule=DEFAULT_RULES[self._law.value]))
                self._rule.on_update(lambda _: self._reset())
            if "path" in controls:
                self._path_choice = gui.add_dropdown("path", ("hold", "path"), initial_value=session.path)
                self._path_choice.on_update(lambda _: self._act(lambda: session.follow(self._path_choice.value)))
            if "reset" in controls:
                gui.add_button("reset").on_click(lambda _: self._reset())
                self._hand = gui.add_checkbox("hand guiding", initial_value=session.settings.hand_guiding,
                                              hint="the end-effector yields to a push on the flange and stays "
                                                   "(the run restarts)")
                self._hand.on_update(lambda _: self._reset(hand_guiding=self._hand.value))
            gui.add_button("stop", color="red").on_click(lambda _: self._act(session_call(self, "stop")))
            if "save" in controls:
                gui.add_button("save run").on_click(lambda _: self._act(self._save))
        if "gains" in controls:
            with gui.add_folder("Gains"):
                self._profile = gui.add_dropdown("profile", tuple(name for name, (task, _kind) in PROFILES.items()
                                                                  if task in session.tasks))
                self._gain_inputs = {name: gui.add_number(label, initial_value=0.0, step=1e-3)
                                     for name, (label, _scale) in GAIN_LABELS.items()}
                gui.add_button("apply gains").on_click(lambda _: self._act(self._apply_gains))
            self._profile.on_update(lambda _: self._show_gains())
            self._show_gains()
        if "faults" in controls:
            with gui.add_folder("Faults"):
                self._link = gui.add_dropdown("push link", tuple(session.links()),
                                              initial_value=_default_link(session))
                self._push_force = gui.add_number("push force [N]", initial_value=40.0, min=0.0, max=500.0,
                                                  step=1.0)
                self._direction = gui.add_dropdown("push direction", tuple(DIRECTIONS), initial_value="+x")
                gui.add_button("push").on_click(lambda _: self._act(self._push))
                gui.add_button("obstacle").on_click(lambda _: self._reset(obstacle=not session.settings.obstacle))
                gui.add_button("frozen state").on_click(lambda _: self._act(session_call(self, "freeze")))
                gui.add_button("drop packets").on_click(lambda _: self._act(lambda: session.drop(0.2)))
                gui.add_button("target step").on_click(lambda _: self._act(session_call(self, "step_target")))
        self._message = gui.add_markdown("")
        empty = np.zeros(2)
        plots = gui.add_panel()  # docked on the left: the plots beside the arm, the controls on the right
        with plots.add_tab("live"):
            self._plots = {name: gui.add_uplot((empty,) * (1 + len(PLOTS[name][1])),
                                               ({"label": "t [s]"}, *({"label": label, "stroke": colour}
                                                                      for label, colour in PLOTS[name][1])),
                                               title=PLOTS[name][0], aspect=2.2,
                                               scales={"x": {"time": False}})
                           for name in session.plots}
        plots.dock_left()
        plots.set_width(PLOTS_WIDTH_PX)

    def _act(self, call) -> None:
        """Runs a control; a refusal is shown on the page with its reason."""
        try:
            result = call()
        except ConfigError as error:
            self._message.content = f"**refused:** {error}"
            return
        self._message.content = "" if result is None else str(result)

    def _reset(self, **changes) -> None:
        changes.setdefault("law", self._law.value)
        changes.setdefault("rule", self._rule.value)

        def reset() -> None:
            self.session.reset(**changes)
            self._history = []
            self._rule.value = self.session.config["run"]["rules"][0]  # the law's own rule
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
        snapshots = list(session.snapshots)
        if not snapshots:
            return
        last = self._history[-1].tick if self._history else -1
        self._history.extend(snapshot for snapshot in snapshots if snapshot.tick > last)
        newest = self._history[-1]
        self._history = [s for s in self._history if s.time >= newest.time - PLOT_SECONDS]
        self._draw_arm(newest.q)
        telemetry = newest.telemetry
        if not self._dragging and telemetry:
            self._ee_gizmo.position = telemetry["task.end_effector.target_position"]
            if self._elbow_gizmo is not None and "task.elbow.target_position" in telemetry:
                self._elbow_gizmo.position = telemetry["task.elbow.target_position"]
        if self._path is not None:
            self._path.visible = session.path == "path"
        if "path" in self.controls and self._path_choice.value != session.path:  # a script or a step changed it
            self._path_choice.value = session.path
        step = max(1, len(self._history) // PLOT_POINTS)
        groups = [self._history[i:i + step] for i in range(0, len(self._history), step)]
        times = np.array([group[-1].time for group in groups])
        for name, handle in self._plots.items():
            handle.data = (times, *PLOTS[name][2](groups))
        self._status.content = status_text(session.status())


def session_call(page: Page, name: str):
    """A control of the page's session by name, called without arguments."""
    return lambda: getattr(page.session, name)()


def _default_link(session) -> str:
    """The link a push acts on by default: the elbow task's body where there is one."""
    links = session.links()
    frame = session.config["elbow"]["frame"]
    return frame if frame in links else links[len(links) // 2]


def _quaternion(rotation) -> np.ndarray:
    """(w, x, y, z) of a 3 x 3 rotation; the identity's for None (a task given no target yet)."""
    quaternion = np.array([1.0, 0.0, 0.0, 0.0])
    if rotation is None:
        return quaternion
    mujoco.mju_mat2Quat(quaternion, np.asarray(rotation, float).reshape(9))
    return quaternion


def status_text(status: dict) -> str:
    """The status line: the time, the output stage's fault, safe phase, limiter ticks and
    stall, the loop's lead on the wall clock, and whatever else the session reports."""
    parts = [f"**t = {status['time_s']:.2f} s**"]
    named = {"fault": "fault: `{}`", "safe_phase": "safe phase: `{}`", "robot_mode": "robot: `{}`",
             "rate_limited_ticks": "{} rate-limited ticks", "saturated_ticks": "{} saturated ticks",
             "stalled": "stalled: {}"}
    parts += [label.format(status[key]) for key, label in named.items() if key in status]
    if "lateness_s" in status:
        late = status["lateness_s"]
        parts.append(f"{'behind' if late > 0 else 'ahead of'} the wall clock by {abs(late) * 1e3:.1f} ms")
    stopped = status.get("loop_error") or status.get("libfranka_error")
    return " · ".join(parts) + (f"  \n**stopped:** {stopped}" if stopped else "")


def serve(session, host: str = "127.0.0.1", port: int = 8080, out: Path = Path("runs/studio"),
          duration: Optional[float] = None) -> None:
    """Serves the page of ``session`` until Ctrl-C (or for ``duration`` [s]), the loop running."""
    session.start()
    page = Page(session, host, port, out)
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
