"""The GIL is released while Rust works: a pure-Python loop in another thread keeps
counting during a study. With the GIL held for the study's seconds, its ticks would stop
for all that time; the largest gap between its ticks inside the study must stay far
below the study's length."""

import threading
import time

import catchbench as cb
from conftest import SCENE


def ticks_during(fn):
    """Runs fn() while a pure-Python thread counts; the times of every 10,000th count."""
    stop = threading.Event()
    ticks = []

    def count():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 10_000 == 0:
                ticks.append(time.monotonic())

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    start = time.monotonic()
    fn()
    end = time.monotonic()
    stop.set()
    t.join()
    inside = [x for x in ticks if start <= x <= end]
    return start, end, inside


def largest_gap(start, end, inside):
    points = [start, *inside, end]
    return max(b - a for a, b in zip(points, points[1:]))


def test_study_releases_the_gil():
    scene = cb.Scene.load(SCENE)
    start, end, inside = ticks_during(lambda: cb.study(scene, 64, seed=2, estimators=["ekf"], threads=1))
    length = end - start
    # Far longer than the 5 ms switch interval: a GIL held throughout would leave one gap.
    assert length > 0.5, "the study is too short to tell"
    assert len(inside) > 10
    assert largest_gap(start, end, inside) < 0.25 * length, (largest_gap(start, end, inside), length)


def test_study_with_a_python_estimator_releases_the_gil():
    """The estimator takes the GIL for each call only."""
    scene = cb.Scene.load(SCENE, set={"gantry.policy": "replan"})

    class Trivial:
        name = "trivial"

        def predict(self, m):
            return None

    start, end, inside = ticks_during(
        lambda: cb.study(scene, 32, seed=2, estimators=["ekf", Trivial()], threads=1)
    )
    length = end - start
    assert length > 0.5
    assert largest_gap(start, end, inside) < 0.25 * length


def test_two_threads_run_studies_side_by_side():
    """Two Python threads' studies, concurrently: each gives the table it gives alone."""
    scene = cb.Scene.load(SCENE)
    alone = [cb.study(scene, 2, seed=s, estimators=["ekf"], threads=1) for s in (1, 2)]
    results = {}

    def run(s):
        results[s] = cb.study(scene, 2, seed=s, estimators=["ekf"], threads=1)

    threads = [threading.Thread(target=run, args=(s,)) for s in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results[1].equals(alone[0]) and results[2].equals(alone[1])
