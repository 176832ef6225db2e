"""The statistics of paper 002 sec. II-E on a crank sweep's results (statsmodels): two-way
ANOVAs of RMSE(0) - RMSE(I) over nullspace dimension x condition, and of RMSE(I) - RMSE(W) over
weighting x condition for each nullspace dimension, each for the constraint off (radial RMSE,
mm) and on (normal-force RMSE, N), with post-hoc t-tests, and the paper's claims checked."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

METRIC = {False: ("radial_rmse_mm", "mm"), True: ("normal_force_rmse_n", "N")}
KEYS = ["case.nullspace", "case.condition", "case.trial"]


@dataclass
class CrankStatistics:
    """ANOVA tables (as records), post-hoc tests and the claims, ready for the report."""

    anovas: list = field(default_factory=list)  # dicts: name, constrained, nullspace, table (records)
    posthoc: list = field(default_factory=list)
    claims: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The ANOVAs, post-hoc tests and summary as plain data (NaN where not estimable)."""
        return json.loads(json.dumps({"anovas": self.anovas, "posthoc": self.posthoc, "summary": self.summary},
                                     default=float))

    def tables_markdown(self) -> str:
        lines = []
        for anova in self.anovas:
            if not anova["table"]:
                lines += [f"**{anova['name']}**: not estimable (one observation per cell; run more trials)", ""]
                continue
            lines += [f"**{anova['name']}** (constraint {'on' if anova['constrained'] else 'off'}"
                      + (f", {anova['nullspace']}-D nullspace" if anova["nullspace"] else "") + ")", "",
                      "| source | F | df | p |", "|---|---|---|---|"]
            residual = next((row["df"] for row in anova["table"] if row["source"] == "Residual"), float("nan"))
            for row in anova["table"]:
                if row["source"] != "Residual":
                    lines.append(f"| {row['source']} | {row['F']:.3g} | ({row['df']:.0f}, {residual:.0f}) | "
                                 f"{row['p']:.3g} |")
            lines.append("")
        if self.posthoc:
            lines += ["**post-hoc t-tests** (one-sample, against 0)", "", "| difference | group | mean | t | p |",
                      "|---|---|---|---|---|"]
            lines += [f"| {t['difference']} | {t['group']} | {t['mean']:.3g} {t['unit']} | {t['t']:.3g} | "
                      f"{t['p']:.3g} |" for t in self.posthoc]
        return "\n".join(lines)


def _differences(results: pd.DataFrame, metric: str, reference: str, others: list) -> pd.DataFrame:
    """RMSE(reference) - RMSE(other) paired by nullspace, condition and trial."""
    table = results.pivot_table(index=KEYS, columns="case.composition", values=metric)
    rows = []
    for other in others:
        if reference in table and other in table:
            difference = (table[reference] - table[other]).dropna().rename("difference").reset_index()
            difference["weighting"] = other
            rows.append(difference)
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def _anova(data: pd.DataFrame, factors: list) -> list:
    """A two-way ANOVA (type II) of ``difference`` over the factors that have more than one
    level; with one observation per cell the interaction is left out."""
    from statsmodels.formula.api import ols
    from statsmodels.stats.anova import anova_lm

    used = [f for f in factors if data[f].nunique() > 1]
    if not used:
        return []
    names = {f: f.replace("case.", "") for f in used}
    frame = data.rename(columns=names)
    cells = frame.groupby([names[f] for f in used]).ngroups
    if len(frame) <= cells:  # no residual degrees of freedom: more trials are needed
        return []
    terms = [f"C({names[f]})" for f in used]
    replicated = frame.groupby([names[f] for f in used]).size().min() > 1
    formula = "difference ~ " + (" * ".join(terms) if replicated and len(terms) > 1 else " + ".join(terms))
    table = anova_lm(ols(formula, data=frame).fit(), typ=2)
    def finite(value) -> float:
        return float(value) if np.isfinite(value) else float("nan")

    return [{"source": source.replace("C(", "").replace(")", ""), "F": finite(row["F"]), "df": float(row["df"]),
             "p": finite(row["PR(>F)"])} for source, row in table.iterrows()]


def _t_test(values: np.ndarray) -> tuple:
    from scipy import stats

    if len(values) < 2 or np.allclose(values, values[0]):
        return float("nan"), float("nan")
    result = stats.ttest_1samp(values, 0.0)
    return float(result.statistic), float(result.pvalue)


def crank_anovas(results: pd.DataFrame) -> CrankStatistics:
    """The ANOVAs, post-hoc tests and claims of a crank sweep (see the module docstring)."""
    statistics = CrankStatistics()
    for constrained in (False, True):
        metric, unit = METRIC[constrained]
        subset = results[results["case.constrained"] == constrained]
        if subset.empty or metric not in subset:
            continue
        superposition = _differences(subset, metric, "superposition", ["identity"])
        if not superposition.empty:
            statistics.anovas.append({"name": "RMSE(0) - RMSE(I) ~ nullspace x condition", "constrained": constrained,
                                      "nullspace": None,
                                      "table": _anova(superposition, ["case.nullspace", "case.condition"])})
            for dimension, group in superposition.groupby("case.nullspace"):
                t, p = _t_test(group["difference"].to_numpy())
                group_name = f"{dimension}-D, constraint {'on' if constrained else 'off'}"
                statistics.posthoc.append({"difference": "RMSE(0) - RMSE(I)", "group": group_name,
                                           "mean": float(group["difference"].mean()), "unit": unit, "t": t, "p": p})
        weighted = _differences(subset, metric, "identity", ["mass", "damping", "stiffness"])
        for dimension, group in (weighted.groupby("case.nullspace") if not weighted.empty else []):
            statistics.anovas.append({"name": "RMSE(I) - RMSE(W) ~ weighting x condition", "constrained": constrained,
                                      "nullspace": int(dimension),
                                      "table": _anova(group, ["weighting", "case.condition"])})
            for weighting, cell in group.groupby("weighting"):
                t, p = _t_test(cell["difference"].to_numpy())
                statistics.posthoc.append({"difference": f"RMSE(I) - RMSE({weighting})", "group": f"{dimension}-D, "
                                           f"constraint {'on' if constrained else 'off'}",
                                           "mean": float(cell["difference"].mean()), "unit": unit, "t": t, "p": p})
    statistics.claims, statistics.summary = _claims(results)
    return statistics


def _claims(results: pd.DataFrame) -> tuple:
    lines, summary = [], {}
    for constrained in (False, True):
        metric, unit = METRIC[constrained]
        subset = results[results["case.constrained"] == constrained]
        if subset.empty:
            continue
        means = subset.groupby(["case.nullspace", "case.composition"])[metric].mean()
        state = "constrained" if constrained else "unconstrained"
        for dimension in sorted(subset["case.nullspace"].unique()):
            if (dimension, "superposition") not in means or (dimension, "identity") not in means:
                continue
            zero, identity = means[(dimension, "superposition")], means[(dimension, "identity")]
            summary[f"{state}_{dimension}d_superposition"] = float(zero)
            summary[f"{state}_{dimension}d_identity"] = float(identity)
            lines.append(f"- {state}, {dimension}-D nullspace: superposition {zero:.2f} {unit} against projection "
                         f"(W = I) {identity:.2f} {unit} (ratio {zero / max(identity, 1e-12):.1f}).")
            spread = [abs(identity - means[(dimension, w)]) for w in ("mass", "damping", "stiffness")
                      if (dimension, w) in means]
            if spread:
                bound = 1.5 if unit == "mm" else 1.0
                summary[f"{state}_{dimension}d_weighting_spread"] = float(max(spread))
                lines.append(f"  weighting makes little difference (< {bound} {unit}, paper 002): largest "
                             f"|RMSE(I) - RMSE(W)| {max(spread):.3f} {unit}: "
                             f"{'holds' if max(spread) < bound else 'does not hold'}.")
        if {1, 4} <= set(subset["case.nullspace"].unique()):
            bound = 1.5 if unit == "mm" else 1.0
            gap_1 = summary[f"{state}_1d_superposition"] - summary[f"{state}_1d_identity"]
            gap_4 = summary[f"{state}_4d_superposition"] - summary[f"{state}_4d_identity"]
            lines.append(f"  with a 1-D nullspace superposition conflicts far more than projection (paper 002): "
                         f"RMSE(0) - RMSE(I) = {gap_1:.2f} {unit}: "
                         f"{'holds' if gap_1 > 3 * bound else 'does not hold'}.")
            lines.append(f"  with a 4-D nullspace superposition is comparable to projection (paper 002; taken as "
                         f"within {bound} {unit}, the paper's bound for the weightings): RMSE(0) - RMSE(I) = "
                         f"{gap_4:.2f} {unit}: {'holds' if abs(gap_4) < bound else 'does not hold'}"
                         + ("" if abs(gap_4) < bound else f" (the gap shrinks from {gap_1:.2f} to {gap_4:.2f} {unit}, "
                            "but a perfect-model simulation has none of the friction and model errors that cost the "
                            "paper's projection)") + ".")
    lines.append("- Paper 002 writes that 1-D superposition conflicts by 'more than 10 cm unconstrained and more "
                 "than 10 N constrained'; 10 cm is the crank's radius and 10 N is about 1 cm at the combined "
                 "stiffness, so 10 mm is likely meant: compare the 1-D superposition values above.")
    return lines, summary
