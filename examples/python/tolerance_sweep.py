"""The catch rate against the gripper's tolerance, each estimator under the re-planning
gantry, with 95 % Wilson intervals, plotted with matplotlib (pip install matplotlib).

    python examples/python/tolerance_sweep.py [THROWS] [OUT.png]

One study: every estimator on the same throws at every tolerance (a sweep), so the
curves differ by the estimators and the tolerance alone.
"""

import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import catchbench as cb

TOLERANCES_M = [0.010, 0.015, 0.020, 0.025, 0.030, 0.040]
ESTIMATORS = ["paper", "lsq", "ekf"]


def wilson(k, n, z=1.96):
    """The 95 % Wilson interval of k successes in n trials."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


def main():
    throws = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    out = sys.argv[2] if len(sys.argv) > 2 else "tolerance_sweep.png"
    scene = cb.Scene.load("scenes/paper-device-a.toml", set={"gantry.policy": "replan"})
    table = cb.study(
        scene,
        throws=throws,
        seed=1,
        estimators=ESTIMATORS,
        sweep={"gantry.gripper_tolerance_m": TOLERANCES_M},
        progress=True,
    ).to_pandas()
    rates = table.groupby(["estimator", "gantry.gripper_tolerance_m"]).caught.agg(["sum", "count"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in ESTIMATORS:
        r = rates.loc[name]
        tol_mm = [1e3 * t for t in r.index]
        rate = r["sum"] / r["count"]
        lo, hi = zip(*(wilson(k, n) for k, n in zip(r["sum"], r["count"])))
        ax.plot(tol_mm, 100 * rate, marker="o", label=name)
        ax.fill_between(tol_mm, [100 * x for x in lo], [100 * x for x in hi], alpha=0.2)
        print(name, ", ".join(f"{t:.0f} mm: {100 * p:.1f} %" for t, p in zip(tol_mm, rate)))
    ax.set_xlabel("gripper tolerance, mm")
    ax.set_ylabel("caught, % (95 % Wilson interval)")
    ax.set_title(f"{throws} throws a point, re-planning gantry")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print("wrote", out)


if __name__ == "__main__":
    main()
