"""Per-call cost of FractalImpedance.update from Python, as ratios to a no-op bound call with the
same arguments (FractalImpedance._noop) measured in the same run: what the binding and the
conversion of the arguments cost, and what the controller adds. Run: python bench/bench_python.py
"""

import json

import numpy as np
from timing import report

import agonist as ag

ROUNDS, CALLS = 15, 20000


def main():
    fic = ag.FractalImpedance.pose(ag.Sigmoid(5000, 0.005, 0.006, 150), ag.Sigmoid(100, 0.057, 0.63, 100))
    e, de, v = np.full(6, 0.0052), np.full(6, 0.3), np.full(6, -0.3)
    e_list, de_list = e.tolist(), de.tolist()
    profile = fic.profiles[0]
    cases = {
        "baseline: FractalImpedance._noop(e, de)": lambda: fic._noop(e, de),
        "FractalImpedance.update(e, de)": lambda: fic.update(e, de),
        "FractalImpedance.update(e, de, v)": lambda: fic.update(e, de, v),
        "FractalImpedance.update(list, list)": lambda: fic.update(e_list, de_list),
        "Sigmoid.force(float)": lambda: profile.force(0.0052),
    }
    ratios = report("agonist Python benchmark", cases, ROUNDS, CALLS, unit="ns").ratios
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
