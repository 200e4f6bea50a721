"""Recorded reaching motions (the data set of Luo, Hayne and Berenson that CoMOTO used): a
validating loader, and a fetcher in the manner of scikit-learn's that downloads the public files
into a local cache once and verifies their checksums."""

import hashlib
import os
import re
import shutil
import tempfile
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ComotoError, MissingDataError
from ._motion import ARM_JOINTS, Motion

#: Where the data set is published: the trajectories folder of its source repository at the
#: commit CoMOTO used.
BASE_URL = ("https://raw.githubusercontent.com/WPI-ARC/unsupervised_online_reaching_prediction/"
            "f25fdba0a6e5706d1ff501f52c5cabe339f9585c/scripts/csvFiles/otherTraj/")
_CHECKSUMS = Path(__file__).parent / "data" / "luo_berenson_sha256.txt"

#: Plausible ranges of the median shoulder-elbow, elbow-wrist and wrist-palm lengths (m).
SEGMENT_RANGES = ((0.25, 0.50), (0.15, 0.35), (0.02, 0.12))
#: Fewest frames a usable motion has: the one-second observation and some future.
MIN_FRAMES = 120
#: Largest step of any joint between two frames (m): 10 m/s at 100 Hz, twice a fast hand. On the
#: shared recordings the largest step is 1.1 cm in the median file and 3.6 cm at the 90th
#: percentile; six files hold single-frame tracking glitches of 15 to 25 cm.
MAX_STEP_M = 0.10
#: Largest departure of a limb from its median length within a motion (m): the rigid arm allows
#: tracking noise only. On the shared recordings it is at most 9.8, 5.8 and 5.0 cm (shoulder-elbow,
#: elbow-wrist, wrist-palm).
LIMB_TOLERANCE_M = 0.15


class DataError(ComotoError, ValueError):
    """Recorded data that cannot be used; ``problems`` lists each file and why."""

    def __init__(self, problems):
        self.problems = list(problems)
        lines = "\n".join(f"  {p.path}: {p.reason}" for p in self.problems)
        super().__init__(f"{len(self.problems)} unusable file(s):\n{lines}")


@dataclass(frozen=True)
class Problem:
    """A recorded file that was not loaded, and why."""

    path: Path
    reason: str


def _check(path, min_frames):
    """The motion in ``path``, or the reason it is unusable."""
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != 12:
            return f"line {number}: {len(cells)} columns, expected 12"
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            return f"line {number}: a cell is not a number"
    frames = np.array(rows, dtype=float).reshape(-1, 12)
    if not np.all(np.isfinite(frames)):
        row = int(np.argwhere(~np.isfinite(frames))[0, 0]) + 1
        return f"line {row}: NaN or infinite value"
    if len(frames) < min_frames:
        return f"{len(frames)} frames, fewer than {min_frames}"
    motion = Motion(path.stem, frames)
    names = ("shoulder-elbow", "elbow-wrist", "wrist-palm")
    for (low, high), length, name in zip(SEGMENT_RANGES, motion.segment_lengths(), names):
        if not low <= length <= high:
            return f"not an anatomical arm: median {name} length {length:.3f} m outside [{low}, {high}]"
    steps = np.linalg.norm(np.diff(motion.joints, axis=0), axis=2)  # (frames - 1, joints)
    if steps.max() > MAX_STEP_M:
        frame, joint = np.unravel_index(np.argmax(steps), steps.shape)
        return (f"line {frame + 2}: the {ARM_JOINTS[joint].replace('_', ' ')} moves {steps.max():.3f} m in one frame "
                f"(more than {MAX_STEP_M} m: a tracking glitch)")
    lengths = np.linalg.norm(np.diff(motion.joints, axis=1), axis=2)  # (frames, segments)
    departure = np.abs(lengths - np.median(lengths, axis=0))
    if departure.max() > LIMB_TOLERANCE_M:
        frame, segment = np.unravel_index(np.argmax(departure), departure.shape)
        return f"line {frame + 1}: the {names[segment]} length departs {departure.max():.3f} m from its median (more than {LIMB_TOLERANCE_M} m)"
    return motion


def _trajectory_number(path):
    match = re.search(r"(\d+)", path.stem)
    return int(match.group(1)) if match else -1


def load_recorded(path, on_error="skip", min_frames=MIN_FRAMES):
    """Load every ``*.csv`` motion in folder ``path`` (or the one file ``path``).

    Each file is validated: 12 numeric columns, no NaN, at least ``min_frames`` frames, segment
    lengths of a human arm, no joint jumping more than :data:`MAX_STEP_M` between frames and no
    limb departing more than :data:`LIMB_TOLERANCE_M` from its median length. Returns ``(motions, problems)``, sorted by trajectory number;
    with ``on_error="raise"`` a :class:`DataError` lists every problem instead.
    """
    if on_error not in ("skip", "raise"):
        raise ValueError(f"on_error: expected 'skip' or 'raise', got {on_error!r}")
    path = Path(path)
    if not path.exists():
        raise MissingDataError(f"recorded data: '{path}' does not exist")
    files = sorted(path.glob("*.csv"), key=_trajectory_number) if path.is_dir() else [path]
    if not files:
        raise MissingDataError(f"recorded data: folder '{path}' holds no .csv files")
    motions, problems = [], []
    for file in files:
        try:
            result = _check(file, min_frames)
        except (OSError, UnicodeDecodeError) as error:
            result = f"unreadable ({error})"
        if isinstance(result, Motion):
            motions.append(result)
        else:
            problems.append(Problem(file, result))
    if problems and on_error == "raise":
        raise DataError(problems)
    return motions, problems


def get_data_home(data_home=None):
    """The cache folder: ``data_home``, else ``$COMOTO_DATA``, else ``~/comoto_data``."""
    return Path(data_home or os.environ.get("COMOTO_DATA") or Path.home() / "comoto_data").expanduser()


def _checksums():
    pairs = (line.split() for line in _CHECKSUMS.read_text().splitlines() if line.strip())
    return {Path(name).name: digest for digest, name in pairs}


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def fetch_recorded(data_home=None, base_url=BASE_URL, trajectories=None, download_if_missing=True):
    """The recorded data set, downloaded on first use into ``<data_home>/luo_berenson_reaching``.

    Every file is checked against its published SHA-256 (a mismatch is refused and not kept).
    ``trajectories`` selects files by number (all 300 by default); ``base_url`` may be any URL
    urllib reads, a ``file://`` folder included. Returns the folder, for :func:`load_recorded`.
    """
    folder = get_data_home(data_home) / "luo_berenson_reaching"
    checksums = _checksums()
    names = sorted(checksums, key=lambda n: _trajectory_number(Path(n)))
    if trajectories is not None:
        wanted = {f"traj_{int(n)}.csv" for n in trajectories}
        unknown = wanted - set(checksums)
        if unknown:
            raise ValueError(f"trajectories: not in the data set: {', '.join(sorted(unknown))}")
        names = [n for n in names if n in wanted]
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        target = folder / name
        if target.is_file() and _sha256(target) == checksums[name]:
            continue
        if not download_if_missing:
            raise OSError(f"recorded data: '{target}' is not cached and download_if_missing is False")
        url = base_url.rstrip("/") + "/" + name
        with tempfile.NamedTemporaryFile(dir=folder, delete=False) as tmp:
            try:
                with urllib.request.urlopen(url, timeout=60) as response:
                    shutil.copyfileobj(response, tmp)
            except OSError as error:
                os.unlink(tmp.name)
                raise OSError(f"recorded data: cannot download {url}: {error}") from error
        if _sha256(Path(tmp.name)) != checksums[name]:
            os.unlink(tmp.name)
            raise OSError(f"recorded data: {url} does not match its published SHA-256")
        os.replace(tmp.name, target)
    return folder
