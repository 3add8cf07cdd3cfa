#!/usr/bin/env python3
"""OpenCV's figures for the sample photographs in assets/opencv-left/ (run through
tools/calib-compare, which keeps OpenCV in a venv).

For left01.jpg ... left09.jpg (OpenCV's own samples: 640 x 480, 9 x 6 inner corners,
25 mm squares as in OpenCV's left_intrinsics.yml) it runs the textbook OpenCV procedure:
findChessboardCorners (default flags), cornerSubPix (11 x 11 window, 30 iterations or
0.001 px), calibrateCamera. calibrateCamera runs twice: with its defaults (fx and fy
free), and with CALIB_FIX_ASPECT_RATIO from fx = fy, which is our camera model (square
pixels, zero skew, k1 k2 p1 p2 k3); the Rust test compares with the latter.

Writes, into assets/opencv-left/:
- opencv.json: per image whether the board was found and its corners (OpenCV's order),
  both calibrations (f, c, distortion, RMS) and the OpenCV version;
- opencv_camera.yml: the fixed-aspect calibration as cv2.FileStorage writes it
  (camera_matrix, distortion_coefficients, image_width, image_height), the file the
  Rust reader must take;
- ros_camera.yaml: the same camera in ROS's camera_info layout (as
  camera_calibration_parsers writes it: plumb_bob, identity rectification, projection
  = [K | 0]).

If assets/opencv-left/catchbench_camera.yml exists (our writer's output:
`catchbench calibrate scenes/paper-device-a.toml --images assets/opencv-left --board 9x6
--square-mm 25 --out assets/opencv-left/catchbench_camera.yml`), what cv2.FileStorage
reads from it goes into opencv.json as "catchbench_camera_yml_read_by_opencv".

With --read FILE it instead opens FILE with cv2.FileStorage and prints what OpenCV
reads from it (a check that our writer's output is OpenCV's format).
"""

import argparse
import glob
import json
import os
import sys

import cv2
import numpy as np

PATTERN = (9, 6)
SQUARE_MM = 25.0
SUBPIX = dict(winSize=(11, 11), zeroZone=(-1, -1),
              criteria=(cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001))


def calibrate(obj, img, size, fix_aspect):
    k0 = np.array([[1.0, 0, size[0] / 2], [0, 1.0, size[1] / 2], [0, 0, 1]])
    flags = cv2.CALIB_FIX_ASPECT_RATIO if fix_aspect else 0
    rms, k, d, _, _ = cv2.calibrateCamera(obj, img, size, k0, None, flags=flags)
    d = d.ravel()
    return {
        "rms_px": float(rms),
        "fx_px": float(k[0, 0]),
        "fy_px": float(k[1, 1]),
        "cx_px": float(k[0, 2]),
        "cy_px": float(k[1, 2]),
        "k1": float(d[0]), "k2": float(d[1]), "p1": float(d[2]), "p2": float(d[3]),
        "k3": float(d[4]),
    }, k, d


def write_ros(path, k, d, size):
    mat = lambda a: ", ".join(repr(float(x)) for x in np.asarray(a).ravel())
    p = np.hstack([k, np.zeros((3, 1))])
    with open(path, "w") as f:
        f.write(f"image_width: {size[0]}\nimage_height: {size[1]}\n")
        f.write("camera_name: opencv_left\n")
        f.write(f"camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{mat(k)}]\n")
        f.write("distortion_model: plumb_bob\n")
        f.write(f"distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [{mat(d)}]\n")
        f.write(f"rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [{mat(np.eye(3))}]\n")
        f.write(f"projection_matrix:\n  rows: 3\n  cols: 4\n  data: [{mat(p)}]\n")


def read_with_opencv(path):
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
    if not fs.isOpened():
        sys.exit(f"{path}: cv2.FileStorage cannot open it")
    k = fs.getNode("camera_matrix").mat()
    d = fs.getNode("distortion_coefficients").mat()
    w = fs.getNode("image_width").real()
    h = fs.getNode("image_height").real()
    if k is None or d is None:
        sys.exit(f"{path}: no camera_matrix or distortion_coefficients matrix")
    return {"camera_matrix": k.ravel().tolist(), "distortion_coefficients": d.ravel().tolist(),
            "image_width": w, "image_height": h}


def read(path):
    print(json.dumps(read_with_opencv(path), indent=1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--read", help="print what cv2.FileStorage reads from this file")
    ap.add_argument("--dir", default=os.path.join(os.path.dirname(__file__), "..", "assets", "opencv-left"))
    a = ap.parse_args()
    if a.read:
        return read(a.read)
    files = sorted(glob.glob(os.path.join(a.dir, "left0[1-9].jpg")))
    if len(files) != 9:
        sys.exit(f"expected left01.jpg ... left09.jpg in {a.dir}, found {len(files)}")
    obj = np.zeros((PATTERN[0] * PATTERN[1], 3), np.float32)
    obj[:, :2] = np.mgrid[0:PATTERN[0], 0:PATTERN[1]].T.reshape(-1, 2) * SQUARE_MM
    images, objs, pts, size = [], [], [], None
    for f in files:
        g = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        size = (g.shape[1], g.shape[0])
        ok, c = cv2.findChessboardCorners(g, PATTERN)
        entry = {"file": os.path.basename(f), "found": bool(ok)}
        if ok:
            c = cv2.cornerSubPix(g, c, **SUBPIX)
            entry["corners_px"] = c.reshape(-1, 2).tolist()
            objs.append(obj)
            pts.append(c)
        images.append(entry)
    fixed, k, d = calibrate(objs, pts, size, True)
    free, _, _ = calibrate(objs, pts, size, False)
    ours = os.path.join(a.dir, "catchbench_camera.yml")
    out = {
        "opencv_version": cv2.__version__,
        "pattern_inner_corners": list(PATTERN),
        "square_mm": SQUARE_MM,
        "image_size_px": list(size),
        "images": images,
        "calibration_fixed_aspect": fixed,
        "calibration_default": free,
    }
    if os.path.exists(ours):
        out["catchbench_camera_yml_read_by_opencv"] = read_with_opencv(ours)
    with open(os.path.join(a.dir, "opencv.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    fs = cv2.FileStorage(os.path.join(a.dir, "opencv_camera.yml"), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", size[0])
    fs.write("image_height", size[1])
    fs.write("camera_matrix", k)
    fs.write("distortion_coefficients", d.reshape(-1, 1))
    fs.release()
    write_ros(os.path.join(a.dir, "ros_camera.yaml"), k, d, size)
    found = sum(e["found"] for e in images)
    print(f"OpenCV {cv2.__version__}: {found} of {len(images)} boards; fixed aspect: "
          f"f = {fixed['fx_px']:.3f} px, c = ({fixed['cx_px']:.3f}, {fixed['cy_px']:.3f}), "
          f"k1 = {fixed['k1']:.4f}, RMS {fixed['rms_px']:.4f} px; default: "
          f"f = ({free['fx_px']:.3f}, {free['fy_px']:.3f}), RMS {free['rms_px']:.4f} px")


if __name__ == "__main__":
    main()
