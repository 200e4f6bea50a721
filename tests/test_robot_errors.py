"""Bad robot descriptions and bad arguments raise clear comoto exceptions."""

import numpy as np
import pytest

import comoto

LINK = '<link name="{}"/>'
JOINT = """<joint name="{name}" type="{type}">
  <parent link="{parent}"/><child link="{child}"/>
  <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" velocity="1" effort="1"/>{extra}
</joint>"""


def urdf(links=("a", "b", "c"), joints=(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c")), xyz="0 0 0.1", extra=""):
    body = "".join(LINK.format(name) for name in links)
    body += "".join(JOINT.format(name=n, type=t, parent=p, child=c, xyz=xyz, extra=extra) for n, t, p, c in joints)
    return f'<robot name="test">{body}</robot>'


def test_the_template_is_valid():
    robot = comoto.Robot.from_urdf_string(urdf())
    assert robot.dof == 2 and robot.link_names == ["a", "b", "c"]


@pytest.mark.parametrize(
    "text, message",
    [
        ('<robot name="r"><link name="a"/>', "malformed URDF"),
        ("not xml at all", "malformed URDF"),
        (urdf(joints=(("j1", "banana", "a", "b"), ("j2", "revolute", "b", "c"))), "unknown variant `banana`"),
        (urdf(joints=(("j1", "revolute", "x", "b"), ("j2", "revolute", "b", "c"))), "joint 'j1': parent link 'x' does not exist"),
        (urdf(joints=(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c"), ("j3", "revolute", "c", "b"))), "link 'b' already has parent joint 'j1'"),
        (urdf(links=("a", "b", "c", "d"), joints=(("j1", "revolute", "a", "b"), ("j2", "revolute", "c", "d"), ("j3", "revolute", "d", "c"))), "cycle"),
        (urdf(xyz="0 nan 0"), "joint 'j1' origin xyz: lengths must be finite and within 1000 m"),
        # Finite, but a chain of them would overflow the kinematics.
        (urdf(xyz="0 0 1e308"), "joint 'j1' origin xyz: lengths must be finite and within 1000 m, got .0.0, 0.0, 1e308."),
        (urdf(joints=(("j1", "prismatic", "a", "b"), ("j2", "revolute", "b", "c"))).replace('lower="-1" upper="1"', 'lower="-1" upper="1e300"', 1), "joint 'j1' limit: lengths must be"),
        (urdf(extra="").replace('<link name="b"/>', '<link name="b"><collision><geometry><sphere radius="1e200"/></geometry></collision></link>'), "link 'b' collision 0 sphere: lengths must be"),
        (urdf(extra='<mimic joint="j1"/>'), "joint 'j1': mimics joint 'j1', itself a mimic joint"),
        (urdf().replace('<limit lower="-1" upper="1" velocity="1" effort="1"/>', "", 1), "joint 'j1': has no <limit>"),
        (urdf(joints=(("j1", "floating", "a", "b"), ("j2", "revolute", "b", "c"))), "joint type Floating is not supported"),
        (urdf(links=("a", "b", "c"), joints=(("j1", "revolute", "a", "b"), ("j2", "revolute", "a", "c"))), "candidates are 'b', 'c'"),
        (urdf(links=("a", "a")), "link 'a': defined twice"),
        ('<robot name="r"></robot>', "no links"),
        # Sizes past what the core supports (MAX_DOF, MAX_LINKS) are refused before any work.
        (urdf(links=[f"l{i}" for i in range(34)], joints=[(f"j{i}", "revolute", f"l{i}", f"l{i + 1}") for i in range(33)]), "33 actuated joints, more than the 32 supported"),
        (urdf(links=[f"l{i}" for i in range(10_001)], joints=()), "has 10001 links, more than the 10000 supported"),
    ],
)
def test_bad_urdf(text, message):
    with pytest.raises(comoto.URDFError, match=message.replace("(", r"\(")):
        comoto.Robot.from_urdf_string(text)


def test_the_chain_ends_at_the_longest_actuated_path_and_frames_off_it_come_last():
    # A ROS-Industrial layout: a fixed "base" frame beside the chain, and flange -> tool0 at its end.
    text = urdf(links=("base_link", "base", "l1", "l2", "flange", "tool0"),
                joints=(("fb", "fixed", "base_link", "base"), ("j1", "revolute", "base_link", "l1"), ("j2", "revolute", "l1", "l2"),
                        ("ff", "fixed", "l2", "flange"), ("ft", "fixed", "flange", "tool0")))
    robot = comoto.Robot.from_urdf_string(text)
    assert robot.tip_link == "tool0" and robot.dof == 2
    assert robot.link_names == ["base_link", "l1", "l2", "flange", "tool0", "base"]
    # A frame hanging off the middle of the chain is no second end either.
    camera = text.replace("</robot>", '<link name="camera"/><joint name="fc" type="fixed"><parent link="l1"/><child link="camera"/></joint></robot>')
    assert comoto.Robot.from_urdf_string(camera).tip_link == "tool0"
    # Two frames at the same depth of the same chain, or two actuated branches, are ambiguous.
    twin = text.replace("</robot>", '<link name="tcp"/><joint name="fx" type="fixed"><parent link="flange"/><child link="tcp"/></joint></robot>')
    with pytest.raises(comoto.URDFError, match="candidates are 'tool0', 'tcp'"):
        comoto.Robot.from_urdf_string(twin)
    branch = text.replace("</robot>", '<link name="arm2"/><joint name="j3" type="revolute"><parent link="l1"/><child link="arm2"/>'
                                       '<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>')
    with pytest.raises(comoto.URDFError, match="candidates are 'arm2', 'tool0'"):
        comoto.Robot.from_urdf_string(branch)


def test_missing_or_malformed_file_names_it(tmp_path):
    with pytest.raises(comoto.URDFError, match="nowhere.urdf"):
        comoto.Robot.from_urdf(tmp_path / "nowhere.urdf")
    (tmp_path / "broken.urdf").write_text('<robot name="r"><link name="a"/>')
    with pytest.raises(comoto.URDFError, match=r"broken.urdf': robot: malformed URDF"):
        comoto.Robot.from_urdf(tmp_path / "broken.urdf")


def test_unknown_base_or_tip_link():
    with pytest.raises(comoto.InputError, match="tip_link: unknown link 'hand'"):
        comoto.Robot.from_urdf_string(urdf(), tip_link="hand")
    with pytest.raises(comoto.InputError, match="tip_link: link 'a' is not below base link 'b'"):
        comoto.Robot.from_urdf_string(urdf(), base_link="b", tip_link="a")


MESH_LINK = '<link name="{}"><collision><geometry><mesh filename="{}"/></geometry></collision></link>'


def test_mesh_paths(tmp_path):
    import trimesh

    (tmp_path / "pkg" / "meshes").mkdir(parents=True)
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "pkg" / "meshes" / "box.stl")
    (tmp_path / "secret.stl").write_bytes((tmp_path / "pkg" / "meshes" / "box.stl").read_bytes())

    def one_link(filename):
        return f'<robot name="r">{MESH_LINK.format("a", filename)}</robot>'

    robot = comoto.Robot.from_urdf_string(one_link("package://pkg/meshes/box.stl"), package_paths={"pkg": tmp_path / "pkg"})
    assert robot.signed_distance([], "a", comoto.Sphere(0.1, [1.0, 0, 0])).distance == pytest.approx(0.8)
    # Relative to the URDF's folder.
    robot = comoto.Robot.from_urdf_string(one_link("meshes/box.stl"), base_dir=tmp_path / "pkg")
    assert robot.signed_distance([], "a", comoto.Sphere(0.1, [0, 1.0, 0])).distance == pytest.approx(0.8)
    with pytest.raises(comoto.MeshError, match="escapes the root of package 'pkg'"):
        comoto.Robot.from_urdf_string(one_link("package://pkg/../secret.stl"), package_paths={"pkg": tmp_path / "pkg"})
    with pytest.raises(comoto.MeshError, match="package 'other' is not in the package map"):
        comoto.Robot.from_urdf_string(one_link("package://other/box.stl"), package_paths={"pkg": tmp_path / "pkg"})
    with pytest.raises(comoto.MeshError, match="missing.stl': file not found"):
        comoto.Robot.from_urdf_string(one_link("package://pkg/missing.stl"), package_paths={"pkg": tmp_path / "pkg"})


@pytest.mark.parametrize(
    "q, message",
    [
        (np.zeros(6), "q: expected 7 joint values, got 6"),
        (np.zeros((7, 1)), r"q: expected 1 dimension\(s\)"),
        ([0, 0, 0, np.nan, 0, 0, 0], "q: contains NaN"),
        ([0, 0, 0, np.inf, 0, 0, 0], "q: contains NaN or infinite"),
        (["a"] * 7, "q: expected an array of numbers"),
        (np.zeros(7) + 1j, "q: expected real numbers, got complex ones"),  # once cast to real, silently
    ],
)
def test_bad_configuration(q, message):
    robot = comoto.Robot.iiwa14()
    for call in (lambda: robot.fk(q), lambda: robot.jacobian(q, "tool0"), lambda: robot.signed_distance(q, "link_7", comoto.Sphere(0.1))):
        with pytest.raises(comoto.InputError, match=message):
            call()


def test_unknown_link_lists_the_known_ones():
    robot = comoto.Robot.iiwa14()
    for call in (lambda: robot.fk(np.zeros(7), "hand"), lambda: robot.jacobian(np.zeros(7), "hand")):
        with pytest.raises(comoto.UnknownLinkError, match="unknown link 'hand'.*tool0"):
            call()
    with pytest.raises(comoto.InputError, match="'tool0' has no collision geometry"):
        robot.signed_distance(np.zeros(7), "tool0", comoto.Sphere(0.1))


def test_bad_obstacles():
    with pytest.raises(comoto.GeometryError, match="sphere radius must be finite and positive"):
        comoto.Sphere(-1.0)
    with pytest.raises(comoto.InputError, match=r"size: expected shape \(3,\)"):
        comoto.Box([1.0, 2.0])
    with pytest.raises(comoto.InputError, match="pose: the rotation block must be a proper rotation"):
        comoto.Box([1.0, 1.0, 1.0], pose=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(comoto.GeometryError, match="flat"):
        comoto.ConvexHull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])


def test_error_hierarchy():
    assert issubclass(comoto.URDFError, comoto.ComotoError) and issubclass(comoto.URDFError, ValueError)
    assert issubclass(comoto.MeshError, comoto.URDFError)
    assert issubclass(comoto.UnknownLinkError, LookupError)
    assert issubclass(comoto.MissingDataError, FileNotFoundError) and issubclass(comoto.InternalError, RuntimeError)
    assert all(issubclass(getattr(comoto, name), comoto.ComotoError) for name in comoto.__all__ if name.endswith("Error"))


def test_the_extension_refuses_bad_shapes_instead_of_panicking():
    """Calls that skip the Python layer's checks still end in a comoto error, never a panic."""
    from comoto import _core

    with pytest.raises(comoto.InputError, match=r"points: expected an \(n, 3\) array"):
        _core.Obstacle.convex_hull(np.zeros((4, 2)), np.eye(4))
    planner = comoto.Planner(comoto.Robot.iiwa14())
    person = comoto.HumanPrediction(np.arange(20) * 0.1, np.zeros((20, 11, 3)) + [1.0, 1.0, 1.0], np.tile(np.eye(3) * 1e-2, (20, 11, 1, 1)))
    nominal = np.zeros((20, 7))
    with pytest.raises(comoto.InputError, match=r"trajectory: expected shape \(20, 7\)"):
        planner._core.evaluate(np.zeros((0, 7)), person._core, nominal, (0.0, 0.0, 0.0), np.zeros((0, 3)), {}, [])
    with pytest.raises(comoto.InputError, match="candidate_goals"):
        planner._core.evaluate(nominal, person._core, nominal, (0.0, 0.0, 0.0), np.zeros((2, 2)), {}, [])


def test_a_joint_without_a_velocity_limit_is_unlimited_and_plans():
    """URDF's velocity="0" (or none) means no limit: it is infinite on the robot, and a plan runs
    with the other joints' limits alone, never with an infinity in a subproblem."""
    robot = comoto.Robot.from_urdf_string(urdf().replace('velocity="1"', 'velocity="0"', 1))
    assert robot.velocity_limits[0] == np.inf and robot.velocity_limits[1] == 1.0
    planner = comoto.Planner(robot, timesteps=10, dt=0.1)
    # 1.8 rad in 0.9 s: more than twice the limit the other joint has.
    result = planner.nominal([-0.9, 0.0], [0.9, 0.0])
    assert result.success, result.status
    assert result.trajectory.peak_ratio(robot.velocity_limits)[1] <= 1.0 + 1e-6
    result.trajectory.check_limits(**planner.limits)
    with pytest.raises(comoto.InputError, match=r"velocity_limits: must be positive \(inf for no limit\)"):
        comoto.Planner(robot, velocity_limits=[0.0, 1.0])
    assert "shortest takes" in planner.nominal([0.0, -0.9], [0.0, 0.9]).status


def test_package_paths_must_be_a_mapping():
    with pytest.raises(comoto.InputTypeError, match="package_paths: expected a mapping of package names to folders, got list"):
        comoto.Robot.from_urdf_string(urdf(), package_paths=["pkg"])


def test_joint_names_must_be_strings():
    with pytest.raises(comoto.InputError, match="joint_names: expected 1 strings, got \\[1\\]"):
        comoto.Trajectory([0.0, 1.0], [[0.0], [1.0]], [1])
