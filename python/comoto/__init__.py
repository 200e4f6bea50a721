"""comoto: anticipatory human-robot collaboration (the CoMOTO method of Jain et al., IROS 2020).

It predicts a person's motion and re-optimizes a robot arm's trajectory around it. The robot model,
geometry and optimizer live in a Rust core (:mod:`comoto._core`); this package is its Python front.
"""

from ._core import __version__
from .errors import ComotoError, GeometryError, InputError, InputTypeError, InternalError, MeshError, MissingDataError, UnknownLinkError, URDFError
from .geometry import Box, Capsule, ConvexHull, Cylinder, Obstacle, Sphere
from .planner import PlanResult, Planner, Weights
from .prediction import SKELETON_JOINTS, HumanPrediction
from .realtime import Command, RecedingHorizon
from .robot import IkResult, Robot, SignedDistance
from .trajectory import Trajectory

__all__ = [
    "__version__",
    "Robot",
    "SignedDistance",
    "IkResult",
    "Planner",
    "PlanResult",
    "Trajectory",
    "RecedingHorizon",
    "Command",
    "Weights",
    "HumanPrediction",
    "SKELETON_JOINTS",
    "Obstacle",
    "Box",
    "Sphere",
    "Cylinder",
    "Capsule",
    "ConvexHull",
    "ComotoError",
    "URDFError",
    "MeshError",
    "InputError",
    "InputTypeError",
    "UnknownLinkError",
    "GeometryError",
    "MissingDataError",
    "InternalError",
]
