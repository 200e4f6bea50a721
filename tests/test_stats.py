"""The experiment's statistics against plain formulas: sample SDs, paired t-tests and Holm's
correction."""

import numpy as np
import pytest
from scipy.stats import t as student

from comoto import stats


def trials(values):
    """Trials of one scenario from ``{approach: [value per person]}``."""
    people = len(next(iter(values.values())))
    return [{"scenario": "s", "human": k, "approaches": {a: {"dst": v[k]} for a, v in values.items()}} for k in range(people)]


def paired(a, b):
    d = np.asarray(a) - np.asarray(b)
    t = d.mean() / (d.std(ddof=1) / np.sqrt(len(d)))
    return t, 2 * student.sf(abs(t), len(d) - 1), d.mean() / d.std(ddof=1)


def holm(p):
    order = np.argsort(p)
    adjusted, running = np.empty(len(p)), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        adjusted[i] = running
    return adjusted


def test_sample_sds_and_paired_holm_corrected_comparisons():
    rng = np.random.default_rng(4)
    base = rng.uniform(40, 60, 6)
    values = {"comoto": base + 10 + rng.normal(0, 1, 6), "nominal": base + rng.normal(0, 1, 6), "legible": base + 9 + rng.normal(0, 3, 6)}
    summary = stats.summarize(trials(values))["s"]
    assert summary["comoto"]["dst"]["sd"] == pytest.approx(np.std(values["comoto"], ddof=1))
    result = stats.test(trials(values), "s", "dst")
    assert result["best"] == "comoto"
    reference = {other: paired(values["comoto"], values[other]) for other in ("nominal", "legible")}
    adjusted = holm(np.array([reference[o][1] for o in ("nominal", "legible")]))
    for other, p_holm in zip(("nominal", "legible"), adjusted):
        t, p, d = reference[other]
        pair = result["pairs"][other]
        assert pair["t"] == pytest.approx(t) and pair["p"] == pytest.approx(p) and pair["d"] == pytest.approx(d)
        assert pair["p_holm"] == pytest.approx(p_holm)
    # Marked only where every corrected comparison holds.
    expected = "**" if adjusted.max() < 0.01 else "*" if adjusted.max() < 0.05 else ""
    assert result["mark"] == expected


def test_a_lead_that_the_correction_removes_is_not_marked():
    rng = np.random.default_rng(1)
    base = rng.uniform(40, 60, 5)
    # Far ahead of one approach, barely ahead of the other: the ANOVA is significant, the pair is not.
    values = {"comoto": base + 10.2 + rng.normal(0, 1, 5), "nominal": base + rng.normal(0, 1, 5), "legible": base + 10 + rng.normal(0, 1, 5)}
    result = stats.test(trials(values), "s", "dst")
    assert result["p"] < 0.05 and result["pairs"]["legible"]["p_holm"] > 0.05 and result["mark"] == ""


def test_the_radar_leaves_out_axes_that_tell_nothing_and_does_not_draw_undefined_values():
    from comoto.plots import radar_values

    def stat(mean):
        return {"mean": mean}

    summary = {
        "comoto": {"dst": stat(80.0), "vis": stat(100.0), "leg": stat(50.0), "nom": stat(2.0)},
        "nominal": {"dst": stat(40.0), "vis": stat(100.0), "leg": stat(25.0), "nom": stat(float("nan"))},
        "legible": {"dst": stat(20.0), "vis": stat(100.0), "leg": stat(50.0), "nom": stat(1.0)},
    }
    axes, values, tied, undefined = radar_values(summary)
    assert [label for _, label, _ in axes] == ["Dst %", "Leg", "Nom (1 - Nom / largest)"] and tied == ["Vis %"]
    np.testing.assert_allclose(values["comoto"], [1.0, 1.0, 0.0])  # Nom: it strays most
    np.testing.assert_allclose(values["legible"], [0.25, 1.0, 0.5])
    assert values["nominal"][:2] == [0.5, 0.5] and np.isnan(values["nominal"][2])
    assert undefined == ["Nominal's Nom"]
