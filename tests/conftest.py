"""Shared fixtures: the reference robot descriptions beside the repository, when present; headless
rendering."""

import os
import threading
from pathlib import Path

# Offscreen rendering needs no display; set before any test module imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE = SHARED / "reference"


@pytest.fixture
def reference_dir():
    """The third-party robot descriptions, or a skip when this checkout has none beside it."""
    if not (REFERENCE / "tesseract" / "support" / "urdf").is_dir():
        pytest.skip(f"reference robot descriptions not found at {REFERENCE}")
    return REFERENCE


@pytest.fixture
def rng():
    return np.random.default_rng(0)


TAU = 2 * np.pi
Q_START = np.array([-0.72404, -0.34790, 2.83039, -2.54033, 1.33296, 2.75962, 0.85058])
Q_FAR = np.array([-0.39022, 1.75010, 0.84033, -0.22925, 2.85069, -1.41703, -0.35669])
Q_NEAR = np.array([0.04506, 1.02966, -0.05633, -1.80249, 0.14645, 0.34061, -0.12291])
#: The limits of the paper's runs: its start breaks the description's limits on a4 and a6.
PAPER_LIMITS = (np.full(7, -TAU), np.full(7, TAU))


def reaching_person(n_timesteps=20, dt=0.1):
    """A person reaching across the iiwa's path (robot base frame): the right palm moves to
    (0.49, 0.26, 0.13) in the first second and stays; the body follows the skeleton's offsets."""
    import comoto

    shoulder = np.array([0.83, 0.90, 0.77])
    palm_from, palm_to = np.array([0.66, 0.78, 0.18]), np.array([0.49, 0.26, 0.13])
    means = np.empty((n_timesteps, 11, 3))
    for t in range(n_timesteps):
        s = min(t * dt, 1.0)
        s = s * s * (3 - 2 * s)
        palm = palm_from + (palm_to - palm_from) * s
        neck = shoulder + [0.2, 0, 0]
        left = neck + [0.2, 0, 0]
        means[t] = [shoulder, shoulder + (palm - shoulder) * 0.5 + [0, 0, -0.1], palm + (shoulder - palm) * 0.1, palm,
                    neck, neck + [0, 0, 0.15], neck + [0, 0, -0.6], left, left + [0, 0, -0.3], left + [0, 0, -0.6], left + [0, 0, -0.7]]
    variance = 1.5e-3 * (1 + 2 * np.arange(n_timesteps) / n_timesteps)
    covariances = np.zeros((n_timesteps, 11, 3, 3))
    covariances[:, :, [0, 1, 2], [0, 1, 2]] = variance[:, None, None] * np.array([1.0, 1.2, 0.8])
    return comoto.HumanPrediction(np.arange(n_timesteps) * dt, means, covariances)


@pytest.fixture
def person():
    return reaching_person()


@pytest.fixture
def paper_planner():
    import comoto

    return comoto.Planner(comoto.Robot.iiwa14(), joint_limits=PAPER_LIMITS, velocity_limits=None)


DATA = SHARED / "data" / "luo_berenson_reaching"


@pytest.fixture
def recorded_dir():
    """The shared recorded reaching motions, or a skip when this checkout has none beside it."""
    if not (DATA / "trajectories").is_dir():
        pytest.skip(f"recorded motion data not found at {DATA}")
    return DATA / "trajectories"


def in_threads(f, n=2):
    """The results of ``f()`` called from ``n`` threads at once."""
    results = [None] * n

    def run(i):
        results[i] = f()

    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    return results
