"""What a Python estimator costs in the closed loop, per call and per throw.

    python examples/python/estimator_overhead.py [THROWS] [REPEATS]

Two studies of the same throws under re-planning (a prediction at every detection), each
with two estimators, so each has the same two gantry lanes and renders the same frames:
`ekf` with the built-in `paper`, and `ekf` with a Python estimator that hands each call to
the built-in `paper` (`catchbench.Builtin`; its rows equal paper's, so its gripper and
frames do too). The difference in time is the Python side of the calls: taking the GIL,
building the measurements object, the method call, reading the prediction back. Each
study runs REPEATS times, the fastest counts. Single-threaded, batch 16 (the CLI's).
"""

import sys
import time
from pathlib import Path

import catchbench as cb


class Through:
    name = "py_paper"

    def __init__(self, scene):
        self.inner = cb.Builtin("paper", scene)
        self.calls = 0

    def predict(self, m):
        self.calls += 1
        return self.inner.predict(m)


def fastest(scene, throws, estimators, repeats):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        cb.study(scene, throws, seed=1, estimators=estimators, threads=1)
        best = min(best, time.perf_counter() - start)
    return best


def main():
    throws = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    root = Path(__file__).parents[2]
    scene = cb.Scene.load(root / "scenes" / "paper-device-a.toml", set={"gantry.policy": "replan"})
    cb.study(scene, 1, estimators=["ekf"])  # calibrate (cached) and warm up
    rust = fastest(scene, throws, ["ekf", "paper"], repeats)
    through = Through(scene)
    py = fastest(scene, throws, ["ekf", through], repeats)
    calls = through.calls / repeats
    per_call_us = (py - rust) / calls * 1e6
    per_throw_s = rust / throws
    print(f"{throws} throws: built-in {rust:.2f} s, with the Python estimator {py:.2f} s")
    print(f"{calls:.0f} calls ({calls / throws:.1f} per throw): {per_call_us:.1f} us per call")
    print(f"a throw {per_throw_s * 1e3:.0f} ms; the Python calls' share "
          f"{(py - rust) / rust * 100:.2f} %")


if __name__ == "__main__":
    main()
