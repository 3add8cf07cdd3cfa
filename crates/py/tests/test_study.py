"""A study from Python is the CLI's study: the same scene and seed give the same
throws.csv, byte for byte, and the table holds its rows, cell for cell (floats to the bit, since throws.csv prints Rust's shortest round-trip
form, which Python's float() reads back exactly), with throws.csv's columns and types."""

import pyarrow as pa

import catchbench as cb
from conftest import SCENE, read_csv

THROWS = 6
SEED = 3
ESTIMATORS = ["paper", "lsq", "ekf"]
POLICIES = ["paper", "replan"]

# The Arrow type of each of throws.csv's kinds (docs/formats.md's u64, u32, str, bool, f64).
ARROW = {"u64": pa.uint64(), "u32": pa.uint32(), "str": pa.string(), "bool": pa.bool_(), "f64": pa.float64()}


def cli_value(text, arrow_type):
    """A throws.csv cell as the Python value of its column's type (empty: None)."""
    if text == "":
        return None
    if arrow_type == pa.bool_():
        return {"true": True, "false": False}[text]
    if arrow_type in (pa.uint64(), pa.uint32()):
        return int(text)
    if arrow_type == pa.float64():
        return float(text)
    return text


def test_study_gives_the_cli_rows(cli, tmp_path):
    out = tmp_path / "cli"
    done = cli(
        "study", SCENE, "--throws", THROWS, "--seed", SEED,
        "--estimators", ",".join(ESTIMATORS),
        "--sweep", "gantry.policy=" + ",".join(POLICIES), "--out", out, "--quiet",
    )
    assert done.returncode == 0, done.stderr
    expected = read_csv(out / "throws.csv")

    scene = cb.Scene.load(SCENE)
    table = cb.study(
        scene, THROWS, seed=SEED, estimators=ESTIMATORS, sweep={"gantry.policy": POLICIES},
        out=tmp_path / "py", report=True,
    )
    # The kept folder's throws.csv is the CLI's, byte for byte, and it has the report.
    assert (tmp_path / "py" / "throws.csv").read_bytes() == (out / "throws.csv").read_bytes()
    assert (tmp_path / "py" / "report" / "index.html").is_file()

    # The columns: COLUMNS, then the swept key, as in throws.csv's header.
    with open(out / "throws.csv") as f:
        header = f.readline().strip().split(",")
    assert table.column_names == header
    assert table.column_names[: len(cb.COLUMNS)] == cb.COLUMNS
    assert table.num_rows == len(expected) == THROWS * len(ESTIMATORS) * len(POLICIES)

    rows = table.to_pylist()
    for i, (got, want) in enumerate(zip(rows, expected)):
        for field in table.schema:
            w = cli_value(want[field.name], field.type)
            assert got[field.name] == w, f"row {i}, column {field.name}: {got[field.name]!r} != {w!r}"


def test_study_types_are_throws_csvs():
    """Each fixed column's Arrow type is its throws.csv kind, nullable where optional
    (the CLI's `--help`-generated docs/formats.md types, through the Parquet writer's rule
    for swept keys: numbers as float64, text as string)."""
    scene = cb.Scene.load(SCENE)
    table = cb.study(scene, 2, seed=SEED, sweep={"gantry.gripper_tolerance_m": [0.025, 0.03], "gantry.policy": ["paper"]})
    types = {f.name: f.type for f in table.schema}
    assert types["throw"] == pa.uint64() and types["seed"] == pa.uint64()
    assert types["sweep_point"] == pa.uint32() and types["frames_detected"] == pa.uint32()
    assert types["caught"] == pa.bool_() and types["in_reach"] == pa.bool_()
    assert types["estimator"] == pa.string() and types["miss_reason"] == pa.string()
    assert types["err_y_m"] == pa.float64() and types["v0_true_m_s"] == pa.float64()
    assert types["gantry.gripper_tolerance_m"] == pa.float64()
    assert types["gantry.policy"] == pa.string()
    assert not table.schema.field("caught").nullable and table.schema.field("err_y_m").nullable
    assert sorted(table.column("gantry.gripper_tolerance_m").to_pylist()) == [0.025, 0.025, 0.03, 0.03]
    df = table.to_pandas()
    assert list(df.columns) == table.column_names


def test_study_is_deterministic():
    """The same study twice, with other threads and batches: the same table."""
    scene = cb.Scene.load(SCENE)
    a = cb.study(scene, 4, seed=SEED, estimators=["ekf"], threads=1, batch=1)
    b = cb.study(scene, 4, seed=SEED, estimators=["ekf"], threads=2, batch=3)
    assert a.equals(b)
