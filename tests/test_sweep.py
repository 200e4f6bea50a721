"""comoto sweep: the grid, the fronts and their dominance, and that a sweep's result does not depend
on where its trials ran or on an interruption."""

import copy
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from comoto import experiment, sweep
from comoto.errors import InputError
from comoto.scenarios import SCENARIO_DIR, Scenario

N_PEOPLE = 2


@pytest.fixture(scope="module")
def small():
    """A sweep-sized experiment: two synthetic people in Reaching-near, motions kept ideal."""
    scenario = Scenario.load(SCENARIO_DIR / "reaching-near.toml")
    scenario = dataclasses.replace(scenario, humans=scenario.humans[:N_PEOPLE])
    source = experiment.MotionSource.choose(None, n_train=30)
    return experiment.Experiment(source, execution="kinematic"), scenario


def test_factors_span_a_quarter_to_four_times_evenly_in_log():
    grid = sweep.factors(5)
    np.testing.assert_allclose(grid, [0.25, 0.5, 1.0, 2.0, 4.0])
    assert sweep.factors(1) == [1.0]
    with pytest.raises(InputError, match="at least 1"):
        sweep.factors(0)


def test_tasks_vary_every_swept_approach_and_run_the_nominal_once(small):
    _, scenario = small
    tasks = sweep.tasks([scenario], sweep.factors(3))
    assert len(tasks) == 3 * N_PEOPLE
    nominal = [(spec.trajectory, factor) for _, spec, factor, approaches in tasks if "nominal" in approaches]
    assert sorted(nominal) == sorted((h.trajectory, 1.0) for h in scenario.humans)
    assert all(set(experiment.SWEPT) <= set(approaches) for *_, approaches in tasks)


def point(sep, nom, goal=1.0, dst=50.0):
    return {"min_sep": sep, "nom": nom, "goal_reached": goal, "dst": dst}


def test_a_point_dominates_only_when_no_worse_on_separation_detour_and_arrival():
    front = [point(0.2, 1.0), point(0.1, 0.5)]
    others = [point(0.15, 2.0), point(0.1, 0.5), point(0.3, 0.1), point(0.19, 1.0, goal=0.5), point(0.25, 1.5)]
    # Better on both; equal is not dominated; better on neither; the same but arriving less often.
    assert sweep.dominated(front, others) == [others[0], others[3]]
    # A robot that never arrives is not safer for the same detour.
    assert sweep.dominated([point(0.5, 0.1, goal=0.0)], [point(0.1, 1.0)]) == []
    # Differences within the resolution (5 mm, 5 cm) are ties.
    assert sweep.dominated([point(0.2, 1.0)], [point(0.197, 1.04)]) == []
    assert sweep.dominated([point(0.2, 1.0)], [point(0.19, 1.04)]) == [point(0.19, 1.04)]
    # On Dst instead of the separation.
    assert sweep.dominated([point(0.1, 1.0, dst=60.0)], [point(0.2, 1.0, dst=50.0)], safety="dst") == [point(0.2, 1.0, dst=50.0)]


def test_fronts_average_over_people_with_sample_sds(small):
    document = {"trials": [{"scenario": "s", "human": h, "factor": 1.0,
                            "approaches": {"comoto": {"min_sep": sep, "nom": nom, "goal_reached": 1.0, "status": "Converged"},
                                           "nominal": {"min_sep": sep / 2, "nom": None, "goal_reached": 1.0}}}
                           for h, sep, nom in ((1, 0.1, 2.0), (2, 0.3, 3.0), (3, 0.2, 7.0))]}
    fronts = sweep.fronts(document)["s"]
    (comoto,) = fronts["comoto"]
    assert comoto["min_sep"] == pytest.approx(0.2) and comoto["nom"] == pytest.approx(4.0)
    assert comoto["min_sep_sd"] == pytest.approx(np.std([0.1, 0.3, 0.2], ddof=1))
    assert fronts["nominal"][0]["nom"] == 0.0


def test_a_sweep_on_a_two_worker_local_cluster_equals_the_serial_sweep(small, tmp_path):
    run, scenario = small
    serial = sweep.run(run, [scenario], tmp_path / "serial", n_points=2, progress=lambda _: None)
    assert len(serial["trials"]) == 2 * N_PEOPLE and not serial["failures"]
    parallel = sweep.run(run, [scenario], tmp_path / "dask", n_points=2, jobs=2, progress=lambda _: None)
    assert parallel == serial
    assert json.loads((tmp_path / "dask" / "sweep.json").read_text()) == json.loads((tmp_path / "serial" / "sweep.json").read_text())


def test_a_failed_trial_is_recorded_and_the_sweep_goes_on(small, tmp_path):
    run, scenario = small
    broken = copy.copy(run)
    broken.source = dataclasses.replace(run.source, motions={n: m for n, m in run.source.motions.items() if n != scenario.humans[0].trajectory})
    document = sweep.run(broken, [scenario], tmp_path, n_points=1, progress=lambda _: None)
    assert [f["human"] for f in document["failures"]] == [scenario.humans[0].trajectory]
    assert "KeyError" in document["failures"][0]["reason"]
    assert [t["human"] for t in document["trials"]] == [scenario.humans[1].trajectory]


def test_resume_refuses_a_sweep_of_other_settings(small, tmp_path):
    run, scenario = small
    sweep.run(run, [scenario], tmp_path, n_points=1, progress=lambda _: None)
    with pytest.raises(InputError, match="other settings.*factors"):
        sweep.run(run, [scenario], tmp_path, n_points=2, resume=True, progress=lambda _: None)


def test_resume_after_a_killed_sweep_gives_the_result_of_an_uninterrupted_one(small, tmp_path):
    """The command line, killed (SIGKILL) once its first trial is written, then run again with
    --resume: the same sweep.json as a sweep never interrupted."""
    _, scenario = small
    text = (SCENARIO_DIR / "reaching-near.toml").read_text()
    scenario_file = tmp_path / "two.toml"
    scenario_file.write_text(text[:text.index("[[humans]]")] + "".join("[[humans]]" + h for h in text.split("[[humans]]")[1:N_PEOPLE + 1]))
    command = [sys.executable, "-m", "comoto", "sweep", "--scenario", str(scenario_file), "--execute", "kinematic", "--points", "3"]
    out = tmp_path / "interrupted"
    process = subprocess.Popen(command + ["--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    written = out / "sweep.json"
    deadline = time.monotonic() + 300
    while process.poll() is None and not (written.exists() and json.loads(written.read_text())["trials"]):
        assert time.monotonic() < deadline, "the sweep wrote no trial"
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    kept = len(json.loads(written.read_text())["trials"])
    assert 0 < kept < 3 * N_PEOPLE, "the sweep was not interrupted"
    resumed = subprocess.run(command + ["--out", str(out), "--resume"], capture_output=True, text=True, check=True)
    assert f"resuming: {kept} of {3 * N_PEOPLE} trials" in resumed.stdout
    subprocess.run(command + ["--out", str(tmp_path / "whole")], capture_output=True, check=True)
    assert json.loads(written.read_text()) == json.loads((tmp_path / "whole" / "sweep.json").read_text())
