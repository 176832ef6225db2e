"""The agonist command where the reproduction app's dependencies cannot be imported: a one-line
hint to install ``agonist[experiments]`` and exit code 2, no traceback. Here the modules are
blocked in a fresh interpreter (``sys.modules[name] = None`` makes importing them fail);
``tests/library_only.py`` checks the same in a virtual environment that holds the library alone."""

import subprocess
import sys

import pytest

from agonist.app import cli


@pytest.mark.parametrize("blocked", [cli.APP_MODULES, ("pandas",), ("tqdm", "scipy")])
@pytest.mark.parametrize("argv", [["list"], ["reproduce", "figure8"], []])
def test_the_command_without_the_app_says_how_to_install_it(blocked, argv):
    script = (f"import sys\nfor name in {blocked!r}:\n    sys.modules[name] = None\n"
              f"from agonist.app import cli\nsys.exit(cli.main({argv!r}))")
    answer = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert answer.returncode == 2
    lines = answer.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in answer.stderr, answer.stderr
    missing = [name for name in cli.APP_MODULES if name in blocked]
    assert 'pip install "agonist[experiments]"' in lines[0] and f"missing: {', '.join(missing)}" in lines[0]
    assert answer.stdout == ""


def test_with_the_app_nothing_is_missing():
    assert cli.missing_app_modules() == []
