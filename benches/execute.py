"""Execution and planning with the real limits: one executed trial (a CoMOTO plan of Reaching-far,
2 s at 1 kHz in MuJoCo with the person) against real time, and the CoMOTO plan of the same trial
with the URDF's limits against the paper's (+-2 pi, no velocity limit). Target: an executed trial
under 0.2 s. Recorded people from --data when given, else the synthetic generator.

Run: python benches/execute.py [--data ../shared/data/luo_berenson_reaching/trajectories]
"""

import argparse

import numpy as np
from _timing import median_time

from comoto import HumanPrediction, sim
from comoto.experiment import N_OBSERVED, Experiment, MotionSource
from comoto.human import Skeleton
from comoto.metrics import pad_human
from comoto.scenarios import paper_scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="folder of recorded motions (default: synthetic)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    experiment = Experiment(MotionSource.choose(args.data, seed=0))
    scenario = paper_scenarios()[1]
    spec = scenario.humans[0]
    skeleton = Skeleton(world_offset=tuple(spec.world_offset))
    motion = experiment.source.motion(spec.trajectory)
    truth = pad_human(scenario.to_base(skeleton.extend_means(motion.joints))[N_OBSERVED - 1:])
    predicted = experiment.predictor.set_params(skeleton=skeleton).predict(motion.frames[:N_OBSERVED])
    human = HumanPrediction(predicted.times, scenario.to_base(predicted.means), predicted.covariances)
    target = scenario.to_base(scenario.target_object)
    goals = np.array([experiment.robot.fk(q, "tool0")[:3, 3] for q in scenario.goals.values()])
    print(f"{scenario.name}, person {spec.trajectory} ({experiment.source.kind})")

    plans = {}
    for limits, case in (("urdf", scenario), ("paper", scenario.with_limits("paper"))):
        planner = experiment.planners(limits)["comoto"]
        nominal = planner.nominal(case.start, case.goal)
        seconds, result = median_time(lambda: planner.plan(case.start, case.goal, human, nominal=nominal, target_object=target,
                                                     candidate_goals=goals), args.repeats)
        plans[limits] = (seconds, result)
        print(f"CoMOTO plan, {limits:5s} limits: {seconds * 1e3:6.1f} ms ({result.status}, {result.iterations} iterations, "
              f"{result.qp_solves} QPs), peak speed {result.trajectory.peak_ratio(experiment.robot.velocity_limits).max():.2f} x the limit")
    print(f"  real limits / paper's: {plans['urdf'][0] / plans['paper'][0]:.1f}x the time")

    trajectory = plans["urdf"][1].trajectory
    seconds, run = median_time(lambda: sim.execute(experiment.robot, trajectory, person=truth, duration=2.0), args.repeats)
    print(f"executed trial, 2 s at 1 kHz with the person: {seconds:.3f} s (target < 0.2 s), {2.0 / seconds:.0f}x faster than real time; "
          f"tracking {run.tracking_error * 1e3:.2f} mrad, tool {run.tool_error.max() * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
