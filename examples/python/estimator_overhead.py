"""What a Python estimator costs in the closed loop, per call and per throw.

    python examples/python/estimator_overhead.py [THROWS]

Each throw (seeds 1..THROWS, the re-planning policy: a prediction at every detection) is
thrown three times on the same detections, with one estimator each time: the built-in
`paper`; a Python estimator that hands each call to the built-in `paper`
(`catchbench.Builtin`: the same predictions, so the same gantry and frames); and a
trivial Python estimator that returns a fixed prediction. The throw's own stopwatch
(`Throw.times`, `catchbench bench`'s stages; wall-clock, the estimators' stage alone,
so the renders' and the other processes' noise stays out) gives the estimators' time.
The difference between the first two, per call, is the Python side of a call: taking the
GIL, building the measurements object, the method call, reading the prediction back.
"""

import sys
from pathlib import Path

import catchbench as cb


class Counting:
    def __init__(self, name, predict):
        self.name = name
        self._predict = predict
        self.calls = 0

    def predict(self, m):
        self.calls += 1
        return self._predict(m)


def main():
    throws = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    root = Path(__file__).parents[2]
    scene = cb.Scene.load(root / "scenes" / "paper-device-a.toml", set={"gantry.policy": "replan"})
    paper = cb.Builtin("paper", scene)
    fixed = cb.Prediction(0.0, 1.0, 0.5)
    through = Counting("py_paper", paper.predict)
    trivial = Counting("trivial", lambda m: fixed)
    scene.throw(1, estimators=["paper"])  # calibrate (cached) and warm up
    est = {"paper": 0.0, "through": 0.0, "trivial": 0.0}
    total = 0.0
    for seed in range(1, throws + 1):
        t = scene.throw(seed, estimators=["paper"]).times
        est["paper"] += t["estimators_s"]
        total += sum(t[k] for k in t if k != "readback_s")
        est["through"] += scene.throw(seed, estimators=[through]).times["estimators_s"]
        est["trivial"] += scene.throw(seed, estimators=[trivial]).times["estimators_s"]
    per_call = (est["through"] - est["paper"]) / through.calls
    print(f"{throws} throws, {through.calls} calls ({through.calls / throws:.1f} per throw)")
    print(f"a throw: {total / throws * 1e3:.1f} ms in all stages; estimators {est['paper'] / throws * 1e3:.2f} ms (paper)")
    print(f"Python side of a call (through - paper): {per_call * 1e6:.1f} us")
    print(f"trivial Python estimator, whole stage per call: {est['trivial'] / trivial.calls * 1e6:.1f} us")
    print(f"share of a throw: {(est['through'] - est['paper']) / total * 100:.2f} % (Python side), "
          f"{est['trivial'] / total * 100:.2f} % (the trivial estimator's whole stage)")


if __name__ == "__main__":
    main()
