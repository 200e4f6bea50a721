"""Human motion: recorded and synthetic right-arm reaches, the CoMOTO skeleton, the two-layer
Gaussian-mixture predictor of the paper, the window predictor that works from any moment, and the
constant-position and constant-velocity references they must beat. Units: metres, seconds; recorded motion is 100 Hz."""

from ._evaluation import REACH_SPEED, evaluate_predictor, reach_end
from ._gmr import gmr
from ._motion import ARM_JOINTS, RATE_HZ, STILL_FRAMES, Motion
from ._predictor import ReachPredictor
from ._reference import ConstantPosition, ConstantVelocity
from ._recorded import BASE_URL, DataError, Problem, fetch_recorded, get_data_home, load_recorded
from ._skeleton import DEFAULT_OFFSETS, Skeleton
from ._synthetic import synthetic
from ._window import WindowPredictor

__all__ = [
    "ARM_JOINTS", "RATE_HZ", "STILL_FRAMES", "Motion", "ReachPredictor", "WindowPredictor", "ConstantPosition", "ConstantVelocity", "gmr", "BASE_URL", "DataError", "Problem",
    "fetch_recorded", "get_data_home", "load_recorded", "DEFAULT_OFFSETS", "Skeleton", "synthetic", "evaluate_predictor",
    "reach_end", "REACH_SPEED",
]
