#!/usr/bin/env python3
"""OpenCV's figures for every lens model of `catchbench calibrate --model`, on corners
that the Rust test gives our solver too (run through tools/lens-compare).

1. assets/opencv-left/lens-models.json: on OpenCV's own corners of left01..09.jpg (those
   in opencv.json, made by tools/calib-compare), cv2.calibrateCameraExtended with the
   flags of each of our settings (`--model opencv` = flags 0; `--fix-k3` = CALIB_FIX_K3;
   `--fix-aspect` = CALIB_FIX_ASPECT_RATIO from fx = fy; `--zero-tangent` =
   CALIB_ZERO_TANGENT_DIST; `k1k2` = both of the last two with CALIB_FIX_K3; `rational`
   = CALIB_RATIONAL_MODEL): RMS, camera matrix, coefficients, the standard deviations of
   the intrinsics and the per-view RMS.
2. crates/recorded/tests/fisheye-synthetic.json: a Kannala-Brandt lens of more than 150
   degrees field of view (1280 x 960 px, f = 380 px: the image's width spans 187
   degrees), 20 views of a 12 x 9-corner board of 40 mm squares with corners up to about
   85 degrees off the axis, projected exactly (cv2.fisheye.projectPoints) plus Gaussian
   noise of 0.1 px (seed 28); the true lens, the noisy corners and
   cv2.fisheye.calibrate's fit of them (CALIB_RECOMPUTE_EXTRINSIC | CALIB_FIX_SKEW, from
   f = max(w, h) / pi at the centre: CALIB_USE_INTRINSIC_GUESS).

Board points follow catchbench's Board::object_points (row-major, the first inner
corner one square from the board's origin); a shift of the board's origin changes no
intrinsic.
"""

import json
import os

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLES = os.path.join(ROOT, "assets", "opencv-left")
FISHEYE_OUT = os.path.join(ROOT, "crates", "recorded", "tests", "fisheye-synthetic.json")

SETTINGS = [
    ("opencv", 0),
    ("opencv --fix-k3", cv2.CALIB_FIX_K3),
    ("opencv --fix-aspect", cv2.CALIB_FIX_ASPECT_RATIO),
    ("opencv --zero-tangent", cv2.CALIB_ZERO_TANGENT_DIST),
    ("k1k2", cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3),
    ("k1k2 --fix-aspect", cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3 | cv2.CALIB_FIX_ASPECT_RATIO),
    ("rational", cv2.CALIB_RATIONAL_MODEL),
]
CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)


def board_points(cols, rows, square):
    """Inner corners (cols x rows) as catchbench's Board::object_points."""
    return np.array([[(i % cols + 1) * square, (i // cols + 1) * square, 0.0]
                     for i in range(cols * rows)], np.float64)


def samples():
    g = json.load(open(os.path.join(SAMPLES, "opencv.json")))
    cols, rows = g["pattern_inner_corners"]
    obj = board_points(cols, rows, g["square_mm"] * 1e-3)
    size = tuple(g["image_size_px"])
    used = [i for i in g["images"] if i["found"]]
    imgs = [np.array(i["corners_px"], np.float64).reshape(-1, 1, 2).astype(np.float32) for i in used]
    objs = [obj.astype(np.float32)] * len(imgs)
    out = {"opencv_version": cv2.__version__, "images": [i["file"] for i in used], "settings": {}}
    for name, flags in SETTINGS:
        k0 = np.array([[1.0, 0, size[0] / 2], [0, 1.0, size[1] / 2], [0, 0, 1]])
        rms, k, d, _, _, sdi, _, per_view = cv2.calibrateCameraExtended(
            objs, imgs, size, k0, None, flags=flags, criteria=CRITERIA)
        n = 8 if flags & cv2.CALIB_RATIONAL_MODEL else 5
        sdi = sdi.ravel()
        out["settings"][name] = {
            "flags": int(flags),
            "rms_px": float(rms),
            "fx_px": float(k[0, 0]), "fy_px": float(k[1, 1]),
            "cx_px": float(k[0, 2]), "cy_px": float(k[1, 2]),
            "coefficients": [float(v) for v in d.ravel()[:n]],
            "sd_fx_px": float(sdi[0]), "sd_fy_px": float(sdi[1]),
            "sd_cx_px": float(sdi[2]), "sd_cy_px": float(sdi[3]),
            "sd_coefficients": [float(v) for v in sdi[4:4 + n]],
            "per_view_rms_px": [float(v) for v in per_view.ravel()],
        }
        print(f"{name:24s} RMS {rms:.4f} f ({k[0, 0]:.3f}, {k[1, 1]:.3f}) c ({k[0, 2]:.3f}, {k[1, 2]:.3f})")
    with open(os.path.join(SAMPLES, "lens-models.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


def rot(ax, ay, az):
    return cv2.Rodrigues(np.array([ax, ay, az], np.float64))[0]


def fisheye():
    w, h = 1280, 960
    f, c = 380.0, (641.3, 478.9)
    d = np.array([0.021, -0.0062, 0.0011, -0.00009])
    km = np.array([[f, 0, c[0]], [0, f, c[1]], [0, 0, 1.0]])
    cols, rows, square = 12, 9, 0.04
    obj = board_points(cols, rows, square)
    centre = obj.mean(0)
    rng = np.random.default_rng(28)
    views, tries = [], 0
    while len(views) < 20:
        tries += 1
        # A board turned up to 60 degrees, its centre up to 75 degrees off the axis.
        off = np.radians(rng.uniform(0, 75))
        az = rng.uniform(0, 2 * np.pi)
        dist = rng.uniform(0.25, 0.6)
        target = dist * np.array([np.sin(off) * np.cos(az), np.sin(off) * np.sin(az), np.cos(off)])
        r = rot(*rng.uniform(-1, 1, 3) * np.radians(60) / np.sqrt(3)) @ rot(0, 0, rng.uniform(0, 2 * np.pi))
        pc = (obj - centre) @ r.T + target
        theta = np.degrees(np.arctan2(np.hypot(pc[:, 0], pc[:, 1]), pc[:, 2]))
        if theta.max() > 87 or pc[:, 2].min() <= 0:
            continue
        # The board must face the camera (its normal towards the focal point).
        if (r[:, 2] @ target) > -0.2 * dist:
            continue
        rvec = cv2.Rodrigues(r)[0]
        tvec = (target - r @ centre).reshape(3, 1)
        uv, _ = cv2.fisheye.projectPoints(obj.reshape(-1, 1, 3), rvec, tvec, km, d)
        uv = uv.reshape(-1, 2)
        if uv.min() < 5 or uv[:, 0].max() > w - 6 or uv[:, 1].max() > h - 6:
            continue
        views.append((uv + rng.normal(0, 0.1, uv.shape), float(theta.max())))
    objs = [obj.reshape(1, -1, 3).astype(np.float64)] * len(views)
    imgs = [v[0].reshape(1, -1, 2).astype(np.float64) for v in views]
    # OpenCV 5.1's own start (no intrinsic guess) finds no usable point here; given the
    # start that cv::fisheye documents and catchbench takes (f = max(w, h) / pi at the
    # image centre, k = 0), it converges.
    f0 = max(w, h) / np.pi
    k0 = np.array([[f0, 0, w / 2 - 0.5], [0, f0, h / 2 - 0.5], [0, 0, 1.0]])
    flags = (cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_FIX_SKEW
             | cv2.fisheye.CALIB_USE_INTRINSIC_GUESS)
    rms, k, dd, _, _ = cv2.fisheye.calibrate(objs, imgs, (w, h), k0, np.zeros(4), flags=flags,
                                             criteria=CRITERIA)
    out = {
        "opencv_version": cv2.__version__,
        "image_size_px": [w, h],
        "board_inner_corners": [cols, rows],
        "square_m": square,
        "noise_px": 0.1,
        "truth": {"fx_px": f, "fy_px": f, "cx_px": c[0], "cy_px": c[1],
                  "coefficients": d.tolist()},
        "max_angle_deg": max(v[1] for v in views),
        "views": [v[0].tolist() for v in views],
        "opencv": {"flags": int(flags), "rms_px": float(rms),
                   "fx_px": float(k[0, 0]), "fy_px": float(k[1, 1]),
                   "cx_px": float(k[0, 2]), "cy_px": float(k[1, 2]),
                   "coefficients": [float(v) for v in dd.ravel()]},
    }
    with open(FISHEYE_OUT, "w") as fh:
        json.dump(out, fh)
        fh.write("\n")
    print(f"fisheye: {len(views)} views ({tries} drawn), corners up to {out['max_angle_deg']:.1f} deg; "
          f"OpenCV RMS {rms:.4f} f ({k[0, 0]:.3f}, {k[1, 1]:.3f}) D {dd.ravel()}")


if __name__ == "__main__":
    samples()
    fisheye()
