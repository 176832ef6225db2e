"""The package's layers, read from the source of every module of agonist (pkgutil + ast) and from
its folders: the reproduction app is ``agonist/app``, the library is everything else. The library
never imports the app nor the app's dependencies, not even inside a function; there is no import
circle among agonist's modules; and a plain ``import agonist`` loads the simulation layer and none
of the app's dependencies."""

import ast
import importlib.util
import json
import pkgutil
import subprocess
import sys

import pytest

import agonist

#: The reproduction app: one folder.
APP = ("agonist.app",)
#: What the library holds at its top level (a new part is placed here on purpose): the compiled
#: core and loop, the errors and the checks, the arm (robot, description, packaged models), the
#: control tree, the sizing (m_eff, a_loop, the sampled-data law, the gain design), planning,
#: simulation, real-arm loops, telemetry, and the shim of the old import paths.
LIBRARY_PARTS = {"agonist", "agonist._core", "agonist._sim", "agonist._build_info", "agonist._moved", "agonist.errors",
                 "agonist.validation", "agonist.arm", "agonist.telemetry", "agonist.control", "agonist.design",
                 "agonist.planning", "agonist.sim", "agonist.robots"}
#: What `pip install "agonist[experiments]"` (and the ray extra) adds to the library's dependencies.
APP_DEPENDENCIES = ("pandas", "statsmodels", "scipy", "pyarrow", "matplotlib", "tqdm", "ray", "tomli", "imageio",
                    "imageio_ffmpeg")


def under(module: str, roots) -> bool:
    """Whether ``module`` is one of ``roots`` or inside one of them (the root package only as itself)."""
    return any(module == root or (root != "agonist" and module.startswith(root + ".")) for root in roots)


def agonist_modules() -> dict:
    """{module name: path of its source, or None for a compiled one} of every module of the
    installed package."""
    modules = {"agonist": agonist.__file__}
    for info in pkgutil.walk_packages(agonist.__path__, "agonist."):
        origin = importlib.util.find_spec(info.name).origin
        modules[info.name] = origin if origin and origin.endswith(".py") else None
    return modules


MODULES = agonist_modules()
COMPILED = ("agonist._core", "agonist._sim")


def imports_of(name: str, path: str) -> set:
    """Every module ``name`` imports, at the top or inside a function: a ``from X import y`` that
    names a submodule counts as an import of ``X.y``, any other as one of ``X``."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    package = name if path.endswith("__init__.py") else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([base] if base else []))
            for alias in node.names:
                found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base)
    return found


GRAPH = {name: imports_of(name, path) if path else set() for name, path in MODULES.items()}


def library(name: str) -> bool:
    return not under(name, APP)


def test_the_folders_are_the_library_and_the_app():
    tops = {".".join(name.split(".")[:2]) for name in MODULES if library(name)}
    assert tops == LIBRARY_PARTS, f"place these in the library or in agonist/app: {tops ^ LIBRARY_PARTS}"
    assert any(under(name, APP) for name in MODULES) and len(MODULES) > 40, "the walk found the package's modules"
    assert all(MODULES[name] is None for name in COMPILED), "the compiled modules are there"


@pytest.mark.parametrize("name", sorted(name for name in MODULES if library(name)))
def test_library_module_imports_neither_the_app_nor_its_dependencies(name):
    upward = sorted(target for target in GRAPH[name] if under(target, APP))
    assert not upward, f"{name} imports the app: {upward}"
    dependencies = sorted(target for target in GRAPH[name] if target.split(".")[0] in APP_DEPENDENCIES)
    assert not dependencies, f"{name} imports an app dependency: {dependencies}"


def test_no_library_module_imports_the_package_root():
    upward = sorted(name for name in MODULES if name != "agonist" and library(name) and "agonist" in GRAPH[name])
    assert not upward, f"these import the package root, an arrow up the layers: {upward}"


def test_sim_does_not_import_control():
    upward = sorted((name, target) for name in MODULES if under(name, ("agonist.sim",))
                    for target in GRAPH[name] if under(target, ("agonist.control",)))
    assert not upward, upward


def reachable(start: str) -> set:
    """Every agonist module ``start`` imports, directly or through others."""
    seen, stack = set(), [start]
    while stack:
        for target in GRAPH[stack.pop()]:
            if target in MODULES and target not in seen:
                seen.add(target)
                stack.append(target)
    return seen


def test_the_sweep_engine_does_not_reach_the_experiments():
    experiments = ("agonist.app.experiment", "agonist.app.registry", "agonist.app.config", "agonist.app.harness",
                   "agonist.app.studies", "agonist.app.reports")
    reached = sorted(target for target in reachable("agonist.app.sweep") if under(target, experiments))
    assert not reached, reached


def test_there_is_no_import_circle():
    circles = sorted(name for name in MODULES if name in reachable(name))
    assert not circles, f"these modules import themselves through others: {circles}; e.g. " + describe_circle(circles)


def describe_circle(circles: list) -> str:
    """One circle through the first of ``circles``, as a -> b -> ... -> a."""
    if not circles:
        return ""
    start, path, seen = circles[0], [circles[0]], set()
    while True:
        step = next(target for target in sorted(GRAPH[path[-1]])
                    if target in MODULES and (target == start or (start in reachable(target) and target not in seen)))
        path.append(step)
        seen.add(step)
        if step == start:
            return " -> ".join(path)


def test_import_agonist_loads_the_simulation_and_no_app_dependency():
    script = ("import json, sys\n"
              "import agonist\n"
              "print(json.dumps({'loaded': sorted(name for name in sys.modules if name.split('.')[0] in "
              f"{APP_DEPENDENCIES!r}),\n"
              "                  'agonist': sorted(name for name in sys.modules if name.startswith('agonist')),\n"
              "                  'simulate': callable(agonist.sim.simulate),\n"
              "                  'planning': hasattr(agonist.planning, 'FigureEight')}))")
    answer = json.loads(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                       check=True).stdout)
    assert answer["loaded"] == []
    assert answer["simulate"] and answer["planning"]
    assert "agonist.sim.loop" in answer["agonist"] and "agonist.planning.posture" in answer["agonist"]
    assert not [name for name in answer["agonist"] if under(name, APP)]


def test_the_error_types_have_one_import_path():
    """Every module takes the error types from agonist.errors, which takes them from the core."""
    error_names = {"AgonistError", "ConfigError"}
    elsewhere = []
    for name, path in MODULES.items():
        if path is None or name in ("agonist", "agonist.errors"):
            continue
        for node in ast.walk(ast.parse(open(path, encoding="utf-8").read(), path)):
            if isinstance(node, ast.ImportFrom) and node.module == "agonist._core":
                elsewhere += [(name, alias.name) for alias in node.names if alias.name in error_names]
    assert not elsewhere, f"import these from agonist.errors: {elsewhere}"
