"""Summaries and the paper's statistics (ALGORITHMS.md 8.3): per scenario and metric, a one-way
repeated-measures ANOVA over the approaches (subjects: the people), Tukey's HSD where it is
significant, and the marks of an approach that beats every other."""

import warnings

import numpy as np
import pandas as pd
from statsmodels.stats.anova import AnovaRM
from statsmodels.stats.multicomp import pairwise_tukeyhsd

#: Metrics where more is better; the rest (nom, nom_sq, plan_time) are better lower.
HIGHER_IS_BETTER = {"dst", "vis", "leg", "leg_cc", "min_sep", "goal_reached", "replans"}
TESTED = ("dst", "vis", "leg", "leg_cc", "nom")


def summarize(trials):
    """``{scenario: {approach: {metric: {"mean", "sd", "values"}}}}``; SD with ddof = 0."""
    grouped = {}
    for trial in trials:
        for approach, values in trial["approaches"].items():
            for metric, value in values.items():
                if metric not in ("status", "steps"):
                    grouped.setdefault(trial["scenario"], {}).setdefault(approach, {}).setdefault(metric, []).append(value)
    return {s: {a: {m: {"mean": float(np.nanmean(v)) if not np.all(np.isnan(v)) else float("nan"),
                        "sd": float(np.nanstd(v)) if not np.all(np.isnan(v)) else float("nan"), "values": v}
                    for m, v in metrics.items()} for a, metrics in approaches.items()} for s, approaches in grouped.items()}


def test(trials, scenario, metric):
    """ANOVA and Tukey HSD for one scenario and metric: ``{"p": ..., "best": ..., "mark": ...}``, or
    ``{"p": None, "reason": ...}`` when there is nothing to test."""
    rows = [{"subject": t["human"], "approach": a, "value": v[metric]} for t in trials if t["scenario"] == scenario
            for a, v in t["approaches"].items() if metric in v and np.isfinite(v[metric])]
    frame = pd.DataFrame(rows)
    if frame.empty or frame["approach"].nunique() < 2 or frame["subject"].nunique() < 2:
        return {"p": None, "reason": "too few approaches or people"}
    if frame["value"].nunique() == 1:
        return {"p": None, "reason": "no variance"}
    counts = frame.groupby("subject")["approach"].nunique()
    frame = frame[frame["subject"].isin(counts[counts == counts.max()].index)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            p = float(AnovaRM(frame, "value", "subject", within=["approach"]).fit().anova_table["Pr > F"].iloc[0])
        except (ValueError, np.linalg.LinAlgError) as error:
            return {"p": None, "reason": f"ANOVA failed: {error}"}
    means = frame.groupby("approach")["value"].mean()
    best = str(means.idxmax() if metric in HIGHER_IS_BETTER else means.idxmin())
    result = {"p": p if np.isfinite(p) else None, "best": best, "mark": ""}
    if result["p"] is not None and p < 0.05:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tukey = pairwise_tukeyhsd(frame["value"], frame["approach"], alpha=0.05)
        table = pd.DataFrame(tukey.summary().data[1:], columns=tukey.summary().data[0])
        against = table[(table["group1"] == best) | (table["group2"] == best)]
        worst_p = float(against["p-adj"].max())
        result["tukey_p_against_best"] = worst_p
        result["mark"] = "**" if worst_p < 0.01 else "*" if worst_p < 0.05 else ""
    return result


def statistics(trials, scenarios, metrics=TESTED):
    return {s: {m: test(trials, s, m) for m in metrics} for s in scenarios}
