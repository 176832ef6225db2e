"""The bindings against the shared test vectors (tests/vectors/fic_sequences.txt): the C++ test
tests/cpp/test_vectors.cpp reads the same file, so C++ and Python give the same outputs for the
same inputs, and both match the plain-Python reference of SPEC 1-2 that wrote it."""

import math
import pathlib
import subprocess
import sys

import agonist as ag
from reference_fic import ReferenceAxis, ReferenceProfile

VECTORS = pathlib.Path(__file__).with_name("vectors")


def read_cases():
    cases, case = [], None
    for line in (VECTORS / "fic_sequences.txt").read_text().splitlines():
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0] == "case":
            case = {"name": words[1], "steps": []}
            cases.append(case)
        elif words[0] == "options":
            case["options"] = dict(zip(["rule", "rest_band", "rest_phase", "damping", "hold_period", "delay_ticks"],
                                       [words[1], float(words[2]), words[3], *map(float, words[4:])]))
        elif words[0] == "profile":
            case["profile"] = [words[1], *map(float, words[2:])]
        elif words[0] == "step":
            case["steps"].append([float(w) for w in words[1:]])
    return cases


def close(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-9 * (1 + abs(b))


def test_bindings_match_shared_vectors():
    cases = read_cases()
    assert len(cases) >= 20
    for case in cases:
        kind, *numbers = case["profile"]
        profile = ag.Linear(numbers[0]) if kind == "linear" else ag.Sigmoid._sized(*numbers)  # the corpus's own
        fic = ag.FractalImpedance([profile], **case["options"])
        for index, (e, de, v, h, diverging, x_max, energy) in enumerate(case["steps"]):
            out = fic.update([e], [de], [v])[0]
            where = f"{case['name']} step {index}"
            assert close(out, h), f"{where}: {out} vs {h}"
            assert bool(fic.diverging[0]) == bool(diverging), where
            assert close(fic.peak_error[0], x_max), where
            assert close(fic.stored_energy[0], energy), where


def test_reference_still_writes_the_shared_vectors():
    """The file is what the reference produces now (regenerate it after a deliberate change)."""
    for case in read_cases():
        kind, *numbers = case["profile"]
        profile = (ReferenceProfile("linear", numbers[0]) if kind == "linear"
                   else ReferenceProfile("sigmoid", *numbers))
        options = case["options"]
        axis = ReferenceAxis(profile, **options)
        for e, de, v, h, *_ in case["steps"]:
            assert close(axis.update(e, de, v), h), case["name"]


def test_generator_is_deterministic(tmp_path):
    script = VECTORS / "make_vectors.py"
    copy = tmp_path / "make_vectors.py"
    copy.write_text(script.read_text().replace(
        'pathlib.Path(__file__).resolve().parents[1]', repr(str(VECTORS.parent))))
    subprocess.run([sys.executable, str(copy)], check=True, capture_output=True)
    assert (tmp_path / "fic_sequences.txt").read_text() == (VECTORS / "fic_sequences.txt").read_text()
