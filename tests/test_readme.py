"""The README's Python blocks run as written (in order, sharing one namespace), and the
quickstart's simulation does what its comments say: a finite run in which the end-effector
reaches its target and the output stage lets the command through healthy."""

import pathlib
import re

import numpy as np

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(capsys):
    text = README.read_text()
    assert len(text.splitlines()) <= 200, "the README stays at most 200 lines: the rest goes to docs/"
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a Python quickstart"
    namespace = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    trace, controller = namespace["trace"], namespace["controller"]
    assert np.all(np.isfinite(trace["torque_command"]))
    assert controller.fault_reason.name == "none"
    assert namespace["error"] < 0.1 * np.linalg.norm([0.0, 0.1, -0.05]), "the FIC closes most of the 112 mm"
    assert "final error" in capsys.readouterr().out
