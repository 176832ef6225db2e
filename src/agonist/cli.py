"""The ``agonist`` command line: list the experiments, reproduce one, run a config file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EPILOG = """examples:
  agonist list                                   what can be reproduced
  agonist reproduce figure8                      paper 000's figure-of-8, both rules, table + figures
  agonist reproduce figure8 --rule antagonist --rate 333.3 --out runs/fri
  agonist reproduce line --set law.hold_period_s=0.001 --set trajectory.peak_speed=0.7
  agonist reproduce crank --quick               paper 002's crank study, small grid, with ANOVA
  agonist reproduce crank --backend ray --workers 2
  agonist run my_experiment.toml                 a TOML file with experiment = "NAME" and overrides
  agonist demo                                   the force profile and a 1-DoF FIC trajectory

Results go to --out (default runs/NAME): report.md, and per rule trace.parquet, summary.json
and PNG figures. A bad experiment name, config field or output folder exits with code 2 and a
one-line reason; Ctrl-C keeps what has finished and exits with 130."""


def build_parser() -> argparse.ArgumentParser:
    from agonist import __version__

    parser = argparse.ArgumentParser(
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
    reproduce.add_argument("--rule", choices=["original", "antagonist"],
                           help="run one convergence rule only (default: both, side by side)")
    reproduce.add_argument("--rate", type=float, metavar="HZ", help="control rate [Hz] (e.g. 1000, 333.3, 200)")
    reproduce.add_argument("--duration", type=float, metavar="S", help="stop after S seconds of simulated time")
    reproduce.add_argument("--seed", type=int, metavar="N", help="seed of noise and pushes")
    sweep = reproduce.add_argument_group("sweeps (crank)")
    sweep.add_argument("--workers", type=int, default=2, metavar="N", help="parallel runs (default 2)")
    sweep.add_argument("--backend", default="local", metavar="NAME",
                       help="local (a process pool, default) or ray")
    sweep.add_argument("--address", metavar="ADDRESS", help="a Ray cluster's address (default: start a local one)")
    sweep.add_argument("--trials", type=int, metavar="N", help="seeded trials per cell")
    sweep.add_argument("--quick", action="store_true", help="the small grid (one condition, fewer trials)")
    run = commands.add_parser("run", help="run a TOML configuration file")
    run.add_argument("config", type=Path, help='a TOML file with experiment = "NAME" and the fields to change')
    _run_options(run)
    return parser


def _run_options(parser) -> None:
    parser.add_argument("--out", type=Path, metavar="DIR", help="output folder (default runs/NAME)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a config field, e.g. --set law.damping_translation=20 (repeatable)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _overrides(args) -> dict:
    from agonist.experiments.config import parse_value

    overrides = {}
    for item in args.set:
        if "=" not in item:
            raise ValueError(f"--set needs FIELD=VALUE, got '{item}'")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_value(value.strip())
    for option, key in (("rule", "run.rules"), ("rate", "run.rate_hz"), ("duration", "run.duration_s"),
                        ("seed", "run.seed"), ("trials", "sweep.trials")):
        value = getattr(args, option, None)
        if value is not None:
            overrides[key] = [value] if option == "rule" else value
    return overrides


def _output_folder(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".agonist-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise ValueError(f"output folder '{path}' is not writable: {error.strerror}") from None
    return path


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.command == "demo":
        from agonist import demo

        print(demo.run())
        return 0
    from agonist.experiments import registry

    try:
        if args.command == "list":
            for name, experiment in sorted(registry.experiments().items()):
                print(f"{name:<20} {experiment.description}")
            return 0
        if args.command == "reproduce":
            experiment = registry.get(args.name)
            config = registry.resolve(args.name, _overrides(args))
        else:
            experiment, config = registry.load(args.config)
            config = registry.merge_overrides(config, _overrides(args))
        out = _output_folder(args.out or Path("runs") / experiment.name)
        options = {"workers": getattr(args, "workers", 2), "backend": getattr(args, "backend", "local"),
                   "address": getattr(args, "address", None), "quick": getattr(args, "quick", False)}
        result = experiment.run(config, out, not args.no_progress, **options)
    except ValueError as error:  # ConfigError is a ValueError
        print(f"agonist: error: {error}", file=sys.stderr)
        return 2
    print(result.report)
    print(f"written to {out}/")
    interrupted = any(isinstance(m, dict) and m.get("interrupted") for m in result.metrics.values())
    return 130 if interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
