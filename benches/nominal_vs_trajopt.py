"""The nominal planner around a box, comoto against TrajOpt of the Tesseract stack, side by side:
the same robot (the reference iiwa URDF; both planners see the convex hulls of its collision
meshes), start, goal, joint limits (+-2 pi, as the paper's runs), T = 20 and 40 waypoints, a
squared joint-velocity cost, the goal as an equality, and a 2.5 cm clearance constraint to a
10 cm box placed on the joint-space straight line's end-effector path.

Reports the median solve times (TrajOpt's whole planning call, and its optimizer alone: the
planning call less the same call with zero SQP iterations) and the minimum clearance of each
result, measured at and between waypoints (ten configurations per segment) with comoto's distance,
and the objective both minimize (the sum of squared joint steps) at each result.
Target: comoto at least 10x faster than TrajOpt's optimizer, with at least the same clearance.

Twice: as the paper's runs (no velocity limits, 1.9 s), then with the description's velocity limits
over 2.5 s (the motion needs at least 1.8 s at a6's top speed). comoto keeps them as constraints on
the spline through its waypoints. Tesseract's TrajOpt profiles (classic and ifopt) have no joint
velocity constraint, only a velocity smoothing cost: the stack applies the limits afterwards, by
time parameterization. So its problem, which has no time in it, is solved once per size, its path
timed like comoto's waypoints in each setup, as the same spline, and its peak speed against the
limits reported beside comoto's.

TrajOpt ships in the PyPI package tesseract-robotics-nanobind, whose wheel needs a newer C++
runtime than Debian 12's; run this with an interpreter that loads it, with comoto installed:
    TESSERACT=path/to/tesseract-python   # gives such an interpreter
    $TESSERACT -m pip install -e . && $TESSERACT benches/nominal_vs_trajopt.py --reference ../shared/reference
"""

import argparse
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import comoto

Q_START = np.array([-0.72404, -0.34790, 2.83039, -2.54033, 1.33296, 2.75962, 0.85058])
Q_FAR = np.array([-0.39022, 1.75010, 0.84033, -0.22925, 2.85069, -1.41703, -0.35669])
JOINTS = [f"joint_a{i}" for i in range(1, 8)]
D_SAFE = 0.025
BOX_SIZE = 0.1


def wide_limits_urdf(reference, folder):
    """A copy of the reference iiwa URDF with +-2 pi position limits (the paper's start breaks the
    description's limits on a4 and a6) and no visual elements (the reference keeps only the
    collision meshes), its package:// mesh paths made absolute."""
    text = (reference / "tesseract/support/urdf/lbr_iiwa_14_r820.urdf").read_text()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = text.replace("package://tesseract/", f"file://{(reference / 'tesseract').resolve()}/")
    text = re.sub(r'lower="[-0-9.]+" upper="[-0-9.]+"', f'lower="{-2 * np.pi:.6f}" upper="{2 * np.pi:.6f}"', text)
    path = folder / "lbr_iiwa_14_r820.urdf"
    path.write_text(text)
    return path


class TrajOpt:
    """TrajOpt (tesseract_motion_planners_trajopt) set up like comoto's nominal planner."""

    def __init__(self, urdf, srdf, box_centre):
        from tesseract_robotics.planning import Robot
        from tesseract_robotics.planning.geometry import box, create_obstacle
        from tesseract_robotics.tesseract_common import Isometry3d, Translation3d

        self.robot = Robot.from_files(urdf, srdf)
        pose = Isometry3d.Identity() * Translation3d(*box_centre)
        assert create_obstacle(self.robot, "box", box(BOX_SIZE, BOX_SIZE, BOX_SIZE), pose)

    def profiles(self, max_iter):
        from tesseract_robotics.tesseract_collision import CollisionEvaluatorType
        from tesseract_robotics.tesseract_command_language import ProfileDictionary
        from tesseract_robotics.tesseract_motion_planners_trajopt import (
            ProfileDictionary_addTrajOptCompositeProfile, ProfileDictionary_addTrajOptPlanProfile,
            ProfileDictionary_addTrajOptSolverProfile, TrajOptDefaultCompositeProfile, TrajOptDefaultPlanProfile,
            TrajOptOSQPSolverProfile)

        composite = TrajOptDefaultCompositeProfile()
        composite.smooth_velocities, composite.velocity_coeff = True, np.ones(7)
        composite.smooth_accelerations = composite.smooth_jerks = composite.avoid_singularity = False
        # As Tesseract's examples, a hard constraint and a soft cost, both checked continuously
        # between waypoints; both at comoto's margin, so that the two aim at the same clearance.
        for config, margin, coeff in ((composite.collision_constraint_config, D_SAFE, 10.0), (composite.collision_cost_config, D_SAFE, 50.0)):
            config.enabled = True
            config.contact_manager_config.default_margin = margin
            config.collision_margin_buffer = 0.01
            config.collision_check_config.type = CollisionEvaluatorType.LVS_CONTINUOUS
            config.collision_check_config.longest_valid_segment_length = 0.05
            config.collision_coeff_data.setDefaultCollisionCoeff(coeff)
        plan = TrajOptDefaultPlanProfile()
        plan.joint_constraint_config.enabled = True
        plan.joint_cost_config.enabled = False
        solver = TrajOptOSQPSolverProfile()
        solver.opt_params.max_iter = max_iter
        profiles = ProfileDictionary()
        ProfileDictionary_addTrajOptCompositeProfile(profiles, "TrajOptMotionPlannerTask", "DEFAULT", composite)
        ProfileDictionary_addTrajOptPlanProfile(profiles, "TrajOptMotionPlannerTask", "DEFAULT", plan)
        ProfileDictionary_addTrajOptSolverProfile(profiles, "TrajOptMotionPlannerTask", "DEFAULT", solver)
        return profiles

    def request(self, n, max_iter):
        from tesseract_robotics.tesseract_command_language import (
            CompositeInstruction, MoveInstruction, MoveInstructionPoly_wrap_MoveInstruction, MoveInstructionType_FREESPACE,
            StateWaypoint, StateWaypointPoly_wrap_StateWaypoint)
        from tesseract_robotics.tesseract_common import ManipulatorInfo
        from tesseract_robotics.tesseract_motion_planners import PlannerRequest
        from tesseract_robotics.tesseract_motion_planners_simple import generateInterpolatedProgram

        info = ManipulatorInfo()
        info.manipulator, info.tcp_frame, info.working_frame = "manipulator", "tool0", "base_link"
        program = CompositeInstruction("DEFAULT")
        program.setManipulatorInfo(info)
        for q in (Q_START, Q_FAR):
            waypoint = StateWaypointPoly_wrap_StateWaypoint(StateWaypoint(JOINTS, q))
            program.appendMoveInstruction(MoveInstructionPoly_wrap_MoveInstruction(MoveInstruction(waypoint, MoveInstructionType_FREESPACE, "DEFAULT")))
        # The joint-space straight line as seed: its intermediate states are free, the goal fixed.
        seed = generateInterpolatedProgram(program, self.robot.env, 3.14, 1.0, 3.14, n - 1)
        request = PlannerRequest()
        request.instructions, request.env, request.profiles = seed, self.robot.env, self.profiles(max_iter)
        return request

    def plan(self, n, max_iter=100):
        from tesseract_robotics.tesseract_command_language import InstructionPoly_as_MoveInstructionPoly, WaypointPoly_as_StateWaypointPoly
        from tesseract_robotics.tesseract_motion_planners_trajopt import TrajOptMotionPlanner

        request = self.request(n, max_iter)
        planner = TrajOptMotionPlanner("TrajOptMotionPlannerTask")
        t0 = time.perf_counter()
        response = planner.solve(request)
        elapsed = time.perf_counter() - t0
        rows = [WaypointPoly_as_StateWaypointPoly(InstructionPoly_as_MoveInstructionPoly(i).getWaypoint()).getPosition().flatten()
                for i in response.results.getInstructions()]
        return elapsed, np.array(rows), response.successful


def clearance(robot, trajectory, obstacle, between=10):
    links = [name for name in robot.link_names if name not in ("tool0", "base")]
    return min(robot.signed_distance((1 - s) * a + s * b, link, obstacle).distance
               for a, b in zip(trajectory[:-1], trajectory[1:]) for s in np.linspace(0, 1, between, endpoint=False) for link in links)


def joint_motion(trajectory):
    """The objective both planners minimize: the sum of squared joint steps (rad^2)."""
    return float(np.sum(np.diff(np.asarray(trajectory), axis=0) ** 2))


def median_time(f, runs):
    times, out = [], None
    for _ in range(runs):
        elapsed, out = f()
        times.append(elapsed)
    return statistics.median(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "reference",
                        help="folder holding tesseract/support (the reference robot descriptions)")
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    args.reference = args.reference.resolve()
    with tempfile.TemporaryDirectory() as folder:
        urdf = wide_limits_urdf(args.reference, Path(folder))
        robot = comoto.Robot.from_urdf(urdf, tip_link="tool0")
        planner20 = comoto.Planner(robot, joint_limits=(np.full(7, -2 * np.pi), np.full(7, 2 * np.pi)), velocity_limits=None)
        straight = planner20.nominal(Q_START, Q_FAR).trajectory.positions
        centre = robot.fk(straight[10], "tool0")[:3, 3]
        obstacle = comoto.Box([BOX_SIZE] * 3, centre)
        trajopt = TrajOpt(urdf, args.reference / "tesseract/support/urdf/lbr_iiwa_14_r820.srdf", centre)
        print(f"box of {BOX_SIZE} m at {np.round(centre, 3)}; straight-line clearance {clearance(robot, straight, obstacle):.3f} m")
        wide = (np.full(7, -2 * np.pi), np.full(7, 2 * np.pi))
        # TrajOpt's problem has no time in it: the same in both setups, so solved once per size.
        trajopt_runs = {}
        for n in (20, 40):
            t_whole, (trajectory, ok) = median_time(lambda: (lambda r: (r[0], (r[1], r[2])))(trajopt.plan(n)), args.runs)
            t_setup, _ = median_time(lambda: (lambda r: (r[0], None))(trajopt.plan(n, max_iter=0)), args.runs)
            trajopt_runs[n] = t_whole, max(t_whole - t_setup, 1e-9), trajectory, ok
        for title, duration, velocity in (("the paper's setup: no velocity limits", 1.9, None), ("the description's velocity limits", 2.5, "urdf")):
            print(f"\n{title}, {duration} s")
            print(f"{'':18s}{'median':>11s}{'clearance':>12s}{'objective':>11s}{'peak v/limit':>14s}  status")
            for n in (20, 40):
                planner = comoto.Planner(robot, timesteps=n, dt=duration / (n - 1), joint_limits=wide, velocity_limits=velocity, d_safe=D_SAFE)

                def run_comoto():
                    result = planner.nominal(Q_START, Q_FAR, obstacles=[obstacle])
                    return result.solve_time, result

                t_comoto, result = median_time(run_comoto, args.runs)
                t_whole, t_optimizer, trajectory, ok = trajopt_runs[n]
                c_comoto, c_trajopt = clearance(robot, result.trajectory.positions, obstacle), clearance(robot, trajectory, obstacle)
                timed = comoto.Trajectory(planner.times, trajectory, robot.joint_names)
                v_comoto, v_trajopt = (t.peak_ratio(robot.velocity_limits).max() for t in (result.trajectory, timed))
                print(f"comoto   T = {n:<4d}{t_comoto * 1e3:9.2f} ms{c_comoto:10.4f} m{joint_motion(result.trajectory.positions):11.4f}"
                      f"{v_comoto:14.2f}  {result.status}")
                print(f"TrajOpt  T = {n:<4d}{t_whole * 1e3:9.2f} ms{c_trajopt:10.4f} m{joint_motion(trajectory):11.4f}{v_trajopt:14.2f}"
                      f"  {'ok' if ok else 'failed'} (optimizer alone {t_optimizer * 1e3:.2f} ms)")
                print(f"  comoto is {t_optimizer / t_comoto:.1f}x faster than TrajOpt's optimizer, {t_whole / t_comoto:.1f}x than its planning call;"
                      f" clearance ratio comoto / TrajOpt = {c_comoto / c_trajopt if c_trajopt > 0 else float('inf'):.2f}"
                      f" (target: >= 10x, clearance >= TrajOpt's)")


if __name__ == "__main__":
    sys.exit(main())
