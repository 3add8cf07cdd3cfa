"""A Python estimator in the closed loop.

The bridge is checked exactly: a Python estimator that hands each call's measurements
to a built-in estimator (through catchbench.Builtin, i.e. back across the bridge)
must give, under either gantry policy, rows equal to that built-in's own in every
column but the name. `ekf` re-predicts to the bit what it predicts afresh and `paper`
always predicts afresh, so the calls' order and memo play no part; `lsq` starts its fit
from its last solution under re-planning, which a stateless call cannot, so it is not
one of them. Any measurement lost or altered on the way in (detections, barrier times,
launch time, camera) or a prediction on the way out would change a row.
"""

import traceback

import pytest

import catchbench as cb
from conftest import SCENE

SEED = 3
THROWS = 6


class Through:
    """A Python estimator that asks a built-in one."""

    def __init__(self, name, builtin):
        self.name = name
        self.inner = builtin
        self.moves_on_nominal_first = builtin.moves_on_nominal_first
        self.calls = 0

    def predict(self, m):
        self.calls += 1
        assert m.detections.shape == (len(m), 3)
        return self.inner.predict(m)


@pytest.mark.parametrize("policy", ["paper", "replan"])
def test_python_estimator_rows_equal_the_builtins(policy):
    scene = cb.Scene.load(SCENE, set={"gantry.policy": policy})
    ekf = Through("py_ekf", cb.Builtin("ekf", scene))
    paper = Through("py_paper", cb.Builtin("paper", scene))
    table = cb.study(scene, THROWS, seed=SEED, estimators=["ekf", ekf, "paper", paper], threads=2, batch=4)
    rows = table.to_pylist()
    by = {(r["throw"], r["estimator"]): r for r in rows}
    assert ekf.calls > 0 and paper.calls > 0
    if policy == "replan":
        # Re-planning predicts at every detection: many calls per throw.
        assert ekf.calls > 5 * THROWS
    for t in range(THROWS):
        for name in ["ekf", "paper"]:
            want = dict(by[(t, name)], estimator=None)
            got = dict(by[(t, "py_" + name)], estimator=None)
            assert got == want, f"throw {t}, {name} under {policy}"
    # Not a vacuous comparison: the throws differ, and some prediction was made.
    assert len({r["pred_y_m"] for r in rows}) > THROWS // 2


class Boom(Exception):
    pass


class RaisesOn:
    """Raises Boom in the throw whose barrier speed is `v0`, else predicts like ekf."""

    name = "fragile"
    moves_on_nominal_first = True

    def __init__(self, scene, v0):
        self.inner = cb.Builtin("ekf", scene)
        self.v0 = v0

    def predict(self, m):
        if m.v0_m_s == self.v0:
            raise Boom("this throw")
        return self.inner.predict(m)


def test_exception_stops_the_study_naming_the_throw():
    """Throw 5 of 8, in the middle of a lockstep batch: the study stops with the very
    exception, its traceback through predict(), and a note naming throw 5 and its seed."""
    scene = cb.Scene.load(SCENE)
    table = cb.study(scene, 8, seed=SEED, estimators=["ekf"], batch=1)
    v0 = table.column("v0_measured_m_s").to_pylist()[5]
    seed5 = table.column("seed").to_pylist()[5]
    assert v0 not in table.column("v0_measured_m_s").to_pylist()[:5]
    with pytest.raises(Boom) as info:
        cb.study(scene, 8, seed=SEED, estimators=["ekf", RaisesOn(scene, v0)], batch=8, threads=1)
    frames = [f.name for f in traceback.extract_tb(info.value.__traceback__)]
    assert "predict" in frames, frames
    notes = getattr(info.value, "__notes__", [])
    assert any(f"throw 5 (seed {seed5}" in n and "`fragile`" in n for n in notes), notes


def test_estimator_errors_are_clear():
    scene = cb.Scene.load(SCENE)

    class Nameless:
        def predict(self, m):
            return None

    with pytest.raises(TypeError, match="no `name`"):
        cb.study(scene, 1, estimators=[Nameless()])

    class Clash:
        name = "ekf"

        def predict(self, m):
            return None

    with pytest.raises(ValueError, match="named `ekf`"):
        cb.study(scene, 1, estimators=["ekf", Clash()])
    with pytest.raises(ValueError, match="unknown estimator `nope`"):
        cb.study(scene, 1, estimators=["nope"])

    class Wrong:
        name = "wrong"

        def predict(self, m):
            return (0.0, 1.0, 0.3)

    with pytest.raises(TypeError, match="not a catchbench.Prediction"):
        cb.study(scene, 1, estimators=[Wrong()])


def test_none_is_no_prediction():
    """An estimator that never predicts: its throws are missed for want of a prediction,
    and the other estimators' rows are unchanged."""
    scene = cb.Scene.load(SCENE)

    class Never:
        name = "never"

        def predict(self, m):
            return None

    both = cb.study(scene, 3, seed=SEED, estimators=["ekf", Never()]).to_pylist()
    alone = cb.study(scene, 3, seed=SEED, estimators=["ekf"]).to_pylist()
    assert [r for r in both if r["estimator"] == "ekf"] == alone
    never = [r for r in both if r["estimator"] == "never"]
    assert all(not r["caught"] and r["pred_y_m"] is None for r in never)
    assert len({r["miss_reason"] for r in never}) == 1


def test_exception_in_a_single_throw():
    """Scene.throw raises the estimator's exception too, naming the throw's seed; the
    records of a Python estimator in a throw equal the built-in's it delegates to."""
    scene = cb.Scene.load(SCENE, set={"gantry.policy": "replan"})

    class Always:
        name = "always"

        def predict(self, m):
            raise Boom("always")

    with pytest.raises(Boom) as info:
        scene.throw(7, estimators=["ekf", Always()])
    assert any("seed 7" in n and "`always`" in n for n in getattr(info.value, "__notes__", []))
    t = scene.throw(7, estimators=["ekf", Through("py_ekf", cb.Builtin("ekf", scene))])
    a, b = t.records
    assert dict(a, estimator=None) == dict(b, estimator=None)
