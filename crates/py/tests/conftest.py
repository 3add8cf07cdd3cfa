"""Shared fixtures: the repository's scenes and the CLI binary the Python results are
compared with (tools/test-python builds it and names it in CATCHBENCH_BIN)."""

import csv
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENE = ROOT / "scenes" / "paper-device-a.toml"


@pytest.fixture(scope="session")
def cli():
    """The catchbench binary; a missing one fails the tests that need it (no skip)."""
    path = os.environ.get("CATCHBENCH_BIN")
    assert path, "CATCHBENCH_BIN must name the catchbench binary (tools/test-python sets it)"
    assert pathlib.Path(path).is_file(), f"CATCHBENCH_BIN={path} is not a file"

    def run(*args):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        return done

    return run


def read_csv(path):
    """A CSV file as a list of dicts (every cell a str)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
