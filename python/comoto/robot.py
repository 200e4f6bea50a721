"""The robot model: a serial arm read from URDF, its forward kinematics, Jacobians and signed
distances to obstacles. Units: metres and radians; poses are 4x4 transforms in the base frame."""

from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import _core
from ._mesh import read_vertices
from ._validation import as_float_array
from .errors import InputError, InputTypeError, URDFError

_DATA = Path(__file__).parent / "data"


class SignedDistance(NamedTuple):
    """Signed distance between a link and an obstacle (negative when they overlap)."""

    distance: float
    """Distance in metres; minus the penetration depth when overlapping."""
    point_link: np.ndarray
    """Witness point on the link, base frame."""
    point_obstacle: np.ndarray
    """Witness point on the obstacle, base frame."""
    normal: np.ndarray
    """Unit normal from the obstacle towards the link."""
    gradient: np.ndarray
    """d distance / d q, one entry per joint."""


class IkResult(NamedTuple):
    """The outcome of :meth:`Robot.ik`."""

    q: np.ndarray
    """The best configuration found, within the position limits."""
    success: bool
    """Both errors are within the tolerances."""
    status: str
    """``"Converged"``, or ``"NotConverged"`` (the pose may be out of reach)."""
    position_error: float
    """Distance from the link's origin to the pose's (m)."""
    orientation_error: float
    """Angle between the link's orientation and the pose's (rad)."""
    iterations: int


class UrdfSource(NamedTuple):
    """The description a robot was read from, for other programs to build the same robot."""

    text: str
    meshes: tuple
    """The collision mesh files it loaded, resolved."""


class Robot:
    """A serial robot arm. Build one with :meth:`from_urdf` or :meth:`iiwa14`.

    The actuated joints are the movable joints between the base link and the tip link; links
    attached off that chain move with it, and joints off the chain are held at zero.
    """

    def __init__(self, core, urdf=None):
        self._core = core
        self._urdf = urdf

    @classmethod
    def from_urdf(cls, path, package_paths=None, base_link=None, tip_link=None):
        """Read a URDF file.

        Parameters
        ----------
        path : str or Path
            The URDF file. Relative mesh paths start from its folder.
        package_paths : dict of str to path, optional
            Folder of each package that ``package://NAME/...`` mesh paths name. A path that
            leaves its package's folder is refused. ROS is never asked.
        base_link, tip_link : str, optional
            Ends of the actuated chain. By default the root link, and the leaf at the end of the
            longest path of actuated joints below it: fixed frames beside the chain (a
            ROS-Industrial ``base``) or along it are not ends of their own, and of frames at the
            end of the same joints the deepest is the tip (``flange`` -> ``tool0``). Leaves at
            the ends of different actuated paths are an error that lists them. Mimic joints
            follow their leaders and are not joints of the robot's configuration.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise URDFError(f"file '{path}': {error.strerror if isinstance(error, OSError) else error}") from None
        try:
            return cls.from_urdf_string(text, base_dir=path.parent, package_paths=package_paths, base_link=base_link, tip_link=tip_link)
        except URDFError as error:  # named with its file
            raise type(error)(f"'{path}': {error}") from None

    @classmethod
    def from_urdf_string(cls, text, base_dir=".", package_paths=None, base_link=None, tip_link=None):
        """Read URDF text; relative mesh paths start from ``base_dir``. See :meth:`from_urdf`."""
        if package_paths is not None and not isinstance(package_paths, Mapping):
            raise InputTypeError(f"package_paths: expected a mapping of package names to folders, got {type(package_paths).__name__}")
        packages = {str(name): str(Path(root).resolve()) for name, root in (package_paths or {}).items()}
        meshes = []

        def load_mesh(path):
            meshes.append(Path(path))
            return read_vertices(path)

        core = _core.Robot.from_urdf_str(str(text), str(Path(base_dir).resolve()), packages, load_mesh, base_link, tip_link)
        return cls(core, UrdfSource(str(text), tuple(meshes)))

    @classmethod
    def iiwa14(cls):
        """The built-in KUKA LBR iiwa 14 R820 (7 joints, ``base_link`` to ``tool0``, capsule
        collision shapes)."""
        return cls(_core.Robot.iiwa14(), UrdfSource(cls.iiwa14_urdf_path().read_text(encoding="utf-8"), ()))

    @staticmethod
    def iiwa14_urdf_path():
        """Path of the built-in iiwa's URDF file."""
        return _DATA / "iiwa14.urdf"

    @property
    def name(self):
        return self._core.name

    @property
    def dof(self):
        """Number of actuated joints."""
        return self._core.dof

    @property
    def joint_names(self):
        return list(self._core.joint_names)

    @property
    def link_names(self):
        """Every link: the chain's from the base to the tip, then the links off it (each after its
        parent)."""
        return list(self._core.link_names)

    @property
    def tip_link(self):
        """The chain's last link: the end effector's frame."""
        return self._core.tip_link

    def cost_points(self):
        """The points along the arm that the distance cost and the metrics look at, as
        ``[(link name, offset (3,) in that link)]``: for the iiwa the CoMOTO paper's, otherwise
        the origin of each actuated joint's child link."""
        return [(link, np.array(offset)) for link, offset in self._core.cost_points()]

    @property
    def lower_limits(self):
        return np.array([lo for lo, _, _ in self._core.limits])

    @property
    def upper_limits(self):
        return np.array([hi for _, hi, _ in self._core.limits])

    @property
    def velocity_limits(self):
        """Per joint, rad/s (m/s for prismatic joints); ``inf`` where the URDF gives none."""
        return np.array([v for _, _, v in self._core.limits])

    def _q(self, q):
        return as_float_array(q, "q", ndim=1)

    def _link(self, link):
        if not isinstance(link, str):
            raise InputError(f"link: expected a link name, got {type(link).__name__}")
        return link

    def fk(self, q, link=None):
        """Forward kinematics at ``q``: ``{link name: T_base_link}`` of every link, or the one 4x4
        ``T_base_link`` of ``link``."""
        frames = self._core.fk(self._q(q))
        if link is None:
            return dict(zip(self._core.link_names, frames))
        return frames[self._core.link_index(self._link(link))]

    def points(self, q, points):
        """Base-frame positions ``(K, P, 3)`` of ``points``, each ``(link name, offset (3,) in that
        link)`` as :meth:`cost_points` gives them, at every configuration of ``q`` ``(K, dof)``."""
        q = as_float_array(q, "q", shape=(None, self.dof))
        named = []
        for i, (link, offset) in enumerate(points):
            named.append((self._link(link), tuple(as_float_array(offset, f"points[{i}] offset", shape=(3,)))))
        return self._core.points(q, named)

    def jacobian(self, q, link, point=(0.0, 0.0, 0.0)):
        """The 6 x dof geometric Jacobian of ``point`` (in ``link``'s frame) at ``q``: linear
        velocity rows first, then the link's angular velocity, both in the base frame."""
        point = as_float_array(point, "point", shape=(3,))
        return self._core.jacobian(self._q(q), self._link(link), tuple(point))

    def ik(self, pose, q0, link=None, position_tolerance=1e-10, orientation_tolerance=1e-10, max_iter=200, restarts=20, seed=0,
           orientation_weight=1.0):
        """A configuration within the position limits that puts ``link``'s frame (the tip link by
        default) at ``pose`` (4x4, base frame): Levenberg-Marquardt on the analytic Jacobians from
        ``q0``, then from up to ``restarts`` random configurations (drawn with ``seed``) while
        it has not converged. An unreachable pose is not an error: the result's ``status`` says
        so, with the remaining errors, of the configuration that fits best in least squares with
        the orientation error (rad) weighted by ``orientation_weight`` against the position's (m)."""
        pose = as_float_array(pose, "pose", shape=(4, 4))
        link = self.tip_link if link is None else self._link(link)
        for name, value in (("max_iter", max_iter), ("restarts", restarts), ("seed", seed)):
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 0:
                raise InputError(f"{name}: expected a non-negative integer, got {value!r}")
        q, converged, position_error, orientation_error, iterations = self._core.ik(
            pose, self._q(q0), link, float(position_tolerance), float(orientation_tolerance), int(max_iter), int(restarts), int(seed),
            float(orientation_weight))
        return IkResult(np.array(q), converged, "Converged" if converged else "NotConverged", position_error, orientation_error, iterations)

    def signed_distance(self, q, link, obstacle):
        """Signed distance between ``link``'s collision shapes and ``obstacle`` at ``q``, with
        witness points, normal and gradient; see :class:`SignedDistance`."""
        distance, p_link, p_obstacle, normal, gradient = self._core.signed_distance(self._q(q), self._link(link), obstacle._core)
        return SignedDistance(distance, np.array(p_link), np.array(p_obstacle), np.array(normal), np.array(gradient))

    @property
    def urdf(self):
        """The :class:`UrdfSource` the robot was read from."""
        return self._urdf

    def __repr__(self):
        return f"Robot({self.name!r}, dof={self.dof}, {self.link_names[0]!r} -> {self.tip_link!r})"
