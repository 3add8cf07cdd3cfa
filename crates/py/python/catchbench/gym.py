"""catchbench as a Gymnasium environment for catch policies.

`CatchEnv` runs one closed-loop throw per episode under the re-planning gantry: at every
detection of camera A the policy sees what the bench's estimators see so far and answers
with the gantry's target in the gripper plane; the gantry moves there at once, as it
does for a re-planning estimator's prediction. The episode ends with the throw, and its
reward is the verdict.

    from catchbench.gym import CatchEnv
    env = CatchEnv("scenes/paper-device-a.toml")
    obs, info = env.reset(seed=5)
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break

The throw runs in a worker thread (the bench's Rust code, with the GIL released); the
policy's turn is the worker's Python estimator waiting for the action. Needs
`gymnasium` (not a dependency of the package: `pip install gymnasium`).
"""

from __future__ import annotations

import queue
import threading
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import Builtin, Prediction, Scene

#: Detections an observation holds (camera A takes about 26 before the crossing);
#: later ones replace nothing: the observation keeps the first MAX_DETECTIONS.
MAX_DETECTIONS = 48
#: Half the side of the action's square, m, around the gantry's centre.
ACTION_HALF_M = 0.5

_END = object()

#: The observation's bounds: barrier speed, m/s; detections; then per detection its
#: time since the nominal launch, s, and its pixel over the sensor's size.
OBS_LOW = np.array([0.0, 0.0] + [-1.0, -1.0, -1.0] * MAX_DETECTIONS, dtype=np.float32)
OBS_HIGH = np.array(
    [100.0, float(MAX_DETECTIONS)] + [10.0, 2.0, 2.0] * MAX_DETECTIONS, dtype=np.float32
)


class CatchEnv(gym.Env):
    """One throw of `scene_path` per episode, the policy re-planning the gantry.

    Observation, a float32 vector of 2 + 3 * MAX_DETECTIONS:
      [0] the light barriers' speed, m/s (0 where the barriers gave none);
      [1] the number of detections so far;
      [2 + 3 i : 5 + 3 i] detection i: its time since the nominal launch, s, and its
          pixel (u, v) divided by the sensor's width and height; zeros past the last.
    Action: the gantry's target (y, z) in the gripper plane, m, relative to the
    gantry's centre, each in [-ACTION_HALF_M, ACTION_HALF_M]. The crossing time the
    gantry plans for is the paper estimator's from the same measurements (the nominal
    one until it has one).
    Reward: 1 when the ball is caught, else 0, at the end of the episode (not shaped);
    `info` then holds the throw's record (throw.json's fields). While the episode runs,
    `measurements` is the `Measurements` the last observation was made from (for a
    policy that wants the camera, the geometry or every detection).
    `reset(seed=s)` throws with seed s: the same seed and actions give the same episode.
    """

    metadata = {"render_modes": []}

    def __init__(self, scene_path: str, set: Optional[dict[str, Any]] = None) -> None:
        overrides = dict(set or {})
        overrides["gantry.policy"] = "replan"
        self.scene = Scene.load(scene_path, set=overrides)
        self._paper = Builtin("paper", self.scene)
        self._center = _gantry_center(self.scene)
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(
            -ACTION_HALF_M, ACTION_HALF_M, shape=(2,), dtype=np.float32
        )
        self._worker: Optional[threading.Thread] = None
        self._to_policy: queue.Queue = queue.Queue()
        self._to_throw: queue.Queue = queue.Queue()
        self._last_obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        self.measurements = None

    # -- the episode -------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        self._stop_worker()
        throw_seed = int(seed) if seed is not None else int(self.np_random.integers(2**63))
        self._to_policy = queue.Queue()
        self._to_throw = queue.Queue()
        policy = _Policy(self._paper, self._center, self._to_policy, self._to_throw)
        self._worker = threading.Thread(
            target=self._run, args=(throw_seed, policy), daemon=True
        )
        self._worker.start()
        obs, _, _, info = self._next({"seed": throw_seed})
        return obs, info

    def step(self, action):
        if self._worker is None:
            raise RuntimeError("step() before reset()")
        if self._waiting:
            self._to_throw.put(np.asarray(action, dtype=np.float64))
        obs, reward, terminated, info = self._next({})
        return obs, reward, terminated, False, info

    def close(self) -> None:
        self._stop_worker()

    # -- the worker --------------------------------------------------------------------

    def _run(self, seed: int, policy: "_Policy") -> None:
        try:
            result = self.scene.throw(seed, estimators=[policy])
            self._to_policy.put((_END, result.records[0]))
        except BaseException as e:  # handed to the caller's thread, raised there
            self._to_policy.put((_END, e))

    def _next(self, info: dict):
        """Waits for the throw's next turn: an observation (the policy's turn) or its
        end. Returns (observation, reward, terminated, info)."""
        what, payload = self._to_policy.get()
        if what is _END:
            self._waiting = False
            if isinstance(payload, BaseException):
                raise payload
            self._worker.join()
            reward = 1.0 if payload["caught"] else 0.0
            return self._last_obs, reward, True, {**info, "record": payload}
        self._waiting = True
        self._last_obs, self.measurements = payload
        return self._last_obs, 0.0, False, info

    def _stop_worker(self) -> None:
        """Lets a running throw finish with no further actions (the gantry keeps its
        last target) and waits for it."""
        worker, self._worker = self._worker, None
        if worker is None:
            return
        self._to_throw.put(None)
        while worker.is_alive():
            try:
                what, _ = self._to_policy.get(timeout=0.05)
            except queue.Empty:
                continue
            if what is not _END:
                self._to_throw.put(None)
        worker.join()

    _waiting = False


class _Policy:
    """The worker's estimator: each prediction is the policy's action."""

    name = "policy"
    moves_on_nominal_first = False

    def __init__(self, paper, center, to_policy, to_throw) -> None:
        self._paper = paper
        self._center = center
        self._to_policy = to_policy
        self._to_throw = to_throw
        self._released = False

    def predict(self, m) -> Optional[Prediction]:
        if self._released:
            return None
        t_g = self._crossing_time(m)
        self._to_policy.put((None, (_observation(m), m)))
        action = self._to_throw.get()
        if action is None:
            self._released = True
            return None
        y = self._center[0] + float(np.clip(action[0], -ACTION_HALF_M, ACTION_HALF_M))
        z = self._center[1] + float(np.clip(action[1], -ACTION_HALF_M, ACTION_HALF_M))
        return Prediction(y_m=y, z_m=z, t_g_s=t_g)

    def _crossing_time(self, m) -> float:
        p = self._paper.predict(m)
        if p is not None:
            return p.t_g_s
        g = m.geometry
        v0 = m.v0_m_s if m.v0_m_s else 10.0
        return m.t_launch_s + (g.gripper_plane_x_m - g.launch_point_m[0]) / g.launch_vx(v0)


def _observation(m) -> np.ndarray:
    obs = np.zeros(2 + 3 * MAX_DETECTIONS, dtype=np.float32)
    obs[0] = m.v0_m_s or 0.0
    d = np.asarray(m.detections, dtype=np.float64)[:MAX_DETECTIONS]
    obs[1] = len(d)
    if len(d):
        w, h = m.camera.size_px
        rows = np.column_stack([d[:, 0] - m.t_launch_s, d[:, 1] / w, d[:, 2] / h])
        obs[2 : 2 + rows.size] = rows.ravel()
    return np.clip(obs, OBS_LOW, OBS_HIGH)


def _gantry_center(scene: Scene) -> tuple[float, float]:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    y, z = tomllib.loads(scene.to_toml())["gantry"]["center_m"]
    return float(y), float(z)
