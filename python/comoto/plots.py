"""Pictures of the results: a radar plot per scenario like the paper's Figure 3, the
separation distance over time of every approach, the closed loop's solve times, and the
predictors' accuracy from any moment of a motion."""

import numpy as np

from .report import APPROACH_NAMES

RADAR_METRICS = (("dst", "Dst %", False), ("vis", "Vis %", False), ("leg", "Leg", False), ("nom", "Nom (inverted)", True))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def radar(path, scenario, summary):
    """Each approach's mean on every metric, scaled to the best approach (Nom inverted: closest to
    the nominal is best)."""
    plt = _pyplot()
    approaches = [a for a in APPROACH_NAMES if a in summary]
    angles = np.linspace(0, 2 * np.pi, len(RADAR_METRICS), endpoint=False)
    fig, ax = plt.subplots(figsize=(5, 5), subplot_kw={"polar": True})
    for approach in approaches:
        values = []
        for metric, _, inverted in RADAR_METRICS:
            means = np.array([summary[a][metric]["mean"] for a in approaches], dtype=float)
            mean = summary[approach][metric]["mean"]
            finite = means[np.isfinite(means)]
            if not np.isfinite(mean) or finite.size == 0:
                values.append(0.0)
            elif inverted:
                values.append(float(finite.min() / mean) if mean > 0 else 1.0)
            else:
                values.append(float(mean / finite.max()) if finite.max() > 0 else 0.0)
        ax.plot(np.append(angles, angles[0]), values + values[:1], label=APPROACH_NAMES[approach])
    ax.set_xticks(angles)
    ax.set_xticklabels([label for _, label, _ in RADAR_METRICS])
    ax.set_ylim(0, 1.05)
    ax.set_title(scenario)
    ax.legend(loc="lower left", bbox_to_anchor=(0.9, 0.9), fontsize=8)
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
        ax.plot(t, stack.mean(axis=0), label=APPROACH_NAMES[approach])
        ax.fill_between(t, stack.min(axis=0), stack.max(axis=0), alpha=0.12)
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
    for approach, color in zip((a for a in APPROACH_NAMES if a.startswith("comoto-closed-loop")), ("C0", "C1", "C2")):
        steps = [t["approaches"][approach]["steps"] for t in trials if approach in t["approaches"]]
        if not steps:
            continue
        times = np.concatenate([s["time"] for s in steps])
        solve = np.concatenate([s["solve_time"] for s in steps])
        ax.scatter(times, 1e3 * np.concatenate([s["step_time"] for s in steps]), s=4, color=color, alpha=0.5,
                   label=f"{APPROACH_NAMES[approach]}: step")
        ax.scatter(times[solve > 0], 1e3 * solve[solve > 0], s=6, marker="x", color=color, alpha=0.5, label=f"{APPROACH_NAMES[approach]}: solve")
    ax.axhline(1e3 * period, color="red", linestyle=":", linewidth=1, label="period")
    ax.set_yscale("log")
    ax.set_xlabel("time after the observation (s)")
    ax.set_ylabel("wall-clock time (ms)")
    ax.set_title(f"{scenario}: closed-loop steps (no solve where the loop held or kept its command)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def prediction_by_window_end(path, table, names):
    """Palm FDE and 95 % coverage of each predictor against the window's end (mean and SD over
    folds): ``table[predictor][end_s][metric] = {"mean": ..., "sd": ...}``."""
    plt = _pyplot()
    fig, (fde, coverage) = plt.subplots(1, 2, figsize=(10, 3.8))
    for predictor, by_end in table.items():
        ends = sorted(by_end)
        for ax, metric in ((fde, "palm_fde"), (coverage, "coverage_95")):
            mean, sd = (np.array([by_end[e][metric][stat] for e in ends]) * 100 for stat in ("mean", "sd"))
            ax.errorbar(ends, mean, yerr=sd, marker="o", capsize=3, label=names[predictor])
    fde.set_ylabel("palm FDE, 1.9 s ahead (cm)")
    fde.set_yscale("log")
    coverage.set_ylabel("true arm joints inside the 95 % ellipsoid (%)")
    coverage.axhspan(92, 97, color="green", alpha=0.1, label="92 to 97 %")
    coverage.set_ylim(top=101)
    for ax in (fde, coverage):
        ax.set_xlabel("end of the observed window (s into the motion)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Prediction from any moment: held-out reaches, mean and SD over folds", fontsize=10)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
