"""catchbench in Python: closed-loop throws of a transport-by-throwing set-up, studies as
Arrow tables, and your own estimator in the loop.

    import catchbench as cb
    scene = cb.Scene.load("scenes/paper-device-a.toml", set={"gantry.policy": "replan"})
    table = cb.study(scene, throws=20, seed=3, estimators=["paper", "ekf"])
    print(table.to_pandas().groupby("estimator").caught.mean())

See docs/python.md in the repository.
"""

from ._native import (
    COLUMNS,
    Builtin,
    Camera,
    Geometry,
    Measurements,
    Prediction,
    Scene,
    SceneError,
    StudyError,
    Throw,
    study,
)

__all__ = [
    "COLUMNS",
    "Builtin",
    "Camera",
    "Geometry",
    "Measurements",
    "Prediction",
    "Scene",
    "SceneError",
    "StudyError",
    "Throw",
    "study",
]
