"""The results table in the layout of the paper's Table I (mean +- SD over the people, the best in
bold, significance marks), for the terminal, Markdown and CSV."""

import csv
import math

from .metrics import BY_NAME, METRICS

APPROACH_NAMES = {"comoto": "CoMOTO", "nominal": "Nominal", "speed-adjusted": "Speed-Adj", "legible": "Legible", "dist-vis": "Dist+Vis",
                  "comoto-closed-loop": "CoMOTO-CL", "comoto-closed-loop-constpos": "CL-constpos", "comoto-closed-loop-now": "CL-now"}
COLUMNS = tuple((m.name, m.label) for m in METRICS if m.label)


def cell(stat, metric):
    """A table's text for one mean and SD ``stat`` of ``metric``, as :data:`~comoto.metrics.METRICS` says."""
    mean, sd = stat["mean"], stat["sd"]
    if mean is None or math.isnan(mean):
        return "n/a"
    info = BY_NAME[metric]
    if info.unit == "ms":
        return f"{mean * 1e3:.1f} ± {sd * 1e3:.1f}"
    if info.unit == "%":
        return f"{mean * 100:.0f} %"
    if info.unit == "total":
        return f"{sum(v for v in stat['values'] if v is not None and not math.isnan(v)):.{info.digits}f} in all"
    return f"{mean:.{info.digits}f} ± {sd:.{info.digits}f}"


def _best(summary, scenario, metric):
    """The approaches with the best mean (all of them when tied)."""
    means = {a: m[metric]["mean"] for a, m in summary[scenario].items() if metric in m and not math.isnan(m[metric]["mean"])}
    if not means or not BY_NAME[metric].ranked:
        return set()
    best = (max if BY_NAME[metric].higher_is_better else min)(means.values())
    tied = {a for a, v in means.items() if abs(v - best) <= 1e-9 * max(1.0, abs(best))}
    return set() if len(tied) == len(means) else tied


def rows(summary, stats):
    """Table rows: ``(scenario, approach, [(text, is_best)])``."""
    out = []
    for scenario, approaches in summary.items():
        for approach in APPROACH_NAMES:
            if approach not in approaches:
                continue
            cells = []
            best = {metric: _best(summary, scenario, metric) for metric, _ in COLUMNS}
            for metric, _ in COLUMNS:
                if metric not in approaches[approach]:
                    cells.append(("", False))
                    continue
                text = cell(approaches[approach][metric], metric)
                test = stats.get(scenario, {}).get(metric, {})
                if test.get("best") == approach and test.get("mark"):
                    text += f" ({test['mark']})"
                cells.append((text, approach in best[metric]))
            out.append((scenario, APPROACH_NAMES[approach], cells))
    return out


def terminal(summary, stats, bold=True):
    table = rows(summary, stats)
    header = ["scenario", "approach"] + [name for _, name in COLUMNS]
    widths = [max([len(h)] + [len(r[i]) if i < 2 else len(r[2][i - 2][0]) for r in table]) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths))]
    last = None
    for scenario, approach, cells in table:
        parts = [(scenario if scenario != last else "").ljust(widths[0]), approach.ljust(widths[1])]
        for (text, best), w in zip(cells, widths[2:]):
            padded = text.ljust(w)
            parts.append(f"\033[1m{padded}\033[0m" if best and bold else padded)
        lines.append("  ".join(parts))
        last = scenario
    return "\n".join(lines)


def markdown(summary, stats):
    lines = ["| scenario | approach | " + " | ".join(name for _, name in COLUMNS) + " |", "|---" * (2 + len(COLUMNS)) + "|"]
    for scenario, approach, cells in rows(summary, stats):
        lines.append(f"| {scenario} | {approach} | " + " | ".join(f"**{t}**" if best else t for t, best in cells) + " |")
    return "\n".join(lines) + "\n\n(*) / (**): better than every other approach, paired t-tests by person with Holm's correction p < 0.05 / 0.01, after a significant repeated-measures ANOVA. ± is the sample SD over the people.\n"


def write_csv(path, summary):
    with open(path, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(["scenario", "approach", "metric", "mean", "sd", "values"])
        for scenario, approaches in summary.items():
            for approach, metrics in approaches.items():
                for metric, stat in metrics.items():
                    writer.writerow([scenario, approach, metric, stat["mean"], stat["sd"], " ".join(f"{v:.6g}" for v in stat["values"])])
