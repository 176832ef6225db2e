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


def _anova(data: pd.DataFrame, factors: list, response: str = "difference") -> list:
    """A two-way ANOVA (type II) of ``response`` over the factors that have more than one
    level; with one observation per cell the interaction is left out. Each row has the source,
    F, df, p, its sum of squares and two effect sizes: eta squared, SS / SS_total (its share of
    all the variance), and partial eta squared, SS / (SS + SS_residual) (its share of what the
    other sources leave, close to 1 whenever trials barely differ)."""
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
    formula = f"{response} ~ " + (" * ".join(terms) if replicated and len(terms) > 1 else " + ".join(terms))
    table = anova_lm(ols(formula, data=frame).fit(), typ=2)
    residual, total = float(table.loc["Residual", "sum_sq"]), float(table["sum_sq"].sum())

    def finite(value) -> float:
        return float(value) if np.isfinite(value) else float("nan")

    return [{"source": source.replace("C(", "").replace(")", ""), "F": finite(row["F"]), "df": float(row["df"]),
             "p": finite(row["PR(>F)"]), "sum_sq": float(row["sum_sq"]), "eta_sq": finite(row["sum_sq"] / total),
             "eta_sq_partial": finite(row["sum_sq"] / (row["sum_sq"] + residual)) if source != "Residual"
             else float("nan")} for source, row in table.iterrows()]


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


# --- the model-error study ---------------------------------------------------------------------

#: The composition the model-error study compares every projection against.
SUPERPOSITION = "superposition"
#: The nullspace projections (paper 002's weightings W = I, M(q), B_q, K_q) the verdict judges.
PROJECTIONS = ("identity", "mass", "damping", "stiffness")
#: Significance level of the composition x error interaction in the study's verdict.
ALPHA = 0.05
#: Sensitivities within this fraction of superposition's are "comparable" in the verdict.
COMPARABLE = 0.1


@dataclass
class ModelErrorStatistics:
    """Per setting (a plant, its nullspace and constraint): the mean RMSE per error x
    composition, each composition's sensitivity, the ANOVA of composition x error, and the
    verdicts on paper 002's hypothesis."""

    settings: list = field(default_factory=list)  # dicts: setting, unit, means, sensitivity, anova, verdicts
    conclusion: list = field(default_factory=list)  # the sentences the report and README give
    summary: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return json.loads(json.dumps({"settings": self.settings, "conclusion": self.conclusion,
                                      "summary": self.summary}, default=float))


def model_error_statistics(results: pd.DataFrame, errors: list) -> ModelErrorStatistics:
    """The statistics of a model-error sweep: ``results`` has one row per run with ``setting``,
    ``unit``, ``composition``, ``error`` (the label of the one factor that is wrong, ``"none"``
    for the true model), ``rmse`` (on the true state) and optionally ``rmse_belief`` (the
    controller's own, NaN where it has none); ``errors`` lists the labels in the
    order to report them, ``"none"`` first.

    A composition's sensitivity is the mean over the wrong models of |RMSE(error) - RMSE(none)|
    (means over trials), in the setting's unit (also per kind of error: the label's first word,
    masses, lengths or tool). Paper 002's hypothesis, that projection is the
    more sensitive, holds in a setting for a projection when its sensitivity exceeds
    superposition's by more than COMPARABLE (a fraction of superposition's) and the ANOVA's
    composition x error interaction is significant (p < ALPHA); within COMPARABLE the two are
    comparable."""
    statistics = ModelErrorStatistics()
    for setting, subset in results.groupby("setting", sort=False):
        unit = str(subset["unit"].iloc[0])
        means = subset.pivot_table(index="error", columns="composition", values="rmse", aggfunc="mean")
        means = means.reindex([e for e in errors if e in means.index])
        wrong = [e for e in means.index if e != "none"]
        sensitivity = _sensitivity(means, wrong)
        by_kind = {kind: _sensitivity(means, [e for e in wrong if e.split(" ")[0] == kind])
                   for kind in dict.fromkeys(e.split(" ")[0] for e in wrong)}
        belief = subset.groupby(["composition", "error"])["rmse_belief"].mean() if "rmse_belief" in subset else []
        anova = _anova(subset, ["composition", "error"], response="rmse")
        interaction = next((row for row in anova if row["source"] == "composition:error"), None)
        verdicts = {}
        if SUPERPOSITION in sensitivity:
            for composition in [c for c in sensitivity if c in PROJECTIONS]:
                ratio = sensitivity[composition] / max(sensitivity[SUPERPOSITION], 1e-12)
                significant = interaction is not None and interaction["p"] < ALPHA
                verdicts[composition] = {"ratio": float(ratio), "interaction_significant": bool(significant),
                                         "more_sensitive": bool(ratio > 1.0 + COMPARABLE),
                                         "comparable": bool(abs(ratio - 1.0) <= COMPARABLE),
                                         "holds": bool(ratio > 1.0 + COMPARABLE and significant),
                                         "wrong_models": len(wrong),
                                         "still_better": int((means.loc[wrong, composition]
                                                              < means.loc[wrong, SUPERPOSITION]).sum())}
        statistics.settings.append({"setting": setting, "unit": unit,
                                    "means": {e: {c: float(v) for c, v in row.items()} for e, row in means.iterrows()},
                                    "sensitivity": sensitivity, "sensitivity_by_kind": by_kind, "anova": anova,
                                    "belief_max": float(np.max(belief)) if len(belief) else float("nan"),
                                    "verdicts": verdicts})
        for composition, value in sensitivity.items():
            statistics.summary[f"{setting}: sensitivity {composition} [{unit}]"] = value
    statistics.conclusion = _model_error_conclusion(statistics.settings)
    return statistics


def _sensitivity(means: pd.DataFrame, wrong: list) -> dict:
    """{composition: mean over the ``wrong`` models of |RMSE(error) - RMSE(none)|} ({} without them)."""
    if "none" not in means.index or not wrong:
        return {}
    return {c: float(np.mean(np.abs(means.loc[wrong, c] - means.loc["none", c]))) for c in means.columns}


def _model_error_conclusion(settings: list) -> list:
    """One sentence per projection on paper 002's hypothesis, with the settings' numbers."""
    projections = sorted({c for s in settings for c in s["verdicts"]})
    lines = []
    for composition in projections:
        judged = [s for s in settings if composition in s["verdicts"]]
        held = [s for s in judged if s["verdicts"][composition]["holds"]]
        comparable = [s for s in judged if s["verdicts"][composition]["comparable"]]
        numbers = "; ".join(f"{s['setting']}: {s['sensitivity'][composition]:.2f} against "
                            f"{s['sensitivity'][SUPERPOSITION]:.2f} {s['unit']}" for s in judged)
        less = [s for s in judged if s["verdicts"][composition]["ratio"] < 1.0 - COMPARABLE]
        verdict = "holds" if len(held) == len(judged) else "does not hold" if not held else "holds in part"
        better = sum(s["verdicts"][composition]["still_better"] for s in judged)
        cells = sum(s["verdicts"][composition]["wrong_models"] for s in judged)
        lines.append(f"Paper 002's hypothesis that projection ({composition}) is the more sensitive to model error "
                     f"{verdict}: it is the more sensitive (by more than {COMPARABLE:.0%}, with a significant "
                     f"composition x error interaction) in {len(held)} of {len(judged)} settings, comparable in "
                     f"{len(comparable)}, less sensitive in {len(less)} (mean "
                     f"|RMSE(error) - RMSE(none)|, {composition} against superposition: "
                     f"{numbers}). Yet it keeps the lower RMSE in {better} of the {cells} (setting, wrong model) "
                     "cells.")
    for s in settings:
        if len(s["sensitivity"]) == 1 and s["sensitivity_by_kind"]:
            (composition,) = s["sensitivity"]
            kinds = ", ".join(f"{kind} {values[composition]:.2f}" for kind, values in s["sensitivity_by_kind"].items())
            belief = "" if not np.isfinite(s["belief_max"]) else \
                f", while the controller's belief never exceeds {s['belief_max']:.2f} {s['unit']}"
            lines.append(f"{s['setting']}, {composition} alone: sensitivity to {kinds} {s['unit']}{belief}.")
    return lines
