"""Forward kinematics and point Jacobians of a serial chain of revolute and fixed joints in plain,
vectorized numpy, read from the URDF with the standard library and independent of the core: every
waypoint of a trajectory at once. The tests compare it with the core; the SciPy benchmark computes
its kinematics with it, so that the comparison measures the methods, not calls into the bindings."""

import xml.etree.ElementTree as ET

import numpy as np


def _rotation(rpy):
    """The URDF's fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class Chain:
    """The joints from the URDF's root link to ``tip``, in order: each with its origin (4x4), its
    unit axis (None for a fixed joint) and its child link."""

    def __init__(self, joints):
        self.joints = joints
        self.links = [child for _, _, child in joints]

    @classmethod
    def from_urdf(cls, path, tip):
        root = ET.parse(path).getroot()
        by_child = {j.find("child").get("link"): j for j in root.iter("joint")}
        joints, link = [], tip
        while link in by_child:
            joint = by_child[link]
            origin = joint.find("origin")
            transform = np.eye(4)
            if origin is not None:
                transform[:3, :3] = _rotation(np.array(origin.get("rpy", "0 0 0").split(), dtype=float))
                transform[:3, 3] = np.array(origin.get("xyz", "0 0 0").split(), dtype=float)
            if joint.get("type") not in ("revolute", "continuous", "fixed"):
                raise ValueError(f"joint '{joint.get('name')}': only revolute and fixed joints here")
            axis = None
            if joint.get("type") != "fixed":
                axis = np.array(joint.find("axis").get("xyz").split(), dtype=float)
                axis /= np.linalg.norm(axis)
            joints.append((transform, axis, link))
            link = joint.find("parent").get("link")
        return cls(joints[::-1])

    def frames(self, q):
        """Every chain link's pose in the base frame, ``{link: (T, 4, 4)}``, for ``q`` (T, dof)."""
        q = np.atleast_2d(q)
        pose = np.broadcast_to(np.eye(4), (len(q), 4, 4))
        out, k = {}, 0
        for origin, axis, child in self.joints:
            pose = pose @ origin
            if axis is not None:
                pose = pose @ _axis_rotations(axis, q[:, k])
                k += 1
            out[child] = pose
        return out

    def points(self, q, body):
        """Positions (T, P, 3) of the ``body`` points ``[(link, offset (3,))]`` at ``q`` (T, dof)."""
        frames = self.frames(q)
        return np.stack([frames[link][:, :3, :3] @ offset + frames[link][:, :3, 3] for link, offset in body], axis=1)

    def jacobians(self, q, body):
        """Position Jacobians (T, P, 3, dof) of the ``body`` points: column j, for a joint before
        the point's link, is axis_j x (point - joint origin), both in the base frame."""
        q = np.atleast_2d(q)
        pose = np.broadcast_to(np.eye(4), (len(q), 4, 4))
        axes, origins, before, k = [], [], {}, 0
        for origin, axis, child in self.joints:
            pose = pose @ origin
            if axis is not None:
                axes.append(pose[:, :3, :3] @ axis)
                origins.append(pose[:, :3, 3])
                pose = pose @ _axis_rotations(axis, q[:, k])
                k += 1
            before[child] = k
        moves = np.array([[j < before[link] for j in range(k)] for link, _ in body])  # (P, dof)
        axes, origins = np.stack(axes, axis=1), np.stack(origins, axis=1)  # (T, dof, 3)
        lever = self.points(q, body)[:, :, None, :] - origins[:, None]  # (T, P, dof, 3)
        columns = np.cross(axes[:, None], lever) * moves[None, :, :, None]
        return np.swapaxes(columns, -1, -2)


def _axis_rotations(axis, angles):
    """Homogeneous rotations (T, 4, 4) about the unit ``axis`` by each of ``angles`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    c, s = np.cos(angles)[:, None, None], np.sin(angles)[:, None, None]
    out = np.broadcast_to(np.eye(4), (len(angles), 4, 4)).copy()
    out[:, :3, :3] = np.eye(3) + s * k + (1 - c) * (k @ k)
    return out
