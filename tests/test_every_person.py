"""Scenarios of every person: K folds by trajectory, each person predicted by a predictor that did
not train on them, each placed in the world by one documented rule."""

import numpy as np
import pytest

from comoto import experiment
from comoto.errors import InputError
from comoto.scenarios import SCENARIO_DIR, Placement, Scenario, ScenarioError


@pytest.fixture(scope="module")
def source():
    return experiment.MotionSource.choose(None, n_train=20)


def test_folds_split_every_motion_once_and_train_on_the_others(source):
    folds = source.folds(4, seed=0)
    people = [n for numbers, _ in folds for n in numbers]
    assert sorted(people) == sorted(source.motions) and len(people) == len(set(people))
    for numbers, training in folds:
        held_out = {id(source.motions[n]) for n in numbers}
        assert len(training) == len(source.motions) - len(numbers)
        assert not held_out & {id(m) for m in training}
    assert [n for n, _ in source.folds(4, seed=0)] == [n for n, _ in folds]
    assert [n for n, _ in source.folds(4, seed=1)] != [n for n, _ in folds]
    with pytest.raises(InputError, match="folds: expected 2 to 25"):
        source.folds(1)


def test_the_fitted_placement_is_the_mean_listed_person():
    scenario = Scenario.load(SCENARIO_DIR / "reaching-near.toml")
    motions = [experiment.MotionSource.choose(None).motion(h.trajectory) for h in scenario.humans]
    placement = Placement.fitted(scenario.humans, motions)
    shoulders = np.array([m.frames[0, :3] + h.world_offset for h, m in zip(scenario.humans, motions)])
    np.testing.assert_allclose(placement.shoulder_xy, shoulders[:, :2].mean(axis=0))
    assert placement.lift == pytest.approx(np.mean([h.world_offset[2] for h in scenario.humans]))
    # Everyone's shoulder starts at that spot, at their own height plus the lift.
    for motion in motions:
        placed = motion.frames[0, :3] + placement.world_offset(motion)
        np.testing.assert_allclose(placed[:2], placement.shoulder_xy)
        assert placed[2] == pytest.approx(motion.frames[0, 2] + placement.lift)


def test_every_person_is_predicted_by_the_fold_that_did_not_train_on_them(source):
    run = experiment.Experiment(source, execution="kinematic", folds=3)
    scenario = run.everyone(Scenario.load(SCENARIO_DIR / "reaching-far.toml"))
    assert [h.trajectory for h in scenario.humans] == sorted(source.motions)
    for spec in scenario.humans:
        numbers, training = run.folds[spec.fold]
        assert spec.trajectory in numbers
        assert all(m is not source.motion(spec.trajectory) for m in training)
        np.testing.assert_allclose(spec.world_offset, scenario.placement.world_offset(source.motion(spec.trajectory)))
    assert {h.fold for h in scenario.humans} == {0, 1, 2}
    assert len({id(p["one-shot"]) for p in run.predictors.values()}) == 4
    trial = run.trial(scenario, scenario.humans[0], approaches=("nominal",))[0]
    assert trial["nominal"]["goal_reached"] == 1.0


def test_every_person_needs_folds_and_single_motions(source):
    run = experiment.Experiment(source, execution="kinematic")
    with pytest.raises(InputError, match="needs folds"):
        run.everyone(Scenario.load(SCENARIO_DIR / "reaching-far.toml"))
    run = experiment.Experiment(source, execution="kinematic", folds=2)
    with pytest.raises(InputError, match="two motions each"):
        run.everyone(Scenario.load(SCENARIO_DIR / "second-reach.toml"))


def test_a_scenario_file_of_every_person_names_its_placement(tmp_path):
    text = (SCENARIO_DIR / "stationary.toml").read_text()
    head = text[:text.index("[[humans]]")]
    path = tmp_path / "all.toml"
    path.write_text('humans = "all"\n' + head + "[placement]\nshoulder_xy = [0.3, 0.9]\nlift = 0.04\n")
    scenario = Scenario.load(path)
    assert scenario.humans == "all" and scenario.placement == Placement((0.3, 0.9), 0.04)
    path.write_text('humans = "all"\n' + head)
    with pytest.raises(ScenarioError, match="missing field 'placement'"):
        Scenario.load(path)
    path.write_text('humans = "everyone"\n' + head)
    with pytest.raises(ScenarioError, match="list of people or \"all\""):
        Scenario.load(path)
    path.write_text('humans = "all"\n' + head + "[placement]\nshoulder_xy = [0.3]\nlift = 0.04\n")
    with pytest.raises(ScenarioError, match="placement.shoulder_xy' must hold 2"):
        Scenario.load(path)
