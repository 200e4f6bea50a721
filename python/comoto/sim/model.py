"""The MuJoCo model of a scene: the robot read by MuJoCo from the same URDF as the planner, joint
torque motors, and the person as mocap capsules on the skeleton's limbs."""

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import URDFError
from ..metrics import HUMAN_RADII, HUMAN_SEGMENTS

#: Physics step (s): 1 kHz.
TIMESTEP = 1e-3
#: Contacts between the robot and the person are detected, never resolved: MuJoCo lists a contact
#: below margin + gap and makes it act below margin, so person geoms with margin -band and gap
#: band (m) list every overlap and push on none.
_INACTIVE_BAND = 10.0
#: Collision groups: robot geoms collide only with person geoms and the other way round.
_ROBOT, _PERSON = 1, 2


def _urdf_for_mujoco(robot):
    """The robot's URDF text as MuJoCo should read it, and the mesh files it names: joints off the
    actuated chain fixed (comoto holds them at zero; one that mimics an actuated joint is refused),
    fixed links kept as bodies (so that the tip is one), visuals dropped, every collision mesh
    named by its file's name alone."""
    if robot.urdf is None:
        raise URDFError(f"robot '{robot.name}' was not read from a URDF; MuJoCo needs one")
    root = ET.fromstring(robot.urdf.text)
    actuated = set(robot.joint_names)
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") in actuated:
            raise URDFError(f"robot '{robot.name}': joint '{joint.get('name')}' mimics '{mimic.get('joint')}'; "
                            "the MuJoCo execution does not move mimic joints (plan and evaluate kinematically)")
        if joint.get("type") != "fixed" and joint.get("name") not in actuated:
            joint.set("type", "fixed")
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    resolved = {p.name: p for p in robot.urdf.meshes}
    assets = {}
    for mesh in root.iter("mesh"):
        name = Path(mesh.get("filename", "")).name
        if name not in resolved:
            raise URDFError(f"robot '{robot.name}': mesh '{mesh.get('filename')}' was not loaded by comoto")
        # MuJoCo reads STL and OBJ; other formats go over as STL made by trimesh.
        stem = f"{Path(name).stem}_{Path(name).suffix[1:]}.stl"
        mesh.set("filename", stem)
        assets[stem] = _stl_bytes(resolved[name])
    compiler = ET.SubElement(ET.SubElement(root, "mujoco"), "compiler")
    compiler.attrib.update({"fusestatic": "false", "discardvisual": "true", "strippath": "true", "balanceinertia": "true"})
    return ET.tostring(root, encoding="unicode"), assets


def _stl_bytes(path):
    import trimesh

    buffer = io.BytesIO()
    trimesh.load(path, force="mesh").export(buffer, file_type="stl")
    return buffer.getvalue()


def limb_lengths(skeletons):
    """The median length of every limb over skeletons ``(K, 11, 3)``: the person's capsules are
    rigid."""
    skeletons = np.asarray(skeletons, dtype=float)
    return np.array([np.median(np.linalg.norm(skeletons[:, b] - skeletons[:, a], axis=-1)) for a, b in HUMAN_SEGMENTS])


def build(robot, limb_length=None):
    """A compiled ``(MjModel, names)`` for ``robot`` and, given ``limb_length`` (one per limb of
    :data:`comoto.metrics.HUMAN_SEGMENTS`), a person. ``names`` maps comoto's joint names to MuJoCo
    joints and lists the person's mocap bodies. Raises :class:`URDFError` naming what MuJoCo
    could not build."""
    import mujoco

    text, assets = _urdf_for_mujoco(robot)
    try:
        spec = mujoco.MjSpec.from_string(text, assets=assets)
    except ValueError as error:
        raise URDFError(f"MuJoCo cannot read robot '{robot.name}': {error}") from None
    spec.option.timestep = TIMESTEP
    # Inertias come from the collision geometry (density 1000 kg/m^3) where the URDF gives none.
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = _ROBOT, _PERSON
    for joint in robot.joint_names:
        spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    segments = []
    if limb_length is not None:
        for k, ((a, b), radius, length) in enumerate(zip(HUMAN_SEGMENTS, HUMAN_RADII, limb_length)):
            body = spec.worldbody.add_body(name=f"person_{a}_{b}", mocap=True)
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, max(length / 2, 1e-4), 0], contype=_PERSON,
                          conaffinity=_ROBOT, margin=-_INACTIVE_BAND, gap=_INACTIVE_BAND, rgba=[0.9, 0.6, 0.4, 0.6])
            segments.append(body.name)
    try:
        model = spec.compile()
    except ValueError as error:
        raise URDFError(f"MuJoCo cannot build robot '{robot.name}': {error}") from None
    joints = {name: model.joint(name).id for name in robot.joint_names}
    return model, {"joints": joints, "tip": robot.tip_link, "person": segments}
