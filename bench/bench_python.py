"""Per-call cost of FractalImpedance.update from Python, as ratios to the cheapest bound call there
is, measured in the same run: agonist.wrap_angle(float), one float in and one float out, which
costs a call through the binding and almost nothing else. The ratios show what converting the
arguments and running the controller add to that. Run: python bench/bench_python.py
"""

import json

import numpy as np

import agonist as ag
from timing import report

ROUNDS, CALLS = 15, 20000


def main():
    fic = ag.FractalImpedance.pose(ag.Sigmoid(5000, 0.005, 0.006, 150), ag.Sigmoid(100, 0.057, 0.63, 100))
    e, de, v = np.full(6, 0.0052), np.full(6, 0.3), np.full(6, -0.3)
    e_list, de_list = e.tolist(), de.tolist()
    profile = fic.profiles[0]
    cases = {
        "baseline: wrap_angle(float)": lambda: ag.wrap_angle(0.0052),
        "FractalImpedance.update(e, de)": lambda: fic.update(e, de),
        "FractalImpedance.update(e, de, v)": lambda: fic.update(e, de, v),
        "FractalImpedance.update(list, list)": lambda: fic.update(e_list, de_list),
        "Sigmoid.force(float)": lambda: profile.force(0.0052),
    }
    ratios = report("agonist Python benchmark", cases, ROUNDS, CALLS, unit="ns").ratios
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
