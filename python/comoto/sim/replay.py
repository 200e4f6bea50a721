"""Pictures of a trial, rendered offscreen by MuJoCo (headless with ``MUJOCO_GL=egl``): the
executed robot, the person's capsules, the predicted palm path with its 95 % ellipsoids, the goal
and the target object, and a caption; approaches side by side."""

from dataclasses import dataclass

import numpy as np

from .. import metrics
from ..errors import InputError
from ..human._evaluation import CHI2_95
from .execute import _limb_poses
from .model import build, limb_lengths

#: Colours (RGBA) of what the pictures show beside the robot and the person.
PREDICTION_RGBA = (0.3, 0.6, 1.0, 0.2)
PATH_RGBA = (0.0, 0.2, 1.0, 1.0)
GOAL_RGBA = (0.1, 0.9, 0.2, 1.0)
TARGET_RGBA = (0.9, 0.8, 0.1, 0.9)
FLOOR_RGBA = (0.85, 0.85, 0.85, 1.0)
PALM = 3


@dataclass(frozen=True)
class Scene:
    """What a trial's pictures show, in the robot's base frame."""

    person: np.ndarray
    """Skeletons ``(K, 11, 3)`` at 100 Hz from the first planned instant."""
    prediction_means: np.ndarray
    """Predicted palm positions ``(T, 3)``."""
    prediction_covariances: np.ndarray
    """Their covariances ``(T, 3, 3)``."""
    goal: np.ndarray
    """The robot's goal (joint values)."""
    target: np.ndarray
    """The object the person looks at (3,)."""
    floor_z: float
    """Height of the floor (m)."""


def _add(scene, kind, size, position, rgba, rotation=np.eye(3)):
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], kind, np.asarray(size, dtype=float), np.asarray(position, dtype=float),
                        np.asarray(rotation, dtype=float).ravel(), np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1


def _decorate(scene, shown, goal_tool):
    """Add the floor, goal, target and the prediction to a rendered scene."""
    import mujoco

    _add(scene, mujoco.mjtGeom.mjGEOM_PLANE, [3, 3, 0.1], [0.5, 0.5, shown.floor_z], FLOOR_RGBA)
    _add(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [0.04, 0, 0], goal_tool, GOAL_RGBA)
    _add(scene, mujoco.mjtGeom.mjGEOM_BOX, [0.04, 0.04, 0.04], shown.target, TARGET_RGBA)
    # Every fourth ellipsoid, so that the path shows through them.
    for mean, covariance in list(zip(shown.prediction_means, shown.prediction_covariances))[1::4]:
        # The 95 % ellipsoid: principal axes scaled by the chi-square radius.
        values, vectors = np.linalg.eigh(0.5 * (covariance + covariance.T))
        radii = np.sqrt(np.maximum(values, 1e-10) * CHI2_95)
        if np.linalg.det(vectors) < 0:
            vectors[:, 0] *= -1
        _add(scene, mujoco.mjtGeom.mjGEOM_ELLIPSOID, radii, mean, PREDICTION_RGBA, vectors)
    for a, b in zip(shown.prediction_means[:-1], shown.prediction_means[1:]):
        if np.linalg.norm(b - a) > 1e-6 and scene.ngeom < scene.maxgeom:
            _add(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, [0.012, 0, 0], a, PATH_RGBA)
            mujoco.mjv_connector(scene.geoms[scene.ngeom - 1], mujoco.mjtGeom.mjGEOM_CAPSULE, 0.012, a, b)


class Renderer:
    """Renders ``robot`` with the person of ``shown`` at any time of a trial."""

    def __init__(self, robot, shown, width=480, height=360):
        import mujoco

        self.robot, self.shown = robot, shown
        self.model, names = build(robot, limb_lengths(shown.person))
        self.model.vis.headlight.ambient[:] = 0.45
        self.model.vis.headlight.diffuse[:] = 0.6
        self.model.vis.global_.offwidth, self.model.vis.global_.offheight = max(width, 640), max(height, 480)
        self.data = mujoco.MjData(self.model)
        joints = [names["joints"][n] for n in robot.joint_names]
        self._qadr = self.model.jnt_qposadr[joints]
        self._mocap = [self.model.body(n).mocapid[0] for n in names["person"]]
        self._renderer = mujoco.Renderer(self.model, height, width)
        self._goal_tool = robot.fk(shown.goal, robot.tip_link)[:3, 3]
        self._points = robot.cost_points()
        self.camera = mujoco.MjvCamera()
        # From the side of the line between the robot's base and the person, both in view.
        person = shown.person[0].mean(axis=0)
        self.camera.lookat[:] = [0.5 * person[0], 0.5 * person[1], 0.35]
        across = np.degrees(np.arctan2(person[1], person[0]))
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 2.9, across - 90.0, -22.0

    def frame(self, q, t, caption=""):
        """The picture (height, width, 3) of the robot at ``q`` and the person at time ``t``."""
        import mujoco

        skeleton = self._skeleton(t)
        self.data.qpos[self._qadr] = q
        self.data.mocap_pos[self._mocap], self.data.mocap_quat[self._mocap] = _limb_poses(skeleton)
        mujoco.mj_forward(self.model, self.data)
        self._renderer.update_scene(self.data, self.camera)
        _decorate(self._renderer.scene, self.shown, self._goal_tool)
        image = self._renderer.render().copy()
        if caption:
            image = _caption(image, caption)
        return image

    def _skeleton(self, t):
        """The person at time ``t`` (held at the last frame)."""
        return self.shown.person[min(int(round(t * metrics.HUMAN_HZ)), len(self.shown.person) - 1)]

    def separation(self, q, t):
        """The separation metric of the robot at ``q`` and the person at time ``t`` (m)."""
        skeleton = self._skeleton(t)
        return float(metrics.separation(skeleton[None], metrics.body_points(self.robot, self._points, np.asarray(q)[None])[0])[0])


def _caption(image, text):
    from PIL import Image, ImageDraw

    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    draw.rectangle([0, 0, picture.width, 22], fill=(255, 255, 255))
    draw.text((6, 5), text, fill=(0, 0, 0))
    return np.asarray(picture)


def render_trial(robot, motions, shown, times, width=480, height=360):
    """Frames ``(len(times), height, width * len(motions), 3)``: each approach's executed motion
    (``{name: Trajectory}``, from the trial's first planned instant) side by side, with the
    person, the prediction and a caption of the time and the separation."""
    if not motions:
        raise InputError("motions: nothing to show")
    renderer = Renderer(robot, shown, width, height)
    frames = []
    for t in times:
        row = []
        for name, motion in motions.items():
            q = motion(t)
            row.append(renderer.frame(q, t, f"{name}   t = {t:4.2f} s   separation {renderer.separation(q, t):.3f} m"))
        frames.append(np.hstack(row))
    return np.array(frames)


def write_video(path, frames, fps):
    """Write ``frames`` as MP4 where an encoder is available (ffmpeg), else as GIF; returns the
    path written."""
    from pathlib import Path

    import matplotlib.animation

    path = Path(path)
    if path.suffix.lower() == ".mp4" and not matplotlib.animation.writers.is_available("ffmpeg"):
        path = path.with_suffix(".gif")
    if path.suffix.lower() == ".mp4":
        import matplotlib.pyplot as plt

        height, width = frames.shape[1:3]
        fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
        axes = fig.add_axes([0, 0, 1, 1])
        axes.axis("off")
        shown = axes.imshow(frames[0])
        writer = matplotlib.animation.FFMpegWriter(fps=fps)
        with writer.saving(fig, str(path), dpi=100):
            for frame in frames:
                shown.set_data(frame)
                writer.grab_frame()
        plt.close(fig)
    else:
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)
    return path
