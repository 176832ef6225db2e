"""The type stubs of the compiled modules: shipped with the package (``_core.pyi``, ``_sim.pyi``
and the ``py.typed`` marker), the very ones nanobind's generator writes from the modules as built
(so that a change to the bindings cannot leave them stale), and read by mypy in a user's code."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import agonist
from extras import needed

PACKAGE = Path(agonist.__file__).parent
SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "stubs.sh"


@pytest.mark.parametrize("name", ["_core.pyi", "_sim.pyi", "py.typed"])
def test_the_package_ships_its_stubs(name):
    assert (PACKAGE / name).is_file(), f"{name} is missing from {PACKAGE}"


def test_the_stubs_are_the_generators_output_for_the_built_modules(tmp_path):
    needed("nanobind")
    subprocess.run(["bash", str(SCRIPT), str(tmp_path)], check=True, env={**os.environ, "PYTHON": sys.executable})
    for name in ("_core.pyi", "_sim.pyi"):
        fresh = (tmp_path / name).read_text()
        assert "class Controller" in fresh or name == "_sim.pyi", "the generator wrote the module's classes"
        assert (PACKAGE / name).read_text() == fresh, (
            f"{name} differs from the bindings as built: run `bash scripts/stubs.sh` and commit the stubs")


def test_mypy_reads_the_stubs_in_a_users_code(tmp_path):
    needed("mypy")
    (tmp_path / "user.py").write_text(
        "import agonist\n"
        "profile = agonist.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)\n"
        "force: float = profile.force(0.001)\n"
        "wrong = agonist.Sigmoid(stiffness='stiff', linear_limit=0.005, saturation=0.006, max_force=150.0)\n")
    # mypy finds the agonist this test imports: installed, or a source tree on the path
    path = os.pathsep.join([str(PACKAGE.parent), os.environ.get("PYTHONPATH", "")])
    result = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "user.py"], cwd=tmp_path,
                            capture_output=True, text=True, env={**os.environ, "PYTHONPATH": path})
    errors = [line for line in result.stdout.splitlines() if ": error:" in line]
    assert len(errors) == 1 and errors[0].startswith("user.py:4:") and '"stiffness"' in errors[0], result.stdout
