"""The README's Python blocks run as written (in order, sharing one namespace), and the
quickstart's simulation does what its comments say: a finite run in which the end-effector
reaches its target and the output stage lets the command through healthy; the C++ quickstart
compiles."""

import pathlib
import re
import shutil
import subprocess
import sysconfig

import numpy as np

from extras import unavailable

REPOSITORY = pathlib.Path(__file__).resolve().parents[1]
README = REPOSITORY / "README.md"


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


def test_readme_cpp_block_compiles(tmp_path):
    """The README's C++ quickstart compiles as written, inside a function that declares the
    names it takes from the user's loop (the error, its rate, a Jacobian and the torque)."""
    compiler = shutil.which("g++")
    if compiler is None:
        unavailable("no g++ on this machine")
    blocks = re.findall(r"```cpp\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a C++ quickstart"
    eigen = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "include" / "eigen3"
    assert eigen.is_dir(), f"Eigen's headers (the cmeel-eigen wheel) are not at {eigen}"
    for index, block in enumerate(blocks):
        lines = block.splitlines()
        includes = [line for line in lines if line.startswith("#include")]
        body = [line for line in lines if not line.startswith("#include")]
        source = tmp_path / f"readme_{index}.cpp"
        source.write_text("\n".join(includes + [
            "void quickstart(const agonist::Vector6d& error, const agonist::Vector6d& error_rate,",
            "                const Eigen::Matrix<double, 6, 7>& J, Eigen::Matrix<double, 7, 1>& tau) {",
            *body, "}", ""]))
        result = subprocess.run([compiler, "-std=c++17", "-fsyntax-only", f"-I{REPOSITORY / 'include'}", f"-I{eigen}",
                                 str(source)], capture_output=True, text=True)
        assert result.returncode == 0, f"README C++ block {index + 1} does not compile:\n{result.stderr}"
