"""Execution in the MuJoCo physics simulator, headless: the robot from its URDF, the person as
capsules driven by their recorded motion, contacts between them; one plan, or a closed loop."""

from .closed_loop import ClosedLoopRun, run_closed_loop
from .execute import KD, KP, Contact, Execution, Simulation, execute
from .model import TIMESTEP, build

__all__ = ["execute", "Simulation", "run_closed_loop", "ClosedLoopRun", "Execution", "Contact", "build", "TIMESTEP", "KP", "KD"]
