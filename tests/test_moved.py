"""The app's import paths before 0.2 still work until 0.3: each old module gives the objects of
the module it moved to, with a DeprecationWarning that names the new path."""

import json
import subprocess
import sys

from agonist._moved import MOVED

SCRIPT = """
import importlib, json, warnings
from agonist._moved import MOVED
found = {}
for old, targets in MOVED.items():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    new = [importlib.import_module(target) for target in targets]
    names = [name for target in new for name in vars(target) if not name.startswith("__")]
    same = all(getattr(module, name) is next(getattr(t, name) for t in new if hasattr(t, name)) for name in names)
    found[old] = {"warned": [str(w.message) for w in caught if w.category is DeprecationWarning], "same": same,
                  "names": len(names)}
print(json.dumps(found))
"""


def test_every_old_path_gives_the_new_modules_objects_with_a_deprecation_warning():
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True)
    found = json.loads(done.stdout)
    assert set(found) == set(MOVED)
    for old, result in found.items():
        assert result["same"] and result["names"] > 0, old
        assert any(old in message and all(target in message for target in MOVED[old])
                   for message in result["warned"]), (old, result["warned"])


def test_the_old_paper000_path_joins_the_study_and_the_harness():
    script = ("import warnings; warnings.simplefilter('ignore')\n"
              "from agonist.experiments.paper000 import PAPER_RMSE_MM, plan_arm\n"
              "from agonist.experiments import registry, faults\n"
              "print(plan_arm.__module__, PAPER_RMSE_MM['free'], registry.get('faults').name, faults.__name__)")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["agonist.app.harness.arm_on_path", "(5.6,", "4.6,", "6.1)", "faults", "agonist.experiments.faults"]
