"""The ``agonist`` command line (the reproduction app): list the experiments, reproduce one, run a
config file. On an install of the library alone it says, in one line, how to install the app."""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

#: The modules the reproduction app imports beyond the library's (the ``experiments`` extra).
APP_MODULES = ("pandas", "statsmodels", "scipy", "pyarrow", "matplotlib", "tqdm") + (
    ("tomli",) if sys.version_info < (3, 11) else ())
#: The modules ``--video`` needs beyond them (also in the ``experiments`` extra).
VIDEO_MODULES = ("imageio", "imageio_ffmpeg")
#: The modules ``agonist studio`` needs beyond them (the ``studio`` extra).
STUDIO_MODULES = ("viser",)

EPILOG = """examples:
  agonist list                                   what can be reproduced
  agonist reproduce figure8                      paper 000's figure-of-8, both rules, table + figures
  agonist reproduce figure8 --rule antagonist --rate 333.3 --out runs/fri
  agonist reproduce line --set law.hold_period_s=0.001 --set trajectory.peak_speed=0.7
  agonist reproduce crank --quick               paper 002's crank study, small grid, with ANOVA
  agonist reproduce crank --backend ray --workers 2
  agonist run my_experiment.toml                 a TOML file with experiment = "NAME" and overrides
  agonist check figure8 --set run.rate_hz=500    validate a configuration without running it
  agonist reproduce figure8 --out runs/a --force  write into a folder that holds another configuration
  agonist reproduce figure8-franka               the figure-of-8 on franky-sim's FR3 through libfranka
  agonist reproduce figure8-franka --robot-ip 172.16.0.2 --dry-run   a real arm: the checks, no motion
  agonist demo                                   the force profile and a 1-DoF FIC trajectory
  agonist studio                                 the arm live in the browser: drag targets, push, retune

Results go to --out (default runs/NAME): report.md, report.html (the report, figures, videos,
configuration and versions on one self-contained page), and per rule trace.parquet,
summary.json and PNG figures (and an MP4 with --video), each written atomically. A folder
holding another configuration's results is refused unless --force is given (a rerun of the
same configuration overwrites its own). A bad experiment name, option, config field or output
folder exits with code 2 and a one-line reason (`agonist check` reports the same without
running); Ctrl-C keeps what has finished, says so in the report, the summaries and
report.html, and exits with 130. A robot that ends a run (a libfranka error) keeps what was
recorded, marked interrupted, and exits with code 2 and libfranka's message."""


class UsageError(ValueError):
    """A command line argparse refuses (reported in one line, exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one-line UsageErrors instead of usage and an exit."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    from agonist import __version__

    parser = _Parser(
        prog="agonist", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="agonist: passive, composable impedance control of torque-controlled robots "
                    "(fractal impedance, superposition, nullspace projection), and the simulations "
                    "that reproduce its papers next to the papers' numbers.")
    parser.add_argument("--version", action="version", version=f"agonist {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.add_parser("demo", help="print paper 000's force profile and a 1-DoF fractal-impedance trajectory")
    commands.add_parser("list", help="list the experiments")
    reproduce = commands.add_parser("reproduce", help="run an experiment with its packaged configuration",
                                    formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    reproduce.add_argument("name", help="the experiment (see `agonist list`)")
    _run_options(reproduce)
    _shortcuts(reproduce)
    sweep = reproduce.add_argument_group("sweeps (crank)")
    sweep.add_argument("--workers", type=int, default=2, metavar="N", help="parallel runs (default 2)")
    sweep.add_argument("--backend", default="local", choices=["local", "ray"],
                       help="local (a process pool, default) or ray")
    sweep.add_argument("--address", metavar="ADDRESS", help="a Ray cluster's address (default: start a local one)")
    sweep.add_argument("--quick", action="store_true", help="the small grid (one condition, fewer trials)")
    run = commands.add_parser("run", help="run a TOML configuration file")
    run.add_argument("config", type=Path, help='a TOML file with experiment = "NAME" and the fields to change')
    _run_options(run)
    studio = commands.add_parser("studio", help="the simulated arm live in the browser, on the hardware plant behind "
                                                "the output stage (needs agonist[studio])")
    studio.add_argument("--robot", metavar="NAME|PATH", help="the arm (as for reproduce; default kuka_lwr4)")
    studio.add_argument("--gains", choices=["table", "auto"], default="table",
                        help="table: Table 1's profiles; auto: designed for the arm and the rate")
    studio.add_argument("--plant", choices=["hardware", "papers"], default="hardware", help="the simulated plant")
    studio.add_argument("--law", choices=["interface", "sampled-data", "papers"], default="interface",
                        help="interface: the continuous rule under the 1000 N m/s rate bound (default)")
    studio.add_argument("--trajectory", choices=["figure8", "line"], default="figure8",
                        help="the path the page's \"path\" runs (paper 000's figure-of-8 or line)")
    studio.add_argument("--host", default="127.0.0.1", help="the address the page is served on (default 127.0.0.1)")
    studio.add_argument("--port", type=int, default=8080, help="the page's port (default 8080)")
    studio.add_argument("--out", type=_folder, default=Path("runs/studio"), metavar="DIR",
                        help="where \"save run\" writes (default runs/studio)")
    studio.add_argument("--robot-ip", metavar="IP",
                        help="a Franka through libfranka instead of the simulation: its state live, with the stop "
                             "button (needs agonist[franka]); \"simulator\" starts franky-sim")
    studio.add_argument("--allow-commands", action="store_true",
                        help="with --robot-ip: hold the arm with figure8-franka's controller and let the page move "
                             "its targets and change its gains")
    check = commands.add_parser("check", help="validate a configuration (an experiment or a TOML file) without "
                                              "running it: exit 0 and OK, or 2 and the reason")
    check.add_argument("target", metavar="NAME|FILE", help="an experiment (see `agonist list`) or a TOML file")
    _overrides_option(check)
    _shortcuts(check)
    return parser


def _overrides_option(parser) -> None:
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a config field, e.g. --set law.damping_translation=20 (repeatable)")


def _shortcuts(parser) -> None:
    """The options that stand for config fields (see _overrides)."""
    from agonist._core import ConvergenceRule

    parser.add_argument("--rule", choices=list(ConvergenceRule.__members__),
                        help="run one convergence rule only (default: the config's rules, side by side)")
    parser.add_argument("--rate", type=float, metavar="HZ", help="control rate [Hz] (e.g. 1000, 333.3, 200)")
    parser.add_argument("--duration", type=float, metavar="S", help="stop after S > 0 seconds of simulated time")
    parser.add_argument("--seed", type=int, metavar="N", help="seed of noise and pushes")
    parser.add_argument("--trials", type=int, metavar="N", help="seeded trials per cell (crank)")
    arm = parser.add_argument_group("your own arm (figure8, line, figure8-hardware, faults)")
    arm.add_argument("--robot", metavar="NAME|PATH",
                     help="kuka_lwr4 (default), kuka_iiwa7, kuka_iiwa14, panda, ur3, ur5, ur10, xarm7, or a .urdf or "
                          "MJCF file; its frames default to auto")
    arm.add_argument("--end-effector", metavar="FRAME", help='the end-effector frame ("auto": the tip of the arm)')
    arm.add_argument("--elbow", metavar="FRAME", help='the elbow frame; "none" for no elbow task, "auto" to find it')
    arm.add_argument("--gains", choices=["table", "auto"],
                     help="table: the configuration's profiles (Table 1's); auto: designed for the arm and the rate")
    franka = parser.add_argument_group("a Franka through libfranka (figure8-franka)")
    franka.add_argument("--robot-ip", metavar="IP", help="the robot's address (default: franky-sim, started on a free "
                                                         "loopback address)")
    franka.add_argument("--dry-run", action="store_true", default=None,
                        help="connect, check and time the loop on the robot's state, commanding zero torque")


def _folder(text: str) -> Path:
    """A folder named on the command line; an empty name (which would be the current folder) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"give a folder, got {text!r}")
    return Path(text)


def _run_options(parser) -> None:
    parser.add_argument("--out", type=_folder, metavar="DIR", help="output folder (default runs/NAME)")
    parser.add_argument("--force", action="store_true",
                        help="write into an output folder that holds another configuration's results")
    _overrides_option(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--docs", type=Path, metavar="DIR",
                        help="also write the report and figures as the docs page DIR/NAME.md")
    parser.add_argument("--video", action="store_true",
                        help="also write an MP4 of the simulated arm (experiments that have one; needs imageio)")


def _page_name(experiment, config: dict) -> str:
    """A docs page's name: the experiment's, then the arm's when it is not the packaged one and
    ``designed`` for designed gains where the packaged configuration has the table's
    (``figure8-hardware-panda-designed``), so that another arm's page sits beside the paper's."""
    run, defaults = config.get("run", {}), experiment.defaults().get("run", {})
    robot = [Path(run["robot"]).stem] if run.get("robot", defaults.get("robot")) != defaults.get("robot") else []
    design, packaged = config.get("gains", {}).get("design"), experiment.defaults().get("gains", {}).get("design")
    designed = ["designed"] if design == "auto" and packaged != "auto" else []
    return "-".join([experiment.name, *robot, *designed])


def _check_zones(config: dict) -> None:
    """A configuration with zones: its arm planned, and ConfigError when the start posture is
    inside a keep-out zone or outside a keep-in one (docs/theory.md, "Zones")."""
    if not config.get("zones"):
        return
    from agonist.app.harness import arm_on_path
    from agonist.app.harness import zones as zone_config
    from agonist.arm.robot import Robot

    planned, plan_ = arm_on_path.plan_arm(config)
    robot = Robot.load(plan_.arm.path)
    zone_config.check_start(zone_config.zone_barrier(planned, robot, plan_.arm.path), robot, plan_.track.q[0])


def _overrides(args) -> dict:
    from agonist.app.config import parse_value

    overrides = {}
    for item in args.set:
        if "=" not in item:
            raise ValueError(f"--set needs FIELD=VALUE, got '{item}'")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_value(value.strip())
    for option, key in (("rule", "run.rules"), ("rate", "run.rate_hz"), ("duration", "run.duration_s"),
                        ("seed", "run.seed"), ("trials", "sweep.trials"), ("robot", "run.robot"),
                        ("end_effector", "end_effector.frame"), ("elbow", "elbow.frame"), ("gains", "gains.design"),
                        ("robot_ip", "franka.robot_ip"), ("dry_run", "franka.dry_run")):
        value = getattr(args, option, None)
        if value is not None:
            overrides[key] = [value] if option == "rule" else value
    if getattr(args, "robot", None) is not None:  # another arm's frames are not the LWR's: find them unless given
        overrides.setdefault("end_effector.frame", "auto")
        overrides.setdefault("elbow.frame", "auto")
    return overrides


def _configuration(args) -> tuple:
    """(experiment, config) of a command line: a packaged experiment or a TOML file, with the
    overrides applied and the whole configuration checked against the schema."""
    from agonist.app import registry

    target = args.name if args.command == "reproduce" else args.config if args.command == "run" else args.target
    if args.command == "run" or (args.command == "check" and (str(target).endswith(".toml") or Path(target).is_file())):
        experiment, config = registry.load(target)
        return experiment, registry.merge_overrides(config, _overrides(args), experiment=experiment)
    return registry.get(target), registry.resolve(target, _overrides(args))


def _write_html(argv, name: str, report: str, files: list, config: dict, options: dict, out: Path,
                started: float, interrupted: bool) -> Path:
    """Writes the run's report.html into ``out`` (agonist.app.reports.html_report)."""
    from agonist.app.reports.docs_pages import command_line
    from agonist.app.reports.html_report import write_report

    shown = {key: value for key, value in options.items() if value is not None}
    return write_report(out, name, report, files, config, interrupted=interrupted, options=shown,
                        command=command_line(sys.argv[1:] if argv is None else argv),
                        elapsed_s=time.monotonic() - started)


def _studio(args) -> int:
    """``agonist studio``: serves the page until Ctrl-C."""
    missing = missing_app_modules(STUDIO_MODULES)
    if missing:
        return _fail(f"agonist studio needs {', '.join(missing)}: pip install \"agonist[studio]\"")
    from agonist.app.studio import page, session
    from agonist.errors import RobotError

    if args.allow_commands and args.robot_ip is None:
        return _fail("agonist studio: --allow-commands is for a Franka (--robot-ip IP); the simulated arm always "
                     "takes the page's commands")
    try:
        if args.robot_ip is not None:
            return _studio_on_a_franka(args)
        settings = session.StudioSettings(robot=args.robot or "kuka_lwr4", gains=args.gains, plant=args.plant,
                                          law=args.law, trajectory=args.trajectory)
        page.serve(session.Session(settings), args.host, args.port, args.out)
    except (ValueError, OSError, RobotError) as error:  # ConfigError is a ValueError; OSError: the port is taken
        return _fail(error)
    return 0


def _studio_on_a_franka(args) -> int:
    """``agonist studio --robot-ip IP``: the page of a Franka (franky-sim's for "simulator")."""
    from contextlib import nullcontext

    from agonist.app.studio import page
    from agonist.app.studio.franka_session import FrankaSession
    from agonist.robots import FrankySim

    with FrankySim() if args.robot_ip == "simulator" else nullcontext() as simulator:
        address = simulator.address if simulator is not None else args.robot_ip
        page.serve(FrankaSession(address, args.allow_commands), args.host, args.port, args.out)
    return 0


def _fail(message) -> int:
    print(f"agonist: error: {message}", file=sys.stderr)
    return 2


def missing_app_modules(modules=APP_MODULES) -> list:
    """The ``modules`` (default APP_MODULES) that cannot be imported here."""
    return [name for name in modules if importlib.util.find_spec(name) is None]


def main(argv=None) -> int:
    missing = missing_app_modules()
    if missing:
        return _fail(f"the agonist command is the reproduction app, which is not installed (missing: "
                     f"{', '.join(missing)}): pip install \"agonist[experiments]\"")
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except UsageError as error:
        return _fail(error)
    if args.command is None:
        parser.print_help()
        return 2
    missing = missing_app_modules(VIDEO_MODULES) if getattr(args, "video", False) else []
    if missing:
        return _fail(f"--video needs {', '.join(missing)}: pip install \"agonist[experiments]\"")
    if args.command == "demo":
        from agonist import demo

        print(demo.run())
        return 0
    if args.command == "studio":
        return _studio(args)
    from agonist.app import registry
    from agonist.app.folders import claim_folder
    from agonist.errors import RobotError

    out, options, started = None, {}, time.monotonic()
    try:
        if args.command == "list":
            for name, experiment in sorted(registry.experiments().items()):
                print(f"{name:<20} {experiment.description}")
            return 0
        experiment, config = _configuration(args)
        if getattr(args, "video", False) and not experiment.videos:
            filmed = sorted(name for name, known in registry.experiments().items() if known.videos)
            raise ValueError(f"--video: {experiment.name} makes no video; those that do: {', '.join(filmed)}")
        if args.command == "check":
            _check_zones(config)
            if experiment.check is not None:
                experiment.check(config)
            print(f"agonist: OK: {experiment.name} configuration is valid")
            return 0
        out = claim_folder(args.out or Path("runs") / experiment.name,
                           {"experiment": experiment.name, "config": config, "quick": getattr(args, "quick", False)},
                           args.force)
        options = {"workers": getattr(args, "workers", 2), "backend": getattr(args, "backend", "local"),
                   "address": getattr(args, "address", None), "quick": getattr(args, "quick", False)}
        if experiment.videos:
            options["video"] = args.video
        started = time.monotonic()
        result = experiment.run(config, out, not args.no_progress, **options)
    except (ValueError, RobotError) as error:  # ConfigError is a ValueError; RobotError: libfranka outside a run
        return _fail(error)
    except KeyboardInterrupt:  # an experiment that does not keep its partial results itself
        from agonist.app.outputs import write_text

        if out is None:
            return 130
        text = (f"## {experiment.name}\n\n**Interrupted** (Ctrl-C) before the report was written: the files here "
                "are the runs that finished.\n")
        write_text(out / "report.md", text)
        _write_html(argv, experiment.name, text, [], config, options, out, started, interrupted=True)
        print(f"agonist: interrupted; what finished is in {out}/", file=sys.stderr)
        return 130
    print(result.report)
    page = _write_html(argv, experiment.name, result.report, result.files, config, options, out, started,
                       result.interrupted)
    print(f"written to {out}/ (the page: {page})")
    if result.error is not None:
        return _fail(f"{experiment.name} ended early: {result.error}; what was recorded is in {out}/")
    if args.docs is not None and not result.interrupted:
        from agonist.app.reports.docs_pages import command_line, write_page

        page = write_page(_page_name(experiment, config), result, args.docs,
                          command_line(sys.argv[1:] if argv is None else argv), out, time.monotonic() - started,
                          experiment.description)
        print(f"docs page: {page}")
    return 130 if result.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
