"""Your own estimator in catchbench's closed loop: a least-squares fit in numpy, set
against the built-in `lsq` on the same throws.

    python examples/python/own_estimator.py [THROWS]

The model (simpler than `lsq`'s 3-D drag with fitted lift and side acceleration): from
the launch point W at the launch time (anchored on the first barrier, as `lsq` anchors
it), the ball flies with the paper's 1-D drag along X (eq. 3: x(t) = W_x + ln(1 + c v_x t)
/ c, c = k/m) and without drag across it (y linear, z under gravity). The launch velocity
(v_x, v_y, v_z) is fitted by Gauss-Newton to the pixel detections, projected through the
calibrated camera, with the barrier speed as a prior on v_x.
"""

import sys
from pathlib import Path

import numpy as np

import catchbench as cb

PIXEL_SIGMA_PX = 0.5  # the detections' scatter the fit assumes, px
ITERATIONS = 8


class NumpyLsq:
    name = "numpy_lsq"
    # Like lsq: the re-planning gantry may move on the barrier speed before the first fit.
    moves_on_nominal_first = True

    def predict(self, m):
        if m.v0_m_s is None or len(m) < 3:
            return None
        g, cam = m.geometry, m.camera
        c = g.k_over_m
        w = np.array(g.launch_point_m)
        t0 = m.anchored_launch_s()
        vx0 = g.launch_vx(m.v0_m_s)
        det = m.detections
        tau = det[:, 0] - t0

        def position(v, t):
            x = w[0] + np.log1p(c * v[0] * t) / c
            y = w[1] + v[1] * t
            z = w[2] + v[2] * t - 0.5 * g.gravity_m_s2 * t**2
            return np.stack([x, y, z], axis=-1)

        def residuals(v):
            pix = np.array([cam.project(p) for p in position(v, tau)])
            r = ((pix - det[:, 1:]) / PIXEL_SIGMA_PX).ravel()
            return np.append(r, (v[0] - vx0) / g.v0_sigma_m_s)

        v = np.array([vx0, 0.0, 0.0])
        for _ in range(ITERATIONS):
            r = residuals(v)
            jac = np.empty((r.size, 3))
            for k in range(3):
                dv = np.zeros(3)
                dv[k] = 1e-6
                jac[:, k] = (residuals(v + dv) - r) / 1e-6
            step = np.linalg.lstsq(jac, -r, rcond=None)[0]
            v = v + step
            if np.max(np.abs(step)) < 1e-9:
                break
        # The crossing of the gripper plane x = x_g (eq. 3 solved for t).
        t_g = np.expm1(c * (g.gripper_plane_x_m - w[0])) / (c * v[0])
        if not np.isfinite(t_g) or t_g <= 0:
            return None
        p = position(v, t_g)
        return cb.Prediction(float(p[1]), float(p[2]), float(t0 + t_g))


def main():
    throws = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    scene = cb.Scene.load(Path(__file__).parents[2] / "scenes" / "paper-device-a.toml")
    table = cb.study(
        scene, throws, seed=1, estimators=["lsq", NumpyLsq()],
        sweep={"gantry.policy": ["paper", "replan"]}, progress=True,
    )
    df = table.to_pandas()
    df["err_mm"] = 1e3 * np.hypot(df.err_y_m, df.err_z_m)
    print(df.groupby(["gantry.policy", "estimator"]).agg(
        caught=("caught", "mean"), median_err_mm=("err_mm", "median")))


if __name__ == "__main__":
    main()
