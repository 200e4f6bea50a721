"""Execution in MuJoCo: tracking, MuJoCo's kinematics of the same URDF against comoto's, contacts
with the person, the speed law in the loop, and bad input."""

import re
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

import comoto
from comoto import baselines, sim
from comoto.scenarios import paper_scenarios


@pytest.fixture(scope="module")
def robot():
    return comoto.Robot.iiwa14()


@pytest.fixture(scope="module")
def nominal(robot):
    scenario = paper_scenarios()[1]
    result = comoto.Planner(robot).nominal(scenario.start, scenario.goal)
    assert result.success
    return result.trajectory


def mujoco_tool_poses(robot, positions):
    """The tip link's pose by MuJoCo's own kinematics of the robot's URDF."""
    model, names = sim.build(robot)
    data = mujoco.MjData(model)
    qadr = model.jnt_qposadr[[names["joints"][n] for n in robot.joint_names]]
    poses = []
    for q in positions:
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = data.body(robot.tip_link).xmat.reshape(3, 3), data.body(robot.tip_link).xpos
        poses.append(pose)
    return np.array(poses)


def test_it_tracks_a_plan_and_both_kinematics_agree(robot, nominal):
    run = sim.execute(robot, nominal, duration=2.5)
    assert run.tracking_error < 2e-3
    assert run.reached and run.goal_time < 2.1
    assert run.contact_time == 0 and run.peak_penetration == 0
    states = run.positions[::100]
    ours = np.array([robot.fk(q, robot.tip_link) for q in states])
    np.testing.assert_allclose(mujoco_tool_poses(robot, states), ours, atol=1e-9)
    executed = run.trajectory()
    np.testing.assert_allclose(executed(run.times[::50]), run.positions[::50], atol=1e-12)


def test_another_arm_with_meshes_builds_with_the_same_kinematics(reference_dir):
    arm = comoto.Robot.from_urdf(reference_dir / "tesseract/support/urdf/abb_irb2400.urdf",
                                 package_paths={"tesseract": reference_dir / "tesseract"}, tip_link="tool0")
    states = np.random.default_rng(5).uniform(-1, 1, size=(5, arm.dof))
    np.testing.assert_allclose(mujoco_tool_poses(arm, states), [arm.fk(q, "tool0") for q in states], atol=1e-9)


def person_at(point, frames=200):
    """A person curled up around ``point``: every joint within 5 cm of it."""
    skeleton = point + np.random.default_rng(0).normal(0, 0.05, size=(11, 3))
    return np.repeat(skeleton[None], frames, axis=0)


def test_contacts_with_the_person_are_detected(robot, nominal):
    elbow = robot.fk(nominal(1.0), "link_4")[:3, 3]
    run = sim.execute(robot, nominal, person=person_at(elbow))
    assert run.contact_time > 0 and run.peak_penetration > 0.05
    first = run.contacts[0]
    assert first.depth > 0 and first.robot_link in robot.link_names
    # Contacts are detected, not resolved: the arm goes on as commanded.
    assert run.tracking_error < 2e-3
    away = sim.execute(robot, nominal, person=person_at(np.array([-1.5, 0.0, 0.5])))
    assert away.contact_time == 0 and away.peak_penetration == 0


def test_the_speed_law_stops_the_arm_in_the_way_and_not_otherwise(robot, nominal):
    start = robot.fk(nominal.positions[0], "link_4")[:3, 3]
    blocked = sim.execute(robot, nominal, person=person_at(start), speed=baselines.speed_fraction, duration=2.5)
    assert not blocked.reached
    np.testing.assert_allclose(blocked.commanded[-1], nominal.positions[0], atol=1e-9)
    free = sim.execute(robot, nominal, person=person_at(np.array([-3.0, 0.0, 0.5])), speed=baselines.speed_fraction, duration=2.5)
    assert free.reached
    np.testing.assert_allclose(free.commanded, sim.execute(robot, nominal, duration=2.5).commanded, atol=1e-9)


def test_torque_beyond_the_effort_limits_is_measured(robot, nominal):
    q0 = nominal.positions[0]
    # At rest the controller asks for the gravity torques: MuJoCo's inverse dynamics, over the URDF's efforts.
    model, names = sim.build(robot)
    data = mujoco.MjData(model)
    joints = [names["joints"][n] for n in robot.joint_names]
    data.qpos[model.jnt_qposadr[joints]] = q0
    mujoco.mj_inverse(model, data)
    limits = {j.get("name"): j.find("limit") for j in ET.fromstring(robot.urdf.text).iter("joint")}
    effort = np.array([float(limits[n].get("effort")) for n in robot.joint_names])
    held = sim.execute(robot, comoto.Trajectory([0.0, 0.5], [q0, q0], robot.joint_names))
    assert held.torque_ratio[0] == pytest.approx(np.max(np.abs(data.qfrc_inverse[model.jnt_dofadr[joints]]) / effort), rel=1e-9)
    assert held.saturation_time == 0 and sim.execute(robot, nominal).saturation_time == 0
    # A jerk of the shoulder (0.3 rad in 0.1 s, 180 rad/s^2) asks for more than its 320 N m.
    jerk = comoto.Trajectory([0.0, 0.1], [q0, q0 + 0.3 * np.eye(robot.dof)[1]], robot.joint_names)
    simulation = sim.Simulation(robot, q0)
    simulation.run(jerk, 0.2)
    run = simulation.execution(jerk.positions[-1])
    assert run.torque_ratio.max() > 1.5 and 0.01 < run.saturation_time < 0.2
    assert run.tracking_error > 1e-2  # the motor gives its limit and the arm falls behind


def test_bad_input_is_refused(robot, nominal):
    fast = comoto.Trajectory(nominal.times / 2, nominal.positions, nominal.joint_names)
    with pytest.raises(comoto.InputError, match=r"joint 'joint_a\d' velocity .* at t = \d\.\d+ s"):
        sim.execute(robot, fast)
    with pytest.raises(comoto.InputError, match="person"):
        sim.execute(robot, nominal, person=np.zeros((10, 4, 3)))
    with pytest.raises(comoto.InputError, match="speed"):
        sim.execute(robot, nominal, speed=baselines.speed_fraction)
    # A moving link with neither collision geometry nor inertia has no mass for MuJoCo.
    text = re.sub(r'(<link name="link_7">).*?(</link>)', r"\1\2", robot.urdf.text, flags=re.S)
    with pytest.raises(comoto.URDFError, match="link_7"):
        sim.execute(comoto.Robot.from_urdf_string(text), nominal)
