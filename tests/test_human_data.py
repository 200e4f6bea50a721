"""Recorded motion: the validating loader, the fetcher, the synthetic generator against the
recorded statistics, still motions and the skeleton."""

import numpy as np
import pytest

import comoto
from comoto.human import DataError, Skeleton, fetch_recorded, load_recorded, synthetic


def write(path, rows):
    path.write_text("\n".join(",".join(str(v) for v in row) for row in rows) + "\n")


def arm_frames(n=150):
    """A plausible arm, hanging still."""
    frame = np.array([1.8, 1.3, 1.43, 1.75, 1.3, 1.07, 1.7, 1.25, 0.84, 1.68, 1.22, 0.79])
    return np.repeat(frame[None], n, axis=0)


def test_loader_reports_each_bad_file_and_keeps_the_good(tmp_path):
    write(tmp_path / "traj_1.csv", arm_frames())
    write(tmp_path / "traj_2.csv", arm_frames()[:, :11])
    rows = arm_frames().astype(object)
    rows[5, 3] = "abc"
    write(tmp_path / "traj_3.csv", rows)
    nan = arm_frames()
    nan[7, 2] = np.nan
    write(tmp_path / "traj_4.csv", nan)
    write(tmp_path / "traj_5.csv", arm_frames(50))
    squashed = arm_frames()
    squashed[:, 3:9] = np.tile(squashed[:, :3], 2) + 0.05  # elbow and wrist at the shoulder
    write(tmp_path / "traj_6.csv", squashed)
    jump = arm_frames()
    jump[40, 9] += 0.5  # the palm leaves for a frame: half a metre in 10 ms
    write(tmp_path / "traj_7.csv", jump)
    stretch = arm_frames()
    # Elbow, wrist and palm drift 30 cm from the shoulder and back, a centimetre a frame: no jump,
    # but the upper arm stretches.
    drift = np.concatenate([np.linspace(0, 0.3, 30), np.linspace(0.3, 0, 30)])[:, None] * [0.0, 0.0, 1.0]
    stretch[40:100, 3:12] += np.tile(drift, 3)
    write(tmp_path / "traj_8.csv", stretch)
    motions, problems = load_recorded(tmp_path)
    assert [m.name for m in motions] == ["traj_1"]
    reasons = {p.path.name: p.reason for p in problems}
    assert reasons["traj_2.csv"] == "line 1: 11 columns, expected 12"
    assert reasons["traj_3.csv"] == "line 6: a cell is not a number"
    assert reasons["traj_4.csv"] == "line 8: NaN or infinite value"
    assert reasons["traj_5.csv"] == "50 frames, fewer than 120"
    assert reasons["traj_6.csv"].startswith("not an anatomical arm: median shoulder-elbow length")
    assert reasons["traj_7.csv"] == "line 41: the right palm moves 0.500 m in one frame (more than 0.1 m: a tracking glitch)"
    assert reasons["traj_8.csv"].startswith("line 70: the shoulder-elbow length departs 0.28")
    with pytest.raises(DataError, match="7 unusable file"):
        load_recorded(tmp_path, on_error="raise")
    with pytest.raises(FileNotFoundError):
        load_recorded(tmp_path / "missing")


def test_loader_flags_the_known_defects(recorded_dir):
    motions, problems = load_recorded(recorded_dir)
    bad = {int(p.path.stem.split("_")[1]): p.reason for p in problems}
    known = {26, 27, 28, 30, *range(67, 103)}
    # The arms that are not anatomical, and the single-frame tracking glitches of the shoulder.
    glitches = {40, 54, 140, 174, 250, 256}
    assert set(bad) == {n for n in known if n % 2 == 0} | glitches
    assert all("tracking glitch" in bad[n] for n in glitches)
    assert len(motions) + len(problems) == 151
    assert all(120 <= m.n_frames for m in motions)


def test_fetcher_verifies_and_caches(recorded_dir, tmp_path):
    base = recorded_dir.resolve().as_uri()
    folder = fetch_recorded(data_home=tmp_path, base_url=base, trajectories=[120, 124])
    assert sorted(p.name for p in folder.iterdir()) == ["traj_120.csv", "traj_124.csv"]
    np.testing.assert_array_equal(load_recorded(folder / "traj_120.csv")[0][0].frames, load_recorded(recorded_dir / "traj_120.csv")[0][0].frames)
    # Cached: usable offline.
    assert fetch_recorded(data_home=tmp_path, base_url="file:///nowhere", trajectories=[120], download_if_missing=False) == folder
    with pytest.raises(OSError, match="not cached"):
        fetch_recorded(data_home=tmp_path, trajectories=[2], download_if_missing=False)
    # A file that does not match its checksum is refused and not kept.
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "traj_2.csv").write_text("1,2,3\n")
    with pytest.raises(OSError, match="SHA-256"):
        fetch_recorded(data_home=tmp_path, base_url=fake.as_uri(), trajectories=[2])
    assert not (folder / "traj_2.csv").exists()
    with pytest.raises(ValueError, match="not in the data set"):
        fetch_recorded(data_home=tmp_path, trajectories=[9999])


def statistics(motions):
    return {
        "segments": np.median([m.segment_lengths() for m in motions], axis=0),
        "duration": np.median([m.duration for m in motions]),
        "peak_speed": np.median([m.palm_speed().max() for m in motions]),
        "reach": np.median([np.linalg.norm(m.joints[-1, 3] - m.joints[0, 3]) for m in motions]),
        "end_speed": np.median([m.palm_speed()[-10:].mean() for m in motions]),
    }


def test_synthetic_reaches_match_the_recorded_statistics(recorded_dir):
    generated = synthetic(200, seed=0)
    recorded, _ = load_recorded(recorded_dir)
    g, r = statistics(generated), statistics(recorded)
    np.testing.assert_allclose(g["segments"], r["segments"], atol=0.01)
    assert abs(g["duration"] - r["duration"]) < 0.3
    assert abs(g["peak_speed"] - r["peak_speed"]) < 0.25
    assert abs(g["reach"] - r["reach"]) < 0.08
    assert g["end_speed"] < 0.05 and r["end_speed"] < 0.05
    durations = [m.duration for m in generated]
    assert 1.2 <= min(durations) and max(durations) <= 5.6


def test_synthetic_is_seeded_and_still_motions_hold_the_final_pose():
    a, b, c = synthetic(3, seed=1), synthetic(3, seed=1), synthetic(3, seed=2)
    np.testing.assert_array_equal(a[0].frames, b[0].frames)
    assert not np.array_equal(a[0].frames, c[0].frames)
    still = synthetic(3, kind="still", seed=1)
    assert all(m.kind == "still" and m.n_frames == 250 for m in still)
    np.testing.assert_array_equal(a[0].still(drift=False).frames, np.repeat(a[0].frames[-1:], 250, axis=0))
    # Held as a person holds a pose: from the final frame, drifting smoothly by millimetres to
    # centimetres, the same each time.
    np.testing.assert_array_equal(still[0].frames[0], a[0].frames[-1])
    np.testing.assert_array_equal(still[0].frames, a[0].still().frames)
    drift = np.linalg.norm(still[0].joints[-1] - still[0].joints[0], axis=1)
    assert np.all(drift > 1e-4) and np.all(drift < 0.05)
    assert np.abs(np.diff(still[0].frames, n=2, axis=0)).max() < 1e-3  # no jumps: smooth
    assert not np.array_equal(still[0].frames - still[0].frames[0], still[1].frames - still[1].frames[0])
    with pytest.raises(ValueError, match="kind"):
        synthetic(1, kind="run")


def test_skeleton_offsets_and_covariances():
    arm = np.array([[[0.0, 0, 1.4], [0, 0, 1.1], [0.1, 0, 0.9], [0.15, 0, 0.9]]])
    skeleton = Skeleton(world_offset=(-1.5, -0.4, 0.1))
    means = skeleton.extend_means(arm)[0]
    names = comoto.SKELETON_JOINTS
    at = {name: means[i] - np.array([-1.5, -0.4, 0.1]) for i, name in enumerate(names)}
    np.testing.assert_allclose(at["neck"], [0.2, 0, 1.4])
    np.testing.assert_allclose(at["head"], [0.2, 0, 1.55])
    np.testing.assert_allclose(at["torso"], [0.2, 0, 0.8])
    np.testing.assert_allclose(at["left_shoulder"], [0.4, 0, 1.4])
    np.testing.assert_allclose(at["left_palm"], [0.4, 0, 0.7])
    covariances = np.stack([np.eye(3) * (i + 1) for i in range(4)])[None]
    extended = skeleton.extend_covariances(covariances)
    assert extended.shape == (1, 11, 3, 3)
    np.testing.assert_array_equal(extended[0, 4:], np.repeat(covariances[0, :1], 7, axis=0))
    custom = Skeleton(offsets={**comoto.human.DEFAULT_OFFSETS, "neck": ("right_shoulder", (-0.2, 0.0, 0.0))})
    np.testing.assert_allclose(custom.extend_means(arm)[0, 4], [-0.2, 0, 1.4])


def test_a_motion_followed_by_another_is_continuous_and_becomes_the_other():
    from comoto.human import Motion

    t = np.arange(200)[:, None] / 100
    first = Motion("a", np.tile(np.hstack([t, 0 * t, 0 * t]), 4))
    second = Motion("b", np.tile(np.hstack([0 * t, t, 1.0 + 0 * t]), 4))
    changed = first.followed_by(second, at=100, resume=100, blend=30)
    assert changed.n_frames == 200 and changed.name == "a+b"
    np.testing.assert_array_equal(changed.frames[:100], first.frames[:100])
    # Where they meet, the motion goes on from the first's last frame; after the blend it is the second.
    np.testing.assert_array_equal(changed.frames[100], first.frames[99])
    np.testing.assert_array_equal(changed.frames[130:], second.frames[130:])
    steps = np.linalg.norm(np.diff(changed.frames[:, 9:], axis=0), axis=1)
    assert steps.max() < 0.1  # no jump: at most a few centimetres per frame while blending
    again = first.followed_by(second, at=200, resume=0, blend=50, hold=30)
    assert again.n_frames == 200 + 30 + 200
    np.testing.assert_array_equal(again.frames[200:231], np.repeat(first.frames[-1:], 31, axis=0))
    np.testing.assert_array_equal(again.frames[280:], second.frames[50:])
    with pytest.raises(ValueError, match="at"):
        first.followed_by(second, at=0, resume=0, blend=10)


def test_missing_data_is_a_file_not_found_error_that_calls_a_folder_a_folder(tmp_path):
    import comoto
    from comoto.human import load_recorded

    with pytest.raises(FileNotFoundError, match="does not exist") as missing:
        load_recorded(tmp_path / "nowhere")
    assert isinstance(missing.value, comoto.ComotoError)
    with pytest.raises(comoto.errors.MissingDataError, match=f"folder '{tmp_path}' holds no .csv files"):
        load_recorded(tmp_path)
