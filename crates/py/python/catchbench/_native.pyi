"""Type stubs of catchbench's extension module (crates/py/src)."""

from os import PathLike
from typing import Any, Iterable, Mapping, Optional, Protocol, Sequence, Union

import numpy as np
import numpy.typing as npt
import pyarrow

#: throws.csv's fixed columns, in their order (crates/study's `row::COLUMNS`); a study's
#: table has these, then one per swept key.
COLUMNS: list[str]

class SceneError(ValueError):
    """A scene that does not load. Its message is the CLI's; the attributes say where
    its first problem is (`line`, `column`: 1-based; `field`: the dotted key; None where
    not known) and `issues` lists every problem as a dict with the same keys and
    `message` (and `flag`: the `set=` override it came from, if any)."""

    path: Optional[str]
    line: Optional[int]
    column: Optional[int]
    field: Optional[str]
    issues: list[dict[str, Any]]

class StudyError(RuntimeError):
    """A study or a throw that could not run. A Python estimator's own exception is not
    wrapped in this: it is raised as itself, with a note naming the throw."""

Value = Union[str, bool, int, float]

class Estimator(Protocol):
    """What a Python estimator provides (a protocol: any object with these)."""

    #: The name its rows carry in the table; not a built-in's name.
    name: str
    #: Optional: whether the re-planning gantry may move on the barrier speed and the
    #: nominal direction before the first prediction (true for `lsq` and `ekf`).
    moves_on_nominal_first: bool
    def predict(self, m: Measurements) -> Optional[Prediction]:
        """The predicted crossing from the throw's measurements so far, or None."""

class Scene:
    """A scene file loaded with overrides, validated as the CLI's `check` does."""

    @staticmethod
    def load(path: Union[str, PathLike[str]], set: Optional[Mapping[str, Value]] = None) -> Scene:
        """Loads `path`; `set` maps dotted keys to values as `--set key=value` does (a
        str as written on the command line: a TOML literal or a bare word). Raises
        SceneError with the file, line, column and field of a bad value."""
    @property
    def path(self) -> str: ...
    @property
    def name(self) -> str: ...
    def to_toml(self) -> str:
        """The resolved scene, every value, as TOML text."""
    def throw(
        self,
        seed: int,
        estimators: Optional[Sequence[Union[str, Estimator]]] = None,
        frames: bool = False,
    ) -> Throw:
        """One closed-loop throw with `seed`, as `catchbench throw` runs it."""

class Throw:
    """One throw's results."""

    #: One record per estimator: throw.json's fields.
    records: list[dict[str, Any]]
    #: trajectory.csv's columns: t_s, x_m, y_m, z_m, vx_m_s, vy_m_s, vz_m_s.
    trajectory: dict[str, npt.NDArray[np.float64]]
    #: observations.csv's columns (NaN for an empty cell; camera a list of str).
    observations: dict[str, Any]
    #: gantry.csv's columns.
    gantry: dict[str, npt.NDArray[np.float64]]
    #: With frames=True: camera A's frames, (height, width) uint8 arrays.
    frames: list[npt.NDArray[np.uint8]]
    frame_times_s: npt.NDArray[np.float64]
    #: Wall-clock seconds per stage of the loop (physics_s, render_a_s, render_b_s,
    #: readback_s, tracker_s, estimators_s, control_s).
    times: dict[str, float]

class Camera:
    """The calibrated camera A (pixel centres at integers; x right, y down, z forward)."""

    def project(self, p: Sequence[float]) -> tuple[float, float]:
        """The pixel (u, v) of world point p, m, with distortion; ValueError behind."""
    def pixel_to_ray(self, u: float, v: float) -> tuple[list[float], list[float]]:
        """The ray through pixel (u, v): origin (focal point) and unit direction."""
    def world_to_camera(self, p: Sequence[float]) -> list[float]: ...
    @property
    def center_m(self) -> list[float]: ...
    @property
    def focal_px(self) -> float: ...
    @property
    def principal_point_px(self) -> list[float]: ...
    @property
    def size_px(self) -> tuple[int, int]: ...

class Geometry:
    """What every estimator knows of the set-up (crates/predict's Geometry)."""

    mass_kg: float
    drag_coefficient: float
    air_density_kg_m3: float
    frontal_area_m2: float
    gravity_m_s2: float
    #: rho c_w A / (2 m), 1/m.
    k_over_m: float
    launch_point_m: list[float]
    gripper_plane_x_m: float
    object_radius_m: float
    #: X of the ball's centre at the two barrier breaks, m.
    barrier_x_m: tuple[float, float]
    v0_sigma_m_s: float
    def launch_vx(self, v0_m_s: float) -> float:
        """The launch v_x for the barrier speed v0 (carried back under drag where the
        scene's barrier speed is the mean between the beams)."""

class Measurements:
    """What an estimator is given for one throw so far."""

    t_launch_s: float
    v0_m_s: Optional[float]
    barrier_times_s: Optional[tuple[float, float]]
    camera: Camera
    geometry: Geometry
    #: (N, 3) float64: rows (t_s, u_px, v_px), in time order.
    detections: npt.NDArray[np.float64]
    def anchored_launch_s(self) -> float:
        """The launch time anchored on the first barrier's reading (as lsq and ekf
        anchor it where the scene says so), else t_launch_s."""
    def __len__(self) -> int: ...

class Prediction:
    """A predicted crossing of the gripper plane."""

    y_m: float
    z_m: float
    t_g_s: float
    sigma_y_m: float
    sigma_z_m: float
    def __init__(
        self,
        y_m: float,
        z_m: float,
        t_g_s: float,
        sigma_y_m: float = ...,
        sigma_z_m: float = ...,
    ) -> None: ...

class Builtin:
    """A built-in estimator (paper, lsq, ekf) for a scene, callable like a Python one."""

    def __init__(self, name: str, scene: Scene) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def moves_on_nominal_first(self) -> bool: ...
    def predict(self, m: Measurements) -> Optional[Prediction]: ...

def study(
    scene: Scene,
    throws: int,
    seed: int = 1,
    estimators: Optional[Sequence[Union[str, Estimator]]] = None,
    threads: Optional[int] = None,
    batch: int = 16,
    sweep: Optional[Mapping[str, Iterable[Value]]] = None,
    progress: bool = False,
    out: Optional[Union[str, PathLike[str]]] = None,
    report: bool = False,
) -> pyarrow.Table:
    """A study of `throws` throws from `seed`, each estimator on the same throws, at each
    point of `sweep`; throws.csv as a pyarrow.Table (COLUMNS, then the swept keys). With
    `out`, the study's folder is kept there (and with `report=True` its report)."""
