#!/usr/bin/env python3
"""Writes crates/camera/tests/lens-golden.txt: points projected by cv2.projectPoints
(OpenCV's default model, the rational model, the rational model with the thin prism) and
cv2.fisheye.projectPoints (Kannala-Brandt), for crates/camera/tests/lens_golden.rs.

Each data line: model name, then the camera matrix's fx fy cx cy, the coefficients in
OpenCV's order, then per point `x y z u v` (the camera-frame point and OpenCV's pixel).
Numbers are written with repr (round-trip exact). The points are drawn from a fixed seed
in front of the camera, up to 60 degrees off the axis for the pinhole models and 85 for
the fisheye (cv2.fisheye takes the angle as atan(r), which folds rays past 90 degrees).
"""

import os

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "crates", "camera", "tests", "lens-golden.txt")
K = (520.3, 515.7, 321.1, 243.9)
MODELS = [
    ("opencv", [-0.28, 0.09, 1.2e-3, -7e-4, -0.015]),
    ("rational", [0.35, -0.12, 8e-4, -3e-4, 0.02, 0.62, -0.08, 0.03]),
    ("thin_prism", [-0.2, 0.05, 1e-3, -5e-4, 0.004, 0.1, 0.01, 0.002,
                    2e-3, -1e-3, 1.5e-3, 5e-4]),
    ("fisheye", [-0.013, 0.0021, -0.0004, 3e-5]),
]
POINTS = 40


def points(rng, max_deg):
    theta = np.radians(rng.uniform(0.0, max_deg, POINTS))
    phi = rng.uniform(0.0, 2 * np.pi, POINTS)
    depth = rng.uniform(0.5, 5.0, POINTS)
    d = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    return d * depth[:, None]


def main():
    rng = np.random.default_rng(28)
    fx, fy, cx, cy = K
    km = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])
    lines = ["# cv2 " + cv2.__version__ + ": model fx fy cx cy coefficients..., then x y z u v per point"]
    zero = np.zeros(3)
    for name, coeffs in MODELS:
        d = np.array(coeffs, dtype=np.float64)
        if name == "fisheye":
            p = points(rng, 85.0)
            uv, _ = cv2.fisheye.projectPoints(p.reshape(-1, 1, 3), zero, zero, km, d)
        else:
            p = points(rng, 60.0)
            uv, _ = cv2.projectPoints(p, zero, zero, km, d)
        uv = uv.reshape(-1, 2)
        head = [name] + [repr(float(v)) for v in K] + [repr(float(c)) for c in coeffs]
        lines.append(" ".join(head))
        for q, w in zip(p, uv):
            lines.append("  " + " ".join(repr(float(v)) for v in list(q) + list(w)))
    with open(OUT, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
