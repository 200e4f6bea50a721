"""Execution in the MuJoCo physics simulator, headless: the robot from its URDF, the person as
capsules driven by their recorded motion, contacts between them."""

from .execute import KD, KP, Contact, Execution, execute
from .model import TIMESTEP, build

__all__ = ["execute", "Execution", "Contact", "build", "TIMESTEP", "KP", "KD"]
