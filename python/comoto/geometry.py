"""Convex obstacles posed in the robot's base frame (metres). Cylinders and capsules run along the
z axis of their pose, as in URDF."""

import numpy as np

from . import _core
from ._validation import as_float_array


def _pose(pose):
    if pose is None:
        return np.eye(4)
    pose = as_float_array(pose, "pose")
    if pose.shape == (3,):
        matrix = np.eye(4)
        matrix[:3, 3] = pose
        return matrix
    return as_float_array(pose, "pose", shape=(4, 4))


class Obstacle:
    """A convex obstacle. ``pose`` is a 4x4 transform, a position (3,), or ``None`` (identity)."""

    def __init__(self, core, pose, description):
        self._core = core
        self.pose = pose
        self._description = description

    def __repr__(self):
        return f"{type(self).__name__}({self._description}, position={self.pose[:3, 3].tolist()})"


class Box(Obstacle):
    """A box of full extents ``size`` = (x, y, z)."""

    def __init__(self, size, pose=None):
        size = as_float_array(size, "size", shape=(3,))
        pose = _pose(pose)
        super().__init__(_core.Obstacle.cuboid(size.tolist(), pose), pose, f"size={size.tolist()}")


class Sphere(Obstacle):
    """A sphere of the given radius."""

    def __init__(self, radius, pose=None):
        pose = _pose(pose)
        super().__init__(_core.Obstacle.sphere(float(radius), pose), pose, f"radius={radius}")


class Cylinder(Obstacle):
    """A cylinder along z."""

    def __init__(self, radius, length, pose=None):
        pose = _pose(pose)
        super().__init__(_core.Obstacle.cylinder(float(radius), float(length), pose), pose, f"radius={radius}, length={length}")


class Capsule(Obstacle):
    """A capsule along z; ``length`` is the distance between the centres of its end caps."""

    def __init__(self, radius, length, pose=None):
        pose = _pose(pose)
        super().__init__(_core.Obstacle.capsule(float(radius), float(length), pose), pose, f"radius={radius}, length={length}")


class ConvexHull(Obstacle):
    """The convex hull of an (n, 3) array of points."""

    def __init__(self, points, pose=None):
        points = as_float_array(points, "points", shape=(None, 3))
        pose = _pose(pose)
        super().__init__(_core.Obstacle.convex_hull(points, pose), pose, f"{len(points)} points")

    @classmethod
    def from_mesh(cls, path, scale=1.0, pose=None):
        """The convex hull of a mesh file (STL, OBJ, PLY, ...; DAE needs pycollada), scaled."""
        from ._mesh import load_vertices

        return cls(load_vertices(path) * np.asarray(scale, dtype=float), pose)


__all__ = ["Obstacle", "Box", "Sphere", "Cylinder", "Capsule", "ConvexHull"]
