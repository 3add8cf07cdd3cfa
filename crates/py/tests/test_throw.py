"""Scene.throw is `catchbench throw`: the same seed gives throw.json's record and
trajectory.csv's, observations.csv's and gantry.csv's values (the CLI renders whole
frames with --out, Python only the tracker's windows: the same records and detections,
which the bench's roi_equivalence test checks, and this one too); frames=True gives
camera A's whole frames."""

import json
import math

import numpy as np

import catchbench as cb
from conftest import SCENE, read_csv

SEED = 5


def same(a, b):
    """Two values equal, NaN (an empty cell) equal to NaN."""
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


def check_columns(got, path):
    rows = read_csv(path)
    assert set(got) == set(rows[0]), (set(got), set(rows[0]))
    for name, values in got.items():
        want = [r[name] for r in rows]
        assert len(values) == len(want), name
        for i, (g, w) in enumerate(zip(values, want)):
            if name == "camera":
                assert g == w
            elif name == "detected":
                assert bool(g) == (w == "1"), (name, i)
            else:
                assert same(float(g), float(w) if w != "" else math.nan), (name, i, g, w)


def test_throw_gives_the_clis_files(cli, tmp_path):
    out = tmp_path / "throw"
    done = cli("throw", SCENE, "--seed", SEED, "--out", out)
    assert done.returncode == 0, done.stderr
    want = json.loads((out / "throw.json").read_text())
    t = cb.Scene.load(SCENE).throw(SEED)
    assert len(t.records) == 1
    got = t.records[0]
    for k, v in got.items():
        assert want[k] == v, k
    check_columns(t.trajectory, out / "trajectory.csv")
    check_columns(t.observations, out / "observations.csv")
    check_columns(t.gantry, out / "gantry.csv")
    assert t.frames == []


def scene_size(scene):
    """Camera A's (width, height) in pixels, from the resolved scene's text."""
    import tomllib

    intr = tomllib.loads(scene.to_toml())["cameras"]["a"]["intrinsics"]
    return intr["width_px"], intr["height_px"]


def test_frames_are_camera_as_whole_frames():
    scene = cb.Scene.load(SCENE)
    t = scene.throw(SEED, estimators=["paper", "ekf"], frames=True)
    assert [r["estimator"] for r in t.records] == ["paper", "ekf"]
    assert len(t.frames) == len(t.frame_times_s) > 0
    shapes = {f.shape for f in t.frames}
    assert len(shapes) == 1 and all(f.dtype == np.uint8 for f in t.frames)
    (h, w) = shapes.pop()
    assert (w, h) == scene_size(scene)
    # The detections lie on the sensor.
    u = t.observations["u_px"][t.observations["detected"]]
    v = t.observations["v_px"][t.observations["detected"]]
    assert len(u) > 0 and np.all((0 <= u) & (u < w) & (0 <= v) & (v < h))
