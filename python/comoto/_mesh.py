"""Mesh files, read with trimesh; the core keeps only the convex hull of their vertices."""

from pathlib import Path

import numpy as np

from .errors import MeshError


def read_vertices(path):
    """The vertices of the mesh file at ``path`` as an (n, 3) float array. Raises ``OSError`` or
    ``ValueError`` whose message is the reason alone (the caller names the file)."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise OSError("file not found")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as error:  # trimesh raises many kinds, all meaning "unreadable"
        raise ValueError(f"cannot be read ({error})") from error
    return np.ascontiguousarray(mesh.vertices, dtype=float)


def load_vertices(path):
    """Like :func:`read_vertices`, raising :class:`~comoto.errors.MeshError` naming the file."""
    try:
        return read_vertices(path)
    except (OSError, ValueError) as error:
        raise MeshError(f"mesh '{path}': {error}") from None
