"""Type stubs of the native extension (crates/comoto-py)."""

from collections.abc import Callable
from os import PathLike
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEFAULT_SETTINGS", "DEFAULT_WEIGHTS", "HumanPrediction", "IIWA14_URDF", "Obstacle", "Planner", "Robot", "SKELETON_JOINTS", "__version__",
           "gaze_angles"]
__version__: str
IIWA14_URDF: str
SKELETON_JOINTS: list[str]
DEFAULT_WEIGHTS: dict[str, float | None]
DEFAULT_SETTINGS: dict[str, int | float | str]

def gaze_angles(target: tuple[float, float, float] | list[float] | NDArray[np.float64], heads: NDArray[np.float64],
                ees: NDArray[np.float64]) -> NDArray[np.float64]: ...

@final
class Obstacle:
    @staticmethod
    def cuboid(size: tuple[float, float, float] | list[float], pose: NDArray[np.float64]) -> Obstacle: ...
    @staticmethod
    def sphere(radius: float, pose: NDArray[np.float64]) -> Obstacle: ...
    @staticmethod
    def cylinder(radius: float, length: float, pose: NDArray[np.float64]) -> Obstacle: ...
    @staticmethod
    def capsule(radius: float, length: float, pose: NDArray[np.float64]) -> Obstacle: ...
    @staticmethod
    def convex_hull(points: NDArray[np.float64], pose: NDArray[np.float64]) -> Obstacle: ...

@final
class Robot:
    @staticmethod
    def from_urdf_str(
        text: str,
        base_dir: str | PathLike[str],
        package_paths: dict[str, str | PathLike[str]],
        load_mesh: Callable[[PathLike[str]], NDArray[np.float64]],
        base_link: str | None = None,
        tip_link: str | None = None,
    ) -> Robot: ...
    @staticmethod
    def iiwa14() -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_kinds(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def tip_link(self) -> str: ...
    def cost_points(self) -> list[tuple[str, tuple[float, float, float]]]: ...
    @property
    def limits(self) -> list[tuple[float, float, float]]: ...
    def link_index(self, name: str) -> int: ...
    def fk(self, q: NDArray[np.float64]) -> list[NDArray[np.float64]]: ...
    def points(self, q: NDArray[np.float64], points: list[tuple[str, tuple[float, float, float]]]) -> NDArray[np.float64]: ...
    def jacobian(self, q: NDArray[np.float64], link: str, point: tuple[float, float, float]) -> NDArray[np.float64]: ...
    def ik(
        self,
        pose: NDArray[np.float64],
        q0: NDArray[np.float64],
        link: str,
        position_tolerance: float,
        orientation_tolerance: float,
        max_iter: int,
        restarts: int,
        seed: int,
        orientation_weight: float,
    ) -> tuple[list[float], bool, float, float, int]: ...
    def signed_distance(
        self, q: NDArray[np.float64], link: str, obstacle: Obstacle
    ) -> tuple[float, list[float], list[float], list[float], list[float]]: ...

@final
class HumanPrediction:
    def __new__(cls, means: NDArray[np.float64], covariances: NDArray[np.float64], joint_names: list[str]) -> HumanPrediction: ...

@final
class Planner:
    def __new__(
        cls,
        robot: Robot,
        timesteps: int,
        dt: float,
        lower: list[float],
        upper: list[float],
        velocity: list[float] | None,
        acceleration: list[float] | None,
        d_safe: float,
        collision_substeps: int,
        legibility: str,
        visibility_scale: str,
        sco: dict[str, float],
    ) -> Planner: ...
    def nominal(self, start: NDArray[np.float64], goal: NDArray[np.float64], obstacles_: list[Obstacle]) -> dict[str, Any]: ...
    def plan(
        self,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        human: HumanPrediction,
        nominal: NDArray[np.float64],
        target_object: tuple[float, float, float],
        candidate_goals: NDArray[np.float64],
        weights: dict[str, float | None],
        obstacles: list[Obstacle],
        initial: NDArray[np.float64] | None = None,
        start_velocity: NDArray[np.float64] | None = None,
        clearance: tuple[float, list[tuple[int, int, float]], float] | None = None,
    ) -> dict[str, Any]: ...
    def evaluate(
        self,
        trajectory: NDArray[np.float64],
        human: HumanPrediction,
        nominal: NDArray[np.float64],
        target_object: tuple[float, float, float],
        candidate_goals: NDArray[np.float64],
        weights: dict[str, float | None],
        obstacles: list[Obstacle],
        goal: NDArray[np.float64] | None = None,
    ) -> dict[str, float]: ...
