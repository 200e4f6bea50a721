"""The robot model against yourdfpy and the reference descriptions, and its Jacobians against
finite differences."""

import numpy as np
import pytest
import io
import xml.etree.ElementTree as ET

import yourdfpy

import comoto

IIWA_LINKS = ["base_link"] + [f"link_{i}" for i in range(1, 8)] + ["tool0"]


def kinematics_only(path):
    """A yourdfpy model of the URDF at ``path`` without its collision and visual elements
    (yourdfpy does not know capsules, and kinematics need no geometry)."""
    root = ET.parse(path).getroot()
    for link in root.iter("link"):
        for element in link.findall("collision") + link.findall("visual"):
            link.remove(element)
    return yourdfpy.URDF.load(io.BytesIO(ET.tostring(root)), load_meshes=False, build_collision_scene_graph=False)


def random_configurations(robot, rng, n):
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    return rng.uniform(lower, upper, size=(n, robot.dof))


def assert_fk_matches_yourdfpy(robot, urdf, rng, n=300):
    base = robot.link_names[0]
    for q in random_configurations(robot, rng, n):
        urdf.update_cfg(dict(zip(robot.joint_names, q)))
        frames = robot.fk(q)
        for link, pose in frames.items():
            np.testing.assert_allclose(pose, urdf.get_transform(link, base), atol=1e-9, err_msg=link)


def tesseract(reference_dir):
    return {"tesseract": reference_dir / "tesseract"}


def test_builtin_iiwa_matches_yourdfpy(rng):
    robot = comoto.Robot.iiwa14()
    assert robot.link_names == IIWA_LINKS
    assert robot.joint_names == [f"joint_a{i}" for i in range(1, 8)]
    assert_fk_matches_yourdfpy(robot, kinematics_only(comoto.Robot.iiwa14_urdf_path()), rng)


def test_reference_iiwa_matches_yourdfpy_and_the_builtin(reference_dir, rng):
    path = reference_dir / "tesseract/support/urdf/lbr_iiwa_14_r820.urdf"
    robot = comoto.Robot.from_urdf(path, package_paths=tesseract(reference_dir), tip_link="tool0")
    assert_fk_matches_yourdfpy(robot, kinematics_only(path), rng)
    builtin = comoto.Robot.iiwa14()
    assert builtin.joint_names == robot.joint_names
    np.testing.assert_array_equal(builtin.lower_limits, robot.lower_limits)
    np.testing.assert_array_equal(builtin.velocity_limits, robot.velocity_limits)
    for q in random_configurations(robot, rng, 300):
        np.testing.assert_allclose(builtin.fk(q, "tool0"), robot.fk(q, "tool0"), atol=1e-9)


def test_reference_abb_matches_yourdfpy(reference_dir, rng):
    path = reference_dir / "tesseract/support/urdf/abb_irb2400.urdf"
    robot = comoto.Robot.from_urdf(path, package_paths=tesseract(reference_dir), tip_link="tool0")
    assert robot.dof == 6
    # "base" hangs off base_link by a fixed joint: it is a link of the robot, after the chain's.
    assert robot.link_names[-1] == "base"
    assert_fk_matches_yourdfpy(robot, kinematics_only(path), rng)


@pytest.mark.parametrize("name", ["lbr_iiwa_14_r820.urdf", "abb_irb2400.urdf"])
def test_reference_robots_load_without_a_tip_link(reference_dir, rng, name):
    path = reference_dir / "tesseract/support/urdf" / name
    explicit = comoto.Robot.from_urdf(path, package_paths=tesseract(reference_dir), tip_link="tool0")
    default = comoto.Robot.from_urdf(path, package_paths=tesseract(reference_dir))
    assert default.tip_link == "tool0" and default.link_names == explicit.link_names
    for q in random_configurations(default, rng, 20):
        np.testing.assert_array_equal(default.fk(q, "tool0"), explicit.fk(q, "tool0"))


def distance_to_hull(vertices, point):
    """Distance from ``point`` to the convex hull of ``vertices``: the nearest convex combination."""
    from scipy.optimize import minimize

    n = len(vertices)
    result = minimize(
        lambda w: np.sum((w @ vertices - point) ** 2),
        np.full(n, 1.0 / n),
        jac=lambda w: 2 * vertices @ (w @ vertices - point),
        bounds=[(0, 1)] * n,
        constraints=[{"type": "eq", "fun": lambda w: w.sum() - 1, "jac": lambda w: np.ones(n)}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    return np.sqrt(result.fun)


def test_reference_meshes_become_their_convex_hulls(reference_dir, rng):
    import trimesh

    path = reference_dir / "tesseract/support/urdf/lbr_iiwa_14_r820.urdf"
    robot = comoto.Robot.from_urdf(path, package_paths=tesseract(reference_dir), tip_link="tool0")
    q = random_configurations(robot, rng, 1)[0]
    for link in ["link_1", "link_4", "link_7"]:
        vertices = trimesh.load(reference_dir / f"tesseract/support/meshes/lbr_iiwa_14_r820/collision/{link}.stl").vertices
        pose = robot.fk(q, link)
        world = vertices @ pose[:3, :3].T + pose[:3, 3]
        for u in rng.normal(size=(4, 3)):
            centre = world.mean(axis=0) + 0.4 * u / np.linalg.norm(u)
            sd = robot.signed_distance(q, link, comoto.Sphere(0.05, centre))
            assert sd.distance == pytest.approx(distance_to_hull(world, centre) - 0.05, abs=1e-6)


def test_builtin_capsules_cover_the_reference_meshes(reference_dir):
    """Every vertex of the reference iiwa's collision meshes lies inside the built-in capsules."""
    import trimesh

    robot = comoto.Robot.iiwa14()
    q = np.zeros(7)
    frames = robot.fk(q)
    for link in IIWA_LINKS[:-1]:
        vertices = trimesh.load(reference_dir / f"tesseract/support/meshes/lbr_iiwa_14_r820/collision/{link}.stl").vertices
        world = vertices @ frames[link][:3, :3].T + frames[link][:3, 3]
        # A point is inside the link's shape when a tiny sphere there overlaps it.
        for p in world[:: max(1, len(world) // 60)]:
            assert robot.signed_distance(q, link, comoto.Sphere(1e-4, p)).distance < 0, (link, p)


def test_jacobian_matches_finite_differences(rng):
    robot = comoto.Robot.iiwa14()
    h = 1e-6
    for q in random_configurations(robot, rng, 20):
        point = rng.uniform(-0.1, 0.1, 3)
        jac = robot.jacobian(q, "link_6", point)
        for j in range(robot.dof):
            dq = np.zeros(7)
            dq[j] = h
            plus, minus = robot.fk(q + dq, "link_6"), robot.fk(q - dq, "link_6")
            velocity = (plus[:3, :3] @ point + plus[:3, 3] - minus[:3, :3] @ point - minus[:3, 3]) / (2 * h)
            np.testing.assert_allclose(jac[:3, j], velocity, atol=1e-6)
            # Angular velocity: the skew part of dR R^T.
            omega = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ robot.fk(q, "link_6")[:3, :3].T
            np.testing.assert_allclose(jac[3:, j], [omega[2, 1], omega[0, 2], omega[1, 0]], atol=1e-6)


def test_signed_distance_to_a_sphere_and_its_gradient(rng):
    robot = comoto.Robot.iiwa14()
    for q in random_configurations(robot, rng, 20):
        tool = robot.fk(q, "link_7")
        centre = tool[:3, 3] + rng.uniform(-0.3, 0.3, 3)
        sphere = comoto.Sphere(0.05, centre)
        sd = robot.signed_distance(q, "link_7", sphere)
        # Closed form: link_7's capsule is the segment between its cap centres, grown by 0.057.
        axis_angle = -0.876058
        axis = np.array([0.0, -np.sin(axis_angle), np.cos(axis_angle)])
        mid = np.array([0.0, 0.006, 0.089])
        a, b = mid - axis * 0.0078, mid + axis * 0.0078
        a, b = (tool[:3, :3] @ p + tool[:3, 3] for p in (a, b))
        t = np.clip((centre - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        assert sd.distance == pytest.approx(np.linalg.norm(centre - (a + t * (b - a))) - 0.057 - 0.05, abs=1e-9)
        h = 1e-6
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = h
            fd = (robot.signed_distance(q + dq, "link_7", sphere).distance - robot.signed_distance(q - dq, "link_7", sphere).distance) / (2 * h)
            assert sd.gradient[j] == pytest.approx(fd, abs=1e-6)


def test_cost_points_are_the_papers_for_the_iiwa():
    robot = comoto.Robot.iiwa14()
    assert robot.tip_link == "tool0"
    points = robot.cost_points()
    assert [link for link, _ in points] == [f"link_{i}" for i in range(1, 8)]
    # At zero the arm stands straight: heights 0.1575, 0.36, 0.5645, 0.78, 0.9645, 1.18, 1.261 (spec 2).
    frames = robot.fk(np.zeros(7))
    heights = [(frames[link][:3, :3] @ offset + frames[link][:3, 3])[2] for link, offset in points]
    np.testing.assert_allclose(heights, [0.1575, 0.36, 0.5645, 0.78, 0.9645, 1.18, 1.261], atol=1e-12)


def test_points_in_links_match_yourdfpy_and_refuse_bad_input(rng):
    robot = comoto.Robot.iiwa14()
    urdf = kinematics_only(comoto.Robot.iiwa14_urdf_path())
    points = robot.cost_points() + [("tool0", np.array([0.01, -0.02, 0.03]))]
    q = random_configurations(robot, rng, 20)
    located = robot.points(q, points)
    assert located.shape == (20, len(points), 3)
    for qk, row in zip(q, located):
        urdf.update_cfg(dict(zip(robot.joint_names, qk)))
        expected = [(urdf.get_transform(link, "base_link") @ np.append(offset, 1.0))[:3] for link, offset in points]
        np.testing.assert_allclose(row, expected, atol=1e-9)
    for bad, error, message in [(q[0], comoto.InputError, "2 dimension"), (q[:, :6], comoto.InputError, r"shape \(n, 7\)"),
                                (np.full((2, 7), np.nan), comoto.InputError, "NaN"), (q, comoto.UnknownLinkError, "nope")]:
        with pytest.raises(error, match=message):
            robot.points(bad, [("nope", (0.0, 0.0, 0.0))] if error is comoto.UnknownLinkError else points)


def test_fk_of_one_link_and_repr():
    robot = comoto.Robot.iiwa14()
    pose = robot.fk(np.zeros(7), "tool0")
    assert pose.shape == (4, 4)
    assert pose[2, 3] == pytest.approx(1.306)
    assert "dof=7" in repr(robot)


def _random_in_limits(robot, rng):
    return rng.uniform(np.maximum(robot.lower_limits, -3.0), np.minimum(robot.upper_limits, 3.0))


def _check_ik_recovers_reachable_poses(robot, seed, n=20):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        pose = robot.fk(_random_in_limits(robot, rng), robot.tip_link)
        result = robot.ik(pose, _random_in_limits(robot, rng))
        assert result.success and result.status == "Converged", result
        reached = robot.fk(result.q, robot.tip_link)
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) < 1e-9
        angle = np.arccos(np.clip((np.trace(reached[:3, :3].T @ pose[:3, :3]) - 1) / 2, -1, 1))
        assert angle < 1e-7  # arccos near 1 loses half the digits: 1e-7 here is 1e-14 in the trace
        assert result.orientation_error < 1e-9
        assert np.all(result.q >= robot.lower_limits) and np.all(result.q <= robot.upper_limits)


def test_ik_recovers_random_reachable_poses_of_the_iiwa():
    _check_ik_recovers_reachable_poses(comoto.Robot.iiwa14(), seed=3)


def test_ik_recovers_random_reachable_poses_of_the_abb_arm(reference_dir):
    robot = comoto.Robot.from_urdf(reference_dir / "tesseract/support/urdf/abb_irb2400.urdf",
                                   package_paths={"tesseract": reference_dir / "tesseract"}, tip_link="tool0")
    _check_ik_recovers_reachable_poses(robot, seed=4)


def test_ik_reports_a_pose_out_of_reach_and_refuses_bad_poses():
    robot = comoto.Robot.iiwa14()
    pose = np.eye(4)
    pose[:3, 3] = [2.0, 0.0, 0.5]
    result = robot.ik(pose, np.zeros(7), restarts=2)
    assert not result.success and result.status == "NotConverged" and result.position_error > 0.6
    assert np.all(result.q >= robot.lower_limits) and np.all(result.q <= robot.upper_limits)
    for bad in (np.full((4, 4), np.nan), np.eye(3), "pose"):
        with pytest.raises(comoto.InputError, match="pose"):
            robot.ik(bad, np.zeros(7))
    with pytest.raises(comoto.InputError, match="restarts"):
        robot.ik(np.eye(4), np.zeros(7), restarts=-1)


MIMIC_URDF = """<robot name="gripper_arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="hand"/>
  <link name="finger_l"/><link name="finger_r"/><link name="camera"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0.1 0.4" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2_follow" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" velocity="1" effort="1"/><mimic joint="j2" multiplier="0.5" offset="0.1"/></joint>
  <joint name="wrist" type="fixed"><parent link="l3"/><child link="hand"/><origin xyz="0 0 0.15" rpy="0 0.4 0"/></joint>
  <joint name="finger_l_joint" type="prismatic"><parent link="hand"/><child link="finger_l"/><origin xyz="0 0.02 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.1" effort="1"/></joint>
  <joint name="finger_r_joint" type="prismatic"><parent link="hand"/><child link="finger_r"/><origin xyz="0 -0.02 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" velocity="0.1" effort="1"/><mimic joint="finger_l_joint" multiplier="-1" offset="0.005"/></joint>
  <joint name="cam_tilt" type="revolute"><parent link="l1"/><child link="camera"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="off_chain_leader" multiplier="2"/></joint>
  <link name="pan"/><joint name="off_chain_leader" type="fixed"><parent link="base"/><child link="pan"/></joint>
</robot>"""


def test_mimic_joints_follow_their_leaders_as_yourdfpy_has_them(rng, tmp_path):
    # The camera, off the chain, tilts with the first joint.
    text = MIMIC_URDF.replace('<mimic joint="off_chain_leader" multiplier="2"/>', '<mimic joint="j1" multiplier="2"/>')
    robot = comoto.Robot.from_urdf_string(text)
    # The finger that leads is the chain's end; its mimic and the elbow's follower are no joints of their own.
    assert robot.tip_link == "finger_l" and robot.joint_names == ["j1", "j2", "finger_l_joint"]
    path = tmp_path / "gripper.urdf"
    path.write_text(text)
    assert_fk_matches_yourdfpy(robot, kinematics_only(path), rng, n=100)
    # Jacobians through a leader's column include its followers' motion.
    h = 1e-6
    for q in random_configurations(robot, rng, 10):
        for link in ("finger_r", "finger_l", "camera"):
            jac = robot.jacobian(q, link)
            for j in range(robot.dof):
                dq = np.zeros(robot.dof)
                dq[j] = h
                velocity = (robot.fk(q + dq, link)[:3, 3] - robot.fk(q - dq, link)[:3, 3]) / (2 * h)
                np.testing.assert_allclose(jac[:3, j], velocity, atol=1e-6, err_msg=f"{link}, joint {j}")


def test_the_simulation_refuses_what_it_cannot_move():
    from comoto import sim

    robot = comoto.Robot.from_urdf_string(MIMIC_URDF.replace('<mimic joint="off_chain_leader" multiplier="2"/>', '<mimic joint="j1"/>'))
    with pytest.raises(comoto.URDFError, match="joint 'j2_follow' mimics 'j2'; the MuJoCo execution does not move mimic joints"):
        sim.build(robot)


def test_bad_mimic_joints_are_refused():
    with pytest.raises(comoto.URDFError, match="joint 'cam_tilt': mimics joint 'off_chain_leader', which does not exist"):
        comoto.Robot.from_urdf_string(MIMIC_URDF.replace('name="off_chain_leader"', 'name="other"'))
    with pytest.raises(comoto.URDFError, match="itself a mimic joint"):
        comoto.Robot.from_urdf_string(MIMIC_URDF.replace('<mimic joint="off_chain_leader"', '<mimic joint="j2_follow"'))
