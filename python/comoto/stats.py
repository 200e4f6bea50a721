"""Summaries and the statistics of the experiment (ALGORITHMS.md 8.3 and 13.6): per scenario and
metric, a one-way repeated-measures ANOVA over the approaches (subjects: the people), then paired
t-tests of the best approach against each other one, Holm-corrected, with their effect sizes; an
approach is marked where it beats every other after the correction."""

import warnings

import numpy as np
import pandas as pd
from scipy import stats as scipy_stats
from statsmodels.stats.anova import AnovaRM
from statsmodels.stats.multitest import multipletests

from .metrics import BY_NAME, METRICS

TESTED = tuple(m.name for m in METRICS if m.tested)


def summarize(trials):
    """``{scenario: {approach: {metric: {"mean", "sd", "values"}}}}``; sample SDs (ddof = 1, 0
    for a single person)."""
    grouped = {}
    for trial in trials:
        for approach, values in trial["approaches"].items():
            for metric, value in values.items():
                if metric not in ("status", "steps"):
                    grouped.setdefault(trial["scenario"], {}).setdefault(approach, {}).setdefault(metric, []).append(value)

    def stat(values):
        v = np.asarray(values, dtype=float)
        finite = v[~np.isnan(v)]
        if len(finite) == 0:
            return {"mean": float("nan"), "sd": float("nan"), "values": values}
        return {"mean": float(finite.mean()), "sd": float(finite.std(ddof=1)) if len(finite) > 1 else 0.0, "values": values}

    return {s: {a: {m: stat(v) for m, v in metrics.items()} for a, metrics in approaches.items()} for s, approaches in grouped.items()}


def test(trials, scenario, metric):
    """The ANOVA and the corrected paired comparisons for one scenario and metric: ``{"p", "best",
    "mark", "pairs": {other: {"t", "p", "p_holm", "d"}}}``, or ``{"p": None, "reason": ...}`` when
    there is nothing to test. ``d`` is the paired effect size (mean difference over the SD of the
    differences), signed so that positive favours the best approach."""
    rows = [{"subject": t["human"], "approach": a, "value": v[metric]} for t in trials if t["scenario"] == scenario
            for a, v in t["approaches"].items() if metric in v and v[metric] is not None and np.isfinite(v[metric])]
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
    table = frame.pivot(index="subject", columns="approach", values="value")
    sign = 1.0 if BY_NAME[metric].higher_is_better else -1.0
    best = str((table.mean() * sign).idxmax())
    others = [a for a in table.columns if a != best]
    pairs = {}
    for other in others:
        difference = sign * (table[best] - table[other]).to_numpy()
        spread = difference.std(ddof=1)
        with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # near-identical pairs: no test, p = 1 below
            t_value, p_value = scipy_stats.ttest_rel(table[best], table[other])
        p_value = 1.0 if not np.isfinite(p_value) else float(p_value)
        pairs[other] = {"t": float(t_value) if np.isfinite(t_value) else None, "p": p_value,
                        "d": float(difference.mean() / spread) if spread > 0 else None}
    adjusted = multipletests([pairs[o]["p"] for o in others], method="holm")[1]
    for other, p_holm in zip(others, adjusted):
        pairs[other]["p_holm"] = float(p_holm)
    result = {"p": p if np.isfinite(p) else None, "best": best, "mark": "", "pairs": pairs}
    if result["p"] is not None and p < 0.05:
        worst = max(pairs[o]["p_holm"] for o in others)
        beaten = all(sign * (table[best].mean() - table[o].mean()) > 0 for o in others)
        result["mark"] = "**" if beaten and worst < 0.01 else "*" if beaten and worst < 0.05 else ""
    return result


def statistics(trials, scenarios, metrics=TESTED):
    return {s: {m: test(trials, s, m) for m in metrics} for s in scenarios}
