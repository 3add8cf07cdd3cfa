"""Reads catchbench's Rerun recording of a throw with Rerun's own reader (the Rerun
Python SDK's RrdReader, of the version catchbench links) and checks it against the
files `catchbench throw --out --frames` wrote for the same throw:

- the ball at every physics step (trajectory.csv), the gripper every 1 ms (gantry.csv);
- camera A's, B's and the triggered shot's frames, one image per observation row (camera
  A's the very pixels of frames/a_NNNN.png), and their detected centres
  (observations.csv);
- the prediction over time: the last estimate that had arrived by the deadline is the
  record's prediction (throw.json), to the last bit;
- the verdict line says what throw.json says.

Usage: check-rerun.py FILE.rrd OUT_DIR. Prints what it checked; exits 1 on a mismatch.
"""

import csv
import json
import sys

import pyarrow as pa
from PIL import Image
from rerun.experimental import RrdReader


def read_recording(path):
    """entity path -> list of (time in s or None for static, {component: value})."""
    data = {}
    for chunk in RrdReader(path).stream().collect().stream():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "sim_time" in names:
            times = [t * 1e-9 for t in batch.column("sim_time").cast(pa.int64()).to_pylist()]
        else:
            times = [None] * batch.num_rows
        cols = {n: batch.column(n).to_pylist() for n in names if ":" in n}
        rows = data.setdefault(chunk.entity_path, [])
        for i in range(batch.num_rows):
            rows.append((times[i], {n: c[i] for n, c in cols.items()}))
    for rows in data.values():
        rows.sort(key=lambda r: -1.0 if r[0] is None else r[0])
    return data


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def close(a, b, tol):
    return abs(a - b) <= tol * max(1.0, abs(b))


def main():
    rrd, out = sys.argv[1], sys.argv[2]
    rec = read_recording(rrd)
    throw = json.load(open(f"{out}/throw.json"))
    est = throw["estimator"]
    for entity in [
        "/world/trajectory/true",
        "/world/ball",
        "/world/gripper",
        "/world/gripper_path",
        "/world/workspace",
        "/world/estimated",
        "/camera_a/image",
        "/camera_a/detection",
        "/camera_a/truth",
        f"/prediction/{est}/y",
        f"/prediction/{est}/z",
        "/verdict",
    ]:
        check(entity in rec, f"{entity} is in the recording")
    if failures:
        return

    traj = rows_of(f"{out}/trajectory.csv")
    ball = rec["/world/ball"]
    check(len(ball) == len(traj), f"world/ball: {len(ball)} positions, trajectory.csv {len(traj)} rows")
    worst = max(
        max(abs(p - float(r[k])) for p, k in zip(b[1]["Points3D:positions"][0], ["x_m", "y_m", "z_m"]))
        for b, r in zip(ball, traj)
    )
    check(worst < 1e-6, f"world/ball: positions within {worst:.2e} m of trajectory.csv (f32)")
    check(
        all(close(b[0], float(r["t_s"]), 1e-9) for b, r in zip(ball, traj)),
        "world/ball: at trajectory.csv's times",
    )
    gantry = rows_of(f"{out}/gantry.csv")
    check(len(rec["/world/gripper"]) == len(gantry), f"world/gripper: {len(gantry)} states, as gantry.csv")

    obs = rows_of(f"{out}/observations.csv")
    for cam, entity in [("a", "camera_a"), ("b", "camera_b"), ("a_shot", "camera_a_shot")]:
        want = [r for r in obs if r["camera"] == cam]
        images = rec.get(f"/{entity}/image", [])
        check(len(images) == len(want), f"{entity}/image: {len(images)} frames, observations.csv {len(want)} rows")
        detected = [r for r in want if r["detected"] == "1"]
        found = rec.get(f"/{entity}/detection", [])
        check(len(found) == len(detected), f"{entity}/detection: {len(found)}, observations.csv {len(detected)}")
    # Camera A's frames are whole, so its pixel coordinates are the sensor's.
    a = [r for r in obs if r["camera"] == "a" and r["detected"] == "1"]
    dets = rec["/camera_a/detection"]
    worst = max(
        max(abs(d[1]["Points2D:positions"][0][0] - float(r["u_px"])), abs(d[1]["Points2D:positions"][0][1] - float(r["v_px"])))
        for d, r in zip(dets, a)
    )
    check(worst < 1e-3, f"camera_a/detection: within {worst:.1e} px of observations.csv")
    check(all(close(d[0], float(r["t_s"]), 1e-9) for d, r in zip(dets, a)), "camera_a/detection: at the frames' times")
    # Camera A's images are the very pixels of throw --frames' PNGs.
    images = rec["/camera_a/image"]
    same = 0
    for k, (_, cols) in enumerate(images):
        buf = bytes(cols["Image:buffer"][0])
        png = Image.open(f"{out}/frames/a_{k:04}.png")
        same += png.mode == "L" and png.size == (752, 480) and png.tobytes() == buf
    check(same == len(images), f"camera_a/image: {same} of {len(images)} frames equal frames/a_NNNN.png pixel for pixel")

    deadline = throw["command_time_s"]
    pred = throw["pass_pred_m"]
    for axis, k in [("y", 1), ("z", 2)]:
        series = [r for r in rec[f"/prediction/{est}/{axis}"] if r[0] <= deadline + 1e-12]
        last = series[-1][1]["Scalars:scalars"][0] if series else None
        check(
            pred is not None and last == pred[k],
            f"prediction/{est}/{axis}: the last estimate by the deadline, {last}, is throw.json's {pred and pred[k]}",
        )
        lo = rec.get(f"/prediction/{est}/{axis}_minus_sigma", [])
        hi = rec.get(f"/prediction/{est}/{axis}_plus_sigma", [])
        band = all(
            l[1]["Scalars:scalars"][0] <= v[1]["Scalars:scalars"][0] <= h[1]["Scalars:scalars"][0]
            for l, v, h in zip(lo, rec[f"/prediction/{est}/{axis}"], hi)
        )
        check(len(lo) == len(hi) > 0 and band, f"prediction/{est}/{axis}: inside its 1-sigma band at all {len(lo)} estimates")

    text = rec["/verdict"][0][1]["TextLog:text"][0]
    word = "caught" if throw["caught"] else "missed"
    check(text.startswith(f"{est}: {word}"), f"verdict: `{text}`")


main()
if failures:
    print(f"{len(failures)} checks failed")
    sys.exit(1)
print("all checks passed")
