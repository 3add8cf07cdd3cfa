"""catchbench.gym.CatchEnv: Gymnasium's own checker passes; reset(seed) is
deterministic (the same seed and actions give the same observations and verdict); and
a policy that acts on the paper estimator's predictions catches exactly the throws the
bench's `paper` estimator catches under the re-planning gantry, with the gripper at the
same place at the crossing (the environment's loop is the bench's)."""

import numpy as np
from gymnasium.utils.env_checker import check_env

import catchbench as cb
from catchbench.gym import CatchEnv
from conftest import SCENE

GROUND_TRUTH = {"cameras.a.calibration": "ground_truth"}


def episode(env, seed, policy):
    obs, info = env.reset(seed=seed)
    seen = [obs]
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        seen.append(obs)
        if terminated or truncated:
            return seen, reward, info


def test_the_environment_passes_gymnasiums_checker():
    env = CatchEnv(str(SCENE), set=GROUND_TRUTH)
    check_env(env, skip_render_check=True)
    env.close()


def test_the_same_seed_and_actions_give_the_same_episode():
    env = CatchEnv(str(SCENE), set=GROUND_TRUTH)
    actions = np.random.default_rng(1).uniform(-0.05, 0.05, size=(64, 2))

    def replay():
        k = iter(actions)
        return episode(env, 5, lambda obs, info: next(k))

    (a, ra, ia), (b, rb, ib) = replay(), replay()
    assert len(a) == len(b) > 10
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert ra == rb and ia["record"] == ib["record"]
    env.close()


def test_acting_on_the_papers_predictions_is_the_papers_replanning():
    env = CatchEnv(str(SCENE), set=GROUND_TRUTH)
    scene = cb.Scene.load(SCENE, set={**GROUND_TRUTH, "gantry.policy": "replan"})
    paper = cb.Builtin("paper", scene)
    center = np.array(env._center)

    def follow(obs, info):
        p = paper.predict(env.measurements)
        return np.zeros(2) if p is None else np.array([p.y_m, p.z_m]) - center

    caught = 0
    for seed in range(6):
        _, reward, info = episode(env, seed, follow)
        want = scene.throw(seed, estimators=["paper"]).records[0]
        got = info["record"]
        assert got["caught"] == want["caught"], seed
        assert got["gripper_at_pass_m"] == want["gripper_at_pass_m"], seed
        assert reward == (1.0 if want["caught"] else 0.0)
        caught += want["caught"]
    assert caught > 0
    env.close()
