"""Execution in the MuJoCo physics simulator, headless: the robot from its URDF, the person as
capsules driven by their recorded motion, contacts between them; one plan, or a closed loop."""

import os

# Pictures are rendered offscreen: EGL needs no display. A choice made before is kept (it must be
# made before mujoco is first imported).
os.environ.setdefault("MUJOCO_GL", "egl")

from .closed_loop import ClosedLoopRun, run_closed_loop  # noqa: E402
from .execute import KD, KP, Contact, Execution, Simulation, execute  # noqa: E402
from .model import TIMESTEP, build  # noqa: E402

__all__ = ["execute", "Simulation", "run_closed_loop", "ClosedLoopRun", "Execution", "Contact", "build", "TIMESTEP", "KP", "KD"]
