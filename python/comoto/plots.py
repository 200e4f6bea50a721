"""Pictures of the results: a radar plot per scenario like the paper's Figure 3, the
separation distance over time of every approach, the closed loop's solve times, and the
predictors' accuracy from any moment of a motion."""

import numpy as np

from .metrics import BY_NAME
from .report import APPROACH_NAMES

#: One colour per approach in every picture.
COLORS = {approach: f"C{k}" for k, approach in enumerate(APPROACH_NAMES)}


def _radar_axis(name):
    """``(metric, label, inverted)``: a metric where less is better is drawn inverted."""
    metric = BY_NAME[name]
    short = metric.label.split()[0]
    return name, (metric.label if metric.higher_is_better else f"{short} (1 - {short} / largest)"), not metric.higher_is_better


RADAR_METRICS = tuple(_radar_axis(name) for name in ("dst", "vis", "leg", "nom"))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def radar_values(summary):
    """What :func:`radar` draws: the axes ``[(metric, label, inverted)]`` kept, each approach's
    values on them (its mean over the largest, or for Nom, where less is better, one less that: 0
    for the approach that strays most, 1 for none at all; NaN where undefined), the labels of the
    axes left out because every approach scores the same there, and the undefined values, named."""
    approaches = [a for a in APPROACH_NAMES if a in summary]
    table = {metric: np.array([summary[a][metric]["mean"] for a in approaches], dtype=float) for metric, _, _ in RADAR_METRICS}

    def spread(values):
        finite = values[np.isfinite(values)]
        return np.ptp(finite) if finite.size else 0.0

    tied = [label for metric, label, _ in RADAR_METRICS if spread(table[metric]) <= 1e-9]
    axes = [(metric, label, inverted) for metric, label, inverted in RADAR_METRICS if label not in tied]
    largest = {metric: np.nanmax(table[metric]) for metric, _, _ in axes}
    values, undefined = {}, []
    for k, approach in enumerate(approaches):
        values[approach] = []
        for metric, label, inverted in axes:
            mean = table[metric][k]
            if not np.isfinite(mean):
                undefined.append(f"{APPROACH_NAMES[approach]}'s {label.split()[0]}")
            scaled = mean / largest[metric] if largest[metric] > 0 else 1.0
            values[approach].append(np.nan if not np.isfinite(mean) else float(1.0 - scaled if inverted else scaled))
    return axes, values, tied, undefined


def radar(path, scenario, summary):
    """Each approach's mean on every metric, scaled as :func:`radar_values` says; the caption
    states the scaling, the axes left out and the values not drawn."""
    plt = _pyplot()
    axes, values, tied, undefined = radar_values(summary)
    angles = np.linspace(0, 2 * np.pi, len(axes), endpoint=False)
    fig, ax = plt.subplots(figsize=(5, 5), subplot_kw={"polar": True})
    for approach, v in values.items():
        ax.plot(np.append(angles, angles[0]), v + v[:1], marker="o", markersize=3, color=COLORS[approach], label=APPROACH_NAMES[approach])
    ax.set_xticks(angles)
    ax.set_xticklabels([label for _, label, _ in axes])
    ax.set_ylim(0, 1.05)
    ax.set_title(scenario)
    ax.legend(loc="lower left", bbox_to_anchor=(0.9, 0.9), fontsize=8)
    notes = ["each axis: an approach's mean over the largest; Nom: 1 less that (0: strays most, 1: not at all)"]
    if tied:
        notes.append(f"left out, the same for every approach: {', '.join(tied)}")
    if undefined:
        notes.append(f"undefined, not drawn: {', '.join(undefined)}")
    fig.text(0.5, 0.0, "\n".join(notes), ha="center", va="top", fontsize=7)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def separation(path, scenario, separations, dst_threshold=0.20, floor=None, approaches=tuple(APPROACH_NAMES)):
    """Separation distance over time, mean over the people (shaded: min to max), per approach of
    ``approaches``; with the protective ``floor`` of the closed loop if given."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for approach in approaches:
        curves = [s[approach] for s in separations if approach in s]
        if not curves:
            continue
        n = min(len(c) for c in curves)
        stack = np.array([c[:n] for c in curves])
        t = np.arange(n) / 100.0
        ax.plot(t, stack.mean(axis=0), color=COLORS[approach], label=APPROACH_NAMES[approach])
        ax.fill_between(t, stack.min(axis=0), stack.max(axis=0), color=COLORS[approach], alpha=0.12)
    ax.axhline(dst_threshold, color="grey", linestyle="--", linewidth=1, label="Dst threshold")
    if floor is not None:
        ax.axhline(floor, color="red", linestyle=":", linewidth=1, label="protective floor")
    ax.set_xlabel("time after the observation (s)")
    ax.set_ylabel("separation distance (m)")
    ax.set_title(f"{scenario}: mean over the people, shaded from the least to the most", fontsize=9)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def solve_times(path, scenario, trials, period):
    """Every closed-loop step's solve time and whole step time (prediction and checks included)
    over the run, every person, against the loop's period."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for approach in (a for a in APPROACH_NAMES if a.startswith("comoto-closed-loop")):
        steps = [t["approaches"][approach]["steps"] for t in trials if approach in t["approaches"]]
        if not steps:
            continue
        times = np.concatenate([s["time"] for s in steps])
        solve = np.concatenate([s["solve_time"] for s in steps])
        ax.scatter(times, 1e3 * np.concatenate([s["step_time"] for s in steps]), s=4, color=COLORS[approach], alpha=0.5,
                   label=f"{APPROACH_NAMES[approach]}: step")
        ax.scatter(times[solve > 0], 1e3 * solve[solve > 0], s=6, marker="x", color=COLORS[approach], alpha=0.5, label=f"{APPROACH_NAMES[approach]}: solve")
    ax.axhline(1e3 * period, color="red", linestyle=":", linewidth=1, label="period")
    ax.set_yscale("log")
    ax.set_xlabel("time after the observation (s)")
    ax.set_ylabel("wall-clock time (ms)")
    ax.set_title(f"{scenario}: closed-loop steps (no solve where the loop held or kept its command)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def prediction_by_window_end(path, table, reaching, names):
    """Palm FDE and 95 % coverage of each predictor against the window's end (mean and SD over
    folds): ``table[predictor][end_s][metric] = {"mean": ..., "sd": ...}``; and the palm FDE on
    only the reaches that go on past the window (``reaching``, the same layout)."""
    plt = _pyplot()
    fig, (fde, coverage, moving) = plt.subplots(1, 3, figsize=(15, 3.8))
    for source, panels in ((table, ((fde, "palm_fde"), (coverage, "coverage_95"))), (reaching, ((moving, "palm_fde"),))):
        for predictor, by_end in source.items():
            ends = sorted(by_end)
            for ax, metric in panels:
                mean, sd = (np.array([by_end[e][metric][stat] for e in ends]) * 100 for stat in ("mean", "sd"))
                ax.errorbar(ends, mean, yerr=sd, marker="o", capsize=3, label=names[predictor])
    fde.set_title("every reach recorded that long", fontsize=9)
    moving.set_title("only the reaches still under way", fontsize=9)
    for ax in (fde, moving):
        ax.set_ylabel("palm FDE, 1.9 s ahead (cm)")
        ax.set_yscale("log")
    coverage.set_ylabel("true arm joints inside the 95 % ellipsoid (%)")
    coverage.axhspan(92, 97, color="green", alpha=0.1, label="92 to 97 %")
    coverage.set_ylim(top=101)
    for ax in (fde, coverage, moving):
        ax.set_xlabel("end of the observed window (s into the motion)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Prediction from any moment: held-out reaches, mean and SD over folds", fontsize=10)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def pareto(path, scenario, fronts, settings):
    """Each approach's front for one scenario (:func:`comoto.sweep.fronts`): mean minimum
    separation (left) and mean Dst (right) against mean deviation from the nominal, a point per
    factor of its ``settings`` (``{approach: what the factor scales}``), the factors written beside
    the ends; a hollow marker where the robot did not reach its goal in every trial."""
    plt = _pyplot()
    fig, panels = plt.subplots(1, 2, figsize=(11, 4.5), sharex=True)
    for ax, (metric, label) in zip(panels, (("min_sep", "minimum separation (m)"), ("dst", "Dst: time beyond 20 cm (%)"))):
        for approach, points in fronts.items():
            nom, value, goal = (np.array([p[m] for p in points]) for m in ("nom", metric, "goal_reached"))
            name = APPROACH_NAMES[approach] + (f" ({settings[approach]})" if approach in settings else "")
            color = COLORS[approach]
            ax.plot(nom, value, color=color, label=name)
            for arrived in (True, False):
                shown = (goal >= 1.0) == arrived
                ax.scatter(nom[shown], value[shown], marker="*" if len(points) == 1 else "o", s=90 if len(points) == 1 else 22, zorder=3,
                           color=color, facecolors=color if arrived else "white")
            if len(points) > 1:
                for p in (points[0], points[-1]):
                    ax.annotate(f"x{p['factor']:.3g}", (p["nom"], p[metric]), textcoords="offset points", xytext=(4, 3), fontsize=7, color=color)
        ax.set_xscale("symlog", linthresh=0.1)
        ax.set_xlabel("deviation from the nominal, Nom (m, summed over waypoints)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    panels[0].legend(fontsize=7)
    fig.suptitle(f"{scenario}: means over the people; up and to the left is better; hollow: the goal not always reached", fontsize=10)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
