"""Figures of the experiments (PNG, matplotlib's Agg backend), in the spirit of the papers'."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _save(figure, path, **options) -> None:
    """Saves ``figure`` as PNG at ``path`` atomically (an interrupt leaves no truncated file)."""
    from agonist.app.outputs import replacing

    with replacing(path) as temporary:
        figure.savefig(temporary, format="png", **options)


def _finish(plt, figure, path, title: str) -> Path:
    """A figure titled, laid out, saved as PNG at ``path`` (110 dpi) and closed; returns the path."""
    figure.suptitle(title)
    figure.tight_layout()
    path = Path(path)
    _save(figure, path, dpi=110)
    plt.close(figure)
    return path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def arm_figures(directory: Path, trace, plan, config: dict) -> list:
    """Paper 000 Figs. 6-7: end-effector and elbow reference vs executed per axis and the path
    in 3-D, joint torques with their limits, and for an obstacle the contact force and where on
    the surface the arm slid. Returns the files written."""
    from agonist.app.harness.arm_on_path import has_obstacle

    plt = _pyplot()
    directory = Path(directory)
    ticks = len(trace)
    time = trace["time"]
    files = []
    tasks = [("end_effector", config["end_effector"]["frame"]), ("elbow", config["elbow"]["frame"])]
    for task, frame in [(task, frame) for task, frame in tasks if frame in plan.references]:
        reference = plan.references[frame].positions[:ticks]
        truth = f"truth.{task}.position"
        executed = trace[truth] if truth in trace else trace[f"task.{task}.position"]
        figure = plt.figure(figsize=(11, 6))
        for axis in range(3):
            ax = figure.add_subplot(3, 2, 2 * axis + 1)
            ax.plot(time, reference[:, axis], "k--", lw=1, label="reference")
            ax.plot(time, executed[:, axis], lw=1, label="executed")
            ax.set_ylabel(f"{'xyz'[axis]} [m]")
            if axis == 0:
                ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("t [s]")
        ax3 = figure.add_subplot(1, 2, 2, projection="3d")
        ax3.plot(*reference.T, "k--", lw=1)
        ax3.plot(*executed.T, lw=0.6)
        both = np.vstack([reference, executed])
        centre, half = both.mean(axis=0), 0.55 * np.ptp(both, axis=0).max()
        ax3.set_xlim(centre[0] - half, centre[0] + half)
        ax3.set_ylim(centre[1] - half, centre[1] + half)
        ax3.set_zlim(centre[2] - half, centre[2] + half)
        ax3.set_xlabel("x [m]"), ax3.set_ylabel("y [m]"), ax3.set_zlabel("z [m]")
        figure.suptitle(f"{task.replace('_', ' ')} ({frame}): reference vs executed")
        figure.tight_layout()
        files.append(directory / f"{task}_tracking.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
    figure, ax = plt.subplots(figsize=(10, 4))
    torque = trace["torque_applied"]
    for joint in range(torque.shape[1]):
        ax.plot(time, torque[:, joint], lw=0.8, label=f"joint {joint + 1}")
    ax.set_xlabel("t [s]"), ax.set_ylabel("applied torque [N m]"), ax.legend(ncol=torque.shape[1], fontsize=7)
    ax.set_title("joint torques, clamped to the arm's limits by the actuators")
    figure.tight_layout()
    files.append(directory / "torques.png")
    _save(figure, files[-1], dpi=110)
    plt.close(figure)
    if has_obstacle(config):
        figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
        left.plot(time, trace["contact_force"], lw=0.8)
        left.set_xlabel("t [s]"), left.set_ylabel("obstacle contact force [N]")
        touching = trace["contact_force"] > 0
        points = trace["contact_point"][touching]
        # the view onto the surface: the two world axes along which the contact point moved most
        first, second = sorted(np.argsort(np.ptp(points, axis=0) if len(points) else np.ones(3))[-2:])
        scatter = right.scatter(points[:, first], points[:, second], c=trace["contact_force"][touching], s=3,
                                cmap="viridis")
        figure.colorbar(scatter, ax=right, label="force [N]")
        right.set_xlabel(f"{'xyz'[first]} [m]"), right.set_ylabel(f"{'xyz'[second]} [m]")
        right.set_title("where the arm slid on the obstacle")
        figure.tight_layout()
        files.append(directory / "contact.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
    return files


def torque_rate_figure(path: Path, results: dict) -> Path:
    """The command's torque rate per run and joint after the ramp: the 99th percentile and the
    maximum as two heat maps (log colour scale, values written in the cells; 1000 N m/s is what
    libfranka refuses), since a solid band of chatter in a time plot is not readable."""
    from matplotlib.colors import LogNorm

    plt = _pyplot()
    labels = list(results)
    panels = (("p99_torque_rate_per_joint_nm_per_s", "99th percentile"),
              ("max_torque_rate_after_ramp_per_joint_nm_per_s", "maximum"))
    figure, axes = plt.subplots(1, 2, figsize=(13, 0.45 * len(labels) + 2), sharey=True)
    for ax, (key, title) in zip(axes, panels):
        values = np.array([results[name][key] for name in labels])
        image = ax.imshow(np.maximum(values, 1.0), norm=LogNorm(vmin=10, vmax=1e5), cmap="viridis", aspect="auto")
        for (row, column), value in np.ndenumerate(values):
            ax.text(column, row, f"{value:.0f}", ha="center", va="center", fontsize=7,
                    color="white" if value < 1000 else "black")
        ax.set_xticks(range(values.shape[1]), [f"j{j + 1}" for j in range(values.shape[1])])
        ax.set_title(f"torque rate after the ramp, {title} [N m/s]")
    axes[0].set_yticks(range(len(labels)), labels, fontsize=8)
    figure.colorbar(image, ax=axes, label="N m/s (1000: libfranka refuses)")
    path = Path(path)
    _save(figure, path, dpi=110, bbox_inches="tight")
    plt.close(figure)
    return path


def max_gain_curve(path: Path, results: dict) -> Path:
    """The a_max sweep of the sampled-data law: end-effector z RMSE against the maximum and the
    99th-percentile torque rate after the ramp, one line per rule and gravity setting, each point
    labelled with its a_max."""
    plt = _pyplot()
    figure, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    groups: dict = {}
    for metrics in results.values():
        gain = metrics["tables"]["law"]["a_max"]
        if metrics["law"] != "sampled-data" or gain == "auto":
            continue
        key = f"{metrics['rule']}, arm's g {'on' if metrics['robot_gravity_compensation'] else 'off'}"
        groups.setdefault(key, []).append((gain, metrics))
    for key, points in groups.items():
        points.sort(key=lambda point: point[0])
        z = [m["ee_rmse_mm"]["z"] for _, m in points]
        for ax, field in zip(axes, ("max_torque_rate_after_ramp_nm_per_s", "p99_torque_rate_nm_per_s")):
            rates = [m[field] for _, m in points]
            ax.plot(rates, z, "o-", label=key)
            for (gain, _), x, y in zip(points, rates, z):
                ax.annotate(f"{gain:g}", (x, y), fontsize=7, textcoords="offset points", xytext=(3, 3))
    for ax, title in zip(axes, ("maximum", "99th percentile")):
        ax.set_xscale("log"), ax.axvline(1000, color="k", lw=0.6, ls="--")
        ax.set_xlabel(f"torque rate after the ramp, {title} [N m/s]")
    axes[0].set_ylabel("end-effector z RMSE [mm]"), axes[0].legend(fontsize=8)
    return _finish(plt, figure, path, "sampled-data law: the a_max sweep (labels: a_max)")


def rotary_figures(directory: Path, results: list, switches: list, traces: dict) -> list:
    """Paper 001 Figs. 5-10 in spirit: NMSE per case (log scale), torque and angle against time
    for representative cases, and the switch plot. Returns the files written."""
    plt = _pyplot()
    directory = Path(directory)
    files = []
    if results:
        figure, ax = plt.subplots(figsize=(max(8, 0.3 * len(results)), 4.5))
        index = np.arange(len(results))
        ax.bar(index - 0.2, [m["nmse"] for m in results], 0.4, label="whole run")
        ax.bar(index + 0.2, [max(m["nmse_last5s"], 1e-12) for m in results], 0.4, label="last 5 s")
        ax.set_yscale("log"), ax.axhline(1e-1, color="k", lw=0.6, ls="--"), ax.axhline(1e-4, color="k", lw=0.6, ls=":")
        ax.set_xticks(index, [m["case"].replace(" K_env", "\nK_env").replace(" original", "\norig.")
                              .replace(" antagonist", "\nantag.") for m in results], rotation=90, fontsize=6)
        ax.set_ylabel("NMSE of the sensed torque"), ax.legend(fontsize=8)
        figure.tight_layout()
        files.append(directory / "nmse.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
        shown = [m["case"] for m in results if m["stiffness"] == 100.0 and m["desired_torque"] == 5.0][:6]
        figure, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for label in shown:
            trace = traces[label]
            top.plot(trace["time"], trace["force_reading"], lw=0.8, label=label)
            bottom.plot(trace["time"], trace["q"][:, 0], lw=0.8)
        top.axhline(5.0, color="k", lw=0.6, ls="--")
        top.set_ylabel("sensed torque [N m]"), bottom.set_ylabel("angle [rad]"), bottom.set_xlabel("t [s]")
        top.legend(fontsize=6)
        figure.tight_layout()
        files.append(directory / "torque_angle.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
    if switches:
        figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
        rules = sorted({m["rule"] for m in switches})
        peaks = sorted({m["peak_error_rad"] for m in switches})
        middle = peaks[len(peaks) // 2]
        for rule in rules:
            trace = traces[f"switch {rule} {middle:g}"]
            left.step(trace["time"][:40] * 1e3, -trace["torque_command"][:40, 0], where="post", label=rule)
            chosen = [m for m in switches if m["rule"] == rule]
            right.plot([m["peak_error_rad"] for m in chosen], [m["max_force_jump_at_switch"] for m in chosen], "o-",
                       label=f"{rule}: force jump [N m]")
            right.plot([m["peak_error_rad"] for m in chosen],
                       [m["released_energy_j"] / m["stored_energy_j"] for m in chosen], "s--",
                       label=f"{rule}: released / stored energy")
        left.set_xlabel("t [ms]"), left.set_ylabel("restoring force [N m]"), left.legend()
        left.set_title(f"released from x_max = {middle:g} rad")
        right.set_xlabel("x_max [rad]"), right.legend(fontsize=7), right.set_title("at the switch, per x_max")
        figure.tight_layout()
        files.append(directory / "switch.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
    return files


def crank_figures(directory: Path, config: dict, results, representative: dict, compositions) -> list:
    """Paper 002 Figs. 3-8 in spirit: the end-effector's path against the zero-force path and
    the normal force against time for the ``representative`` runs ({(composition, constrained):
    (trace, crank origin, measured mask)}), and the RMSE per composition (in the order of
    ``compositions``). Returns the files written."""
    plt = _pyplot()
    directory = Path(directory)
    files = []
    figure, (path_ax, force_ax) = plt.subplots(1, 2, figsize=(11, 4.5))
    for (composition, constrained), (trace, origin, measured) in representative.items():
        label = f"{composition}{', constrained' if constrained else ''}"
        if constrained:
            force_ax.plot(trace["time"], trace["force_reading"], lw=0.8, label=label)
        else:
            position = trace["truth.end_effector.position"][measured] - origin  # the true hand
            path_ax.plot(position[:, 0] * 1e3, position[:, 1] * 1e3, lw=0.8, label=label)
    angle = np.linspace(0, 2 * np.pi, 200)
    radius = config["task"]["radius_m"] * 1e3
    path_ax.plot(radius * np.cos(angle), radius * np.sin(angle), "k--", lw=0.8, label="zero-force path")
    path_ax.set_aspect("equal"), path_ax.set_xlabel("x [mm]"), path_ax.set_ylabel("y [mm]"), path_ax.legend(fontsize=7)
    path_ax.set_title("1-D nullspace, standard, unconstrained")
    force_ax.axhline(config["run"]["expected_normal_force_n"], color="k", ls="--", lw=0.8, label="expected 20.93 N")
    force_ax.set_xlabel("t [s]"), force_ax.set_ylabel("normal force f_n [N]"), force_ax.legend(fontsize=7)
    force_ax.set_title("1-D nullspace, standard, constrained")
    figure.tight_layout()
    files.append(directory / "crank_paths_forces.png")
    _save(figure, files[-1], dpi=110)
    plt.close(figure)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    panels = ((False, "radial_rmse_mm", "mm"), (True, "normal_force_rmse_n", "N"))
    for ax, (constrained, metric, unit) in zip(axes, panels):
        subset = results[results["case.constrained"] == constrained]
        if subset.empty:
            continue
        means = subset.groupby(["case.nullspace", "case.composition"])[metric].mean()
        spread = subset.groupby(["case.nullspace", "case.composition"])[metric].std().fillna(0.0)
        names = [c for c in compositions if c in subset["case.composition"].unique()]
        index = np.arange(len(names))
        for offset, dimension in zip((-0.2, 0.2), sorted(subset["case.nullspace"].unique())):
            ax.bar(index + offset, [means[(dimension, n)] for n in names], 0.4,
                   yerr=[spread[(dimension, n)] for n in names], label=f"{dimension}-D nullspace")
        ax.set_xticks(index, names, rotation=30, fontsize=8), ax.set_ylabel(f"RMSE [{unit}]"), ax.legend(fontsize=8)
        ax.set_title("constrained: normal force" if constrained else "unconstrained: radius")
    figure.tight_layout()
    files.append(directory / "crank_rmse.png")
    _save(figure, files[-1], dpi=110)
    plt.close(figure)
    return files


def model_error_figures(directory: Path, results, errors: list, compositions) -> list:
    """The model-error study: RMSE on the true state against the controller's model error, one
    line per composition (the mean over trials, bars one standard deviation), one panel per
    setting (``results``' ``setting``, ``error``, ``composition``, ``rmse`` and ``unit``; the
    errors in the order of ``errors``). Returns the files written."""
    plt = _pyplot()
    settings = list(dict.fromkeys(results["setting"]))
    columns = min(3, len(settings))
    rows = -(-len(settings) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4.6 * columns, 3.8 * rows), squeeze=False)
    for ax, setting in zip(axes.flat, settings):
        subset = results[results["setting"] == setting]
        levels = [e for e in errors if e in set(subset["error"])]
        grouped = subset.groupby(["composition", "error"])["rmse"]
        mean, spread = grouped.mean(), grouped.std().fillna(0.0)
        shown = [c for c in compositions if c in set(subset["composition"])]
        for rank, composition in enumerate(shown):
            dodge = 0.12 * (rank - (len(shown) - 1) / 2)
            ax.errorbar(np.arange(len(levels)) + dodge, [mean.get((composition, e), np.nan) for e in levels],
                        yerr=[spread.get((composition, e), 0.0) for e in levels], marker="o", ls="none", capsize=3,
                        label=composition)
        ax.set_xticks(np.arange(len(levels)), levels, rotation=40, ha="right", fontsize=7)
        ax.set_ylabel(f"RMSE [{subset['unit'].iloc[0]}]"), ax.set_title(setting, fontsize=9), ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(settings):]:
        ax.set_visible(False)
    figure.tight_layout()
    path = Path(directory) / "model_error_rmse.png"
    _save(figure, path, dpi=110)
    plt.close(figure)
    return [path]


def planar_figures(directory: Path, traces: dict, results: list) -> list:
    """Paper 002 Appendix B: the tip's path against its reference, and the x-RMSE per nullspace."""
    plt = _pyplot()
    directory = Path(directory)
    figure, (path_ax, bar_ax) = plt.subplots(1, 2, figsize=(10, 4))
    for dimension, trace in traces.items():
        position = trace["task.tip.position"]
        path_ax.plot(position[:, 0], position[:, 1], lw=0.8, label=f"{dimension}-D nullspace")
    reference = next(iter(traces.values()))["task.tip.target_position"]
    path_ax.plot(reference[:, 0], reference[:, 1], "k--", lw=0.8, label="zero-force point")
    path_ax.set_xlabel("x [m]"), path_ax.set_ylabel("y [m]"), path_ax.legend(fontsize=8)
    bar_ax.bar([f"{m['nullspace']}-D" for m in results], [m["x_rmse_mm"] for m in results])
    bar_ax.set_ylabel("x RMSE [mm]")
    figure.tight_layout()
    path = directory / "planar.png"
    _save(figure, path, dpi=110)
    plt.close(figure)
    return [path]


def singularity_figures(directory: Path, series: dict, results: dict, labels: dict) -> list:
    """The singularity study's figures, one per case and torque-rate limit, as the papers draw
    tracking: the end-effector's true error against time for each composition (its first law
    and rule), and below it the conditioning of J M^-1 J^T along each run. ``series`` and
    ``results`` are keyed alike; ``labels`` names the compositions. Returns the files written."""
    plt = _pyplot()
    files = []
    for case, limit in dict.fromkeys((m["case"], m["torque_rate_limit"]) for m in results.values()):
        figure, (top, bottom) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
        drawn = set()
        for key, metrics in results.items():
            if (metrics["case"], metrics["torque_rate_limit"]) != (case, limit) or metrics["composition"] in drawn:
                continue
            drawn.add(metrics["composition"])
            run = series[key]
            fic = "" if metrics["rule"] == "none" else f" ({metrics['law']}, {metrics['rule']})"
            top.semilogy(run["time"], np.maximum(run["error"], 1e-5) * 1e3, lw=1,
                         label=labels[metrics["composition"]] + fic)
            bottom.semilogy(run["conditioning_time"], run["conditioning"], lw=1)
        top.set_ylabel("|e| end-effector [mm]")
        top.legend(loc="upper right", fontsize=8)
        bottom.set_ylabel("cond(J M^-1 J^T)")
        bottom.set_xlabel("t [s]")
        rate = "no rate limit" if limit == "none" else f"rate limit {limit:g} N m/s"
        figure.suptitle(f"singularity, {case}, {rate}: end-effector error through the singular path")
        figure.tight_layout()
        files.append(Path(directory) / f"{case}_rate-{limit if limit == 'none' else f'{limit:g}'}_error.png")
        _save(figure, files[-1], dpi=110)
        plt.close(figure)
    return files


def fault_matrix(path: Path, matrix: dict) -> Path:
    """The fault suite's fault x controller matrix: a cell per run, green where it passed, red with
    its first failure in a word where it did not (``matrix``: faults, controllers and cells keyed by
    (fault, controller) as (passed, reason))."""
    plt = _pyplot()
    faults, controllers = matrix["faults"], matrix["controllers"]
    figure = plt.figure(figsize=(1.6 + 1.45 * len(controllers), 0.9 + 0.32 * len(faults)))
    ax = figure.add_subplot(1, 1, 1)
    colours = np.ones((len(faults), len(controllers), 3))
    for (fault, controller), (passed, reason) in matrix["cells"].items():
        row, column = faults.index(fault), controllers.index(controller)
        colours[row, column] = (0.75, 0.9, 0.75) if passed else (0.97, 0.72, 0.72)
        ax.text(column, row, reason, ha="center", va="center", fontsize=7)
    ax.imshow(colours, aspect="auto")
    passed = {c: sum(1 for (_, name), (ok, _) in matrix["cells"].items() if name == c and ok) for c in controllers}
    totals = {c: sum(1 for (_, name) in matrix["cells"] if name == c) for c in controllers}
    ax.set_xticks(range(len(controllers)), [f"{c} ({passed[c]}/{totals[c]})" for c in controllers], rotation=25,
                  ha="right", fontsize=8)
    ax.set_yticks(range(len(faults)), faults, fontsize=8)
    ax.set_xticks(np.arange(-0.5, len(controllers)), minor=True)
    ax.set_yticks(np.arange(-0.5, len(faults)), minor=True)
    ax.grid(which="minor", color="white", lw=1.5)
    ax.tick_params(which="minor", length=0)
    ax.set_title("fault x controller: pass, or the first failure (runs passed per controller)", fontsize=9)
    figure.tight_layout()
    _save(figure, path, dpi=110)
    plt.close(figure)
    return Path(path)


def zone_distance_figure(path: Path, times: np.ndarray, nearest: dict, shadow: np.ndarray, margin: float) -> Path:
    """The smallest distance [mm] between the arm's collision geometry and a keep-out zone over
    time, one line per run (``nearest``: label -> per-tick distance [m]), with the zone's surface,
    the barrier's margin and the zone's shadow (shaded)."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(11, 4))
    for label, distance in nearest.items():
        ax.plot(times[:len(distance)], np.asarray(distance) * 1e3, lw=0.9, label=label)
    ax.axhline(0.0, color="black", lw=1.0, label="the zone's surface")
    ax.axhline(margin * 1e3, color="grey", lw=0.8, ls="--", label="the barrier's margin")
    ax.fill_between(times, 0, 1, where=shadow[:len(times)], transform=ax.get_xaxis_transform(), color="orange",
                    alpha=0.15, label="the zone's shadow")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("smallest distance to the zone [mm]")
    ax.legend(fontsize=8, ncol=3)
    path = Path(path)
    _save(figure, path, dpi=110, bbox_inches="tight")
    plt.close(figure)
    return path


def teach_figure(path: Path, series: dict, release: float) -> Path:
    """Hand guiding: the hand's point and the flange per axis from where the flange started, and
    the hand's true force against the observer's estimate, with the release marked."""
    plt = _pyplot()
    figure, (motion, force) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    time, start = series["time"], series["flange"][0]
    for axis, colour in zip(range(3), ("C0", "C1", "C2")):
        label = "xyz"[axis]
        motion.plot(time, (series["hand"][:, axis] - start[axis]) * 1e3, "--", color=colour, lw=0.8,
                    label=f"hand {label}")
        motion.plot(time, (series["flange"][:, axis] - start[axis]) * 1e3, color=colour, lw=1.0,
                    label=f"flange {label}")
        force.plot(time, series["force"][:, axis], "--", color=colour, lw=0.8, label=f"true {label}")
        force.plot(time, series["estimate"][:, axis], color=colour, lw=1.0, label=f"estimated {label}")
    for axes in (motion, force):
        axes.axvline(release, color="k", lw=0.6, ls=":")
        axes.legend(fontsize=7, ncol=3)
    motion.set_ylabel("from the start [mm]")
    force.set_ylabel("hand force [N]"), force.set_xlabel("time [s] (dotted: the release)")
    figure.tight_layout()
    _save(figure, path, dpi=110)
    plt.close(figure)
    return Path(path)


def studio_figure(path: Path, trace, events: list) -> Path:
    """A saved studio run: the end-effector error per axis, the largest joint torque rate against
    the 1000 N m/s libfranka refuses, and the controller's storage with the external work, each
    with a line at every event (a push, a gain change, a fault, the stop button) and its name."""
    from agonist.app.analysis.metrics import torque_rates

    plt = _pyplot()
    time = trace["time"]
    figure, (error_ax, rate_ax, energy_ax) = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    error = 1e3 * trace["task.end_effector.error"][:, :3]
    for axis in range(3):
        error_ax.plot(time, error[:, axis], lw=0.8, label="xyz"[axis])
    error_ax.set_ylabel("end-effector error [mm]"), error_ax.legend(loc="upper right", fontsize=8)
    rates = torque_rates(trace["torque_command"], trace.meta["rate_hz"]).max(axis=1)
    rate_ax.semilogy(time[1:len(rates) + 1], np.maximum(rates, 1e-3), lw=0.6, color="black")
    rate_ax.axhline(1000.0, color="red", ls="--", lw=1, label="1000 N m/s")
    rate_ax.set_ylabel("max |dtau/dt| [N m/s]"), rate_ax.legend(loc="upper right", fontsize=8)
    energy_ax.plot(time, trace["energy_controller"], lw=0.8, label="stored (controller)")
    energy_ax.plot(time, trace["work_external"] - trace["work_external"][0], lw=0.8, label="external work")
    energy_ax.set_ylabel("energy [J]"), energy_ax.set_xlabel("t [s]"), energy_ax.legend(loc="upper right", fontsize=8)
    for event in events:
        if time[0] <= event.time <= time[-1]:
            for ax in (error_ax, rate_ax, energy_ax):
                ax.axvline(event.time, color="grey", lw=0.6, ls=":")
            error_ax.annotate(event.what.split(":")[0], (event.time, 1.0), xycoords=("data", "axes fraction"),
                              rotation=90, fontsize=7, va="top", ha="right")
    return _finish(plt, figure, path, "agonist studio: the saved run")
