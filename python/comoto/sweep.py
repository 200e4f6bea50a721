"""Pareto fronts (``comoto sweep``): each approach's main setting
(:meth:`~comoto.experiment.Experiment.swept_settings`) over a grid of factors, on every person of
every scenario; per scenario, each approach's front of mean minimum separation (and Dst) against
mean deviation from the nominal, and which fronts dominate which. This is the fair form of "which
approach keeps people safer for the same detour": one setting per approach cannot tell a better
method from a different trade-off."""

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import _parallel, report
from .errors import InputError
from .experiment import SWEPT, Experiment, dumps
from .metrics import BY_NAME
from .report import APPROACH_NAMES

#: Figures a sweep keeps of every trial: the fronts' axes, and what qualifies them.
RECORDED = ("min_sep", "nom", "dst", "vis", "leg", "goal_reached", "time_to_goal", "status")
#: The fronts' table: its figures, in order.
TABLE = ("min_sep", "nom", "dst", "goal_reached")
#: Factors span this range, evenly in log (4 times less to 4 times more than each approach's own).
FACTOR_RANGE = (0.25, 4.0)


def factors(n):
    """``n`` factors from :data:`FACTOR_RANGE`, evenly in log; 1 among them when ``n`` is odd."""
    if n < 1:
        raise InputError(f"points: expected at least 1, got {n}")
    return [1.0] if n == 1 else [float(f) for f in np.geomspace(*FACTOR_RANGE, n)]


def tasks(scenarios, grid):
    """Every trial of a sweep: ``(scenario, person, factor, approaches)``, the swept approaches at
    each factor; the Nominal, which has no setting, rides with the middle factor."""
    out = []
    for scenario in scenarios:
        swept = tuple(a for a in scenario.approaches if a in SWEPT)
        for spec in scenario.humans:
            for i, factor in enumerate(grid):
                extra = ("nominal",) if i == len(grid) // 2 and "nominal" in scenario.approaches else ()
                out.append((scenario, spec, factor, swept + extra))
    return out


def _key(scenario_name, human, factor):
    return scenario_name, int(human), round(float(factor), 12)


def _write(path, document):
    """Write ``document`` whole or not at all: a sweep killed while writing keeps its last file."""
    partial = path.with_suffix(".partial")
    partial.write_text(dumps(document))
    os.replace(partial, path)


def run(experiment, scenarios, out_dir, n_points=5, jobs=1, scheduler=None, resume=False, progress=tqdm.write):
    """Run the sweep, writing ``sweep.json`` in ``out_dir`` as each trial finishes, and return it.
    With ``resume``, the trials already in ``sweep.json`` (of a sweep with the same settings) are
    kept and only the missing ones, and those that failed, are run. The result is the same whether
    the trials ran here or on Dask workers, and whether or not the sweep was interrupted."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "sweep.json"
    grid = factors(n_points)
    config = json.loads(dumps({**experiment.config(), "factors": grid, "swept": experiment.swept_settings(),
                               "people": {s.name: [h.trajectory for h in s.humans] for s in scenarios},
                               "execution": {s.name: experiment.execution_of(s) for s in scenarios}}))
    done = {}
    if resume and path.exists():
        previous = json.loads(path.read_text())
        if previous.get("config") != config:
            changed = sorted(k for k in set(config) | set(previous.get("config", {})) if config.get(k) != previous.get("config", {}).get(k))
            raise InputError(f"--resume: the sweep in '{out_dir}' was run with other settings ({', '.join(changed)}); "
                             "run it again without --resume, in another folder or with --force")
        done = {_key(t["scenario"], t["human"], t["factor"]): t for t in previous["trials"]}
    everything = tasks(scenarios, grid)
    todo = [t for t in everything if _key(t[0].name, t[1].trajectory, t[2]) not in done]
    failures = {}
    document = {"config": config, "trials": [], "failures": []}

    order = {_key(s.name, h.trajectory, f): i for i, (s, h, f, _) in enumerate(everything)}

    def save():
        for name, records in (("trials", done), ("failures", failures)):
            document[name] = sorted(records.values(), key=lambda t: order[_key(t["scenario"], t["human"], t["factor"])])
        _write(path, document)

    if done:
        progress(f"resuming: {len(done)} of {len(everything)} trials already in {path}")
    started = time.perf_counter()
    bar = tqdm(total=len(everything), initial=len(done), unit="trial", file=sys.stderr, disable=None, leave=False)
    for (scenario, spec, factor, _), outcome in _parallel.run_tasks(Experiment.trial, experiment, todo, jobs, scheduler):
        key = _key(scenario.name, spec.trajectory, factor)
        label = f"{scenario.name}, person {spec.trajectory}, factor {factor:.3g}"
        try:
            trial = outcome()[0]
        except Exception as error:  # a failed trial is recorded and the sweep goes on
            failures[key] = {"scenario": scenario.name, "human": spec.trajectory, "factor": factor, "reason": f"{type(error).__name__}: {error}"}
            progress(f"{label}: FAILED ({error})")
        else:
            # As JSON holds it (undefined figures None), like the trials a resumed sweep reads.
            done[key] = json.loads(dumps({"scenario": scenario.name, "human": spec.trajectory, "world_offset": list(spec.world_offset), "factor": factor,
                                          "approaches": {a: {m: v for m, v in values.items() if m in RECORDED} for a, values in trial.items()}}))
        bar.update()
        save()
    bar.close()
    save()
    progress(f"{len(todo)} trial(s) run in {time.perf_counter() - started:.0f} s")
    return document


def fronts(document):
    """Each scenario's fronts: ``{scenario: {approach: [point]}}``, a point per factor holding its
    ``factor``, and the mean and sample SD over the people of each recorded figure (the Nominal's
    deviation from itself is 0)."""
    grouped = {}
    for trial in document["trials"]:
        for approach, values in trial["approaches"].items():
            point = grouped.setdefault(trial["scenario"], {}).setdefault(approach, {}).setdefault(trial["factor"], {})
            for metric, value in values.items():
                if metric != "status":
                    value = 0.0 if (metric == "nom" and approach == "nominal") else value
                    point.setdefault(metric, []).append(np.nan if value is None else value)
    out = {}
    for scenario, approaches in grouped.items():
        out[scenario] = {}
        for approach in [a for a in APPROACH_NAMES if a in approaches]:
            points = []
            for factor, values in sorted(approaches[approach].items()):
                point = {"factor": factor, "n": len(values["min_sep"])}
                for metric, v in values.items():
                    v = np.asarray(v, dtype=float)
                    point[metric] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
                    point[f"{metric}_sd"] = float(np.nanstd(v, ddof=1)) if np.isfinite(v).sum() > 1 else 0.0
                points.append(point)
            out[scenario][approach] = points
    return out


#: Differences of means below these count as ties when one point is compared with another: 5 mm
#: of separation, 5 cm of summed deviation, one point of Dst; arrival rates compare exactly.
RESOLUTION = {"min_sep": 0.005, "dst": 1.0, "nom": 0.05, "goal_reached": 0.0}
#: What a front keeps the person by: the minimum separation, or the share of time beyond 20 cm.
SAFETY = ("min_sep", "dst")


def dominated(front, other, safety="min_sep"):
    """The points of ``other`` that some point of ``front`` dominates: at least as safe
    (``safety``, higher is better), at most as far from the nominal (nom) and at the goal at least
    as often (goal_reached: a robot that never arrives is not safer for the same detour), better
    on one, beyond :data:`RESOLUTION`."""
    def dominates(p, q):
        gains = [p[safety] - q[safety], q["nom"] - p["nom"], p["goal_reached"] - q["goal_reached"]]
        tolerances = [RESOLUTION[safety], RESOLUTION["nom"], RESOLUTION["goal_reached"]]
        return all(g >= -t for g, t in zip(gains, tolerances)) and any(g > t for g, t in zip(gains, tolerances))

    return [q for q in other if any(dominates(p, q) for p in front)]


def dominance(fronts_of_scenario, safety="min_sep"):
    """``[(approach, other, dominated points of other, points of other)]`` for every ordered pair
    of approaches where the first dominates at least one point of the second."""
    return [(a, b, len(dominated(pa, pb, safety)), len(pb)) for a, pa in fronts_of_scenario.items() for b, pb in fronts_of_scenario.items()
            if a != b and dominated(pa, pb, safety)]


def markdown(document):
    """The fronts as Markdown tables, one per scenario, and the dominance between them on each
    figure of :data:`SAFETY`."""
    lines = []
    for scenario, approaches in fronts(document).items():
        lines += [f"## {scenario}", "", "| approach | factor | " + " | ".join(BY_NAME[m].label for m in TABLE) + " |", "|---" * (2 + len(TABLE)) + "|"]
        for approach, points in approaches.items():
            for p in points:
                factor = "-" if approach not in SWEPT else f"{p['factor']:.3g}"
                cells = [report.cell({"mean": p[m], "sd": p[f"{m}_sd"]}, m) for m in TABLE]
                lines.append(f"| {APPROACH_NAMES[approach]} | {factor} | " + " | ".join(cells) + " |")
        for safety, label in zip(SAFETY, ("minimum separation", "Dst")):
            lines += ["", f"On {label}, Nom and arrival:"] + [
                f"- {APPROACH_NAMES[a]} dominates {k} of {n} {APPROACH_NAMES[b]} point(s)" + (" (its whole front)" if k == n else "")
                for a, b, k, n in dominance(approaches, safety)]
        lines.append("")
    return "\n".join(lines)
