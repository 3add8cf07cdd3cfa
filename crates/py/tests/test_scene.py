"""A bad scene raises SceneError with the CLI's message and where the problem is: the
file, line and column (compared with the CLI's `check` of the same file, and with the
line the bad value was written on), and the field."""

import re

import pytest

import catchbench as cb
from conftest import SCENE


def bad_scene(tmp_path):
    """A scene inheriting the paper's, with a negative deadline on line 4."""
    p = tmp_path / "bad.toml"
    p.write_text(f'base = "{SCENE}"\n\n[gantry]\ndeadline_s = -0.5\n')
    return p


def test_bad_value_in_a_file(cli, tmp_path):
    path = bad_scene(tmp_path)
    with pytest.raises(cb.SceneError) as info:
        cb.Scene.load(path)
    e = info.value
    assert e.path == str(path)
    assert e.line == 4
    assert e.field == "gantry.deadline_s"
    # The CLI's message for the same file, and the same position.
    done = cli("check", path)
    assert done.returncode == 2, done.stderr
    m = re.search(re.escape(str(path)) + r":(\d+):(\d+): field `([^`]+)`", done.stderr)
    assert m, done.stderr
    assert (e.line, e.column, e.field) == (int(m.group(1)), int(m.group(2)), m.group(3))
    assert str(e) in done.stderr
    assert e.issues[0]["message"] in str(e)


def test_bad_field_in_set():
    with pytest.raises(cb.SceneError) as info:
        cb.Scene.load(SCENE, set={"gantry.deadline_s": -0.5})
    e = info.value
    assert e.field == "gantry.deadline_s"
    assert e.issues[0]["flag"] == "gantry.deadline_s=-0.5"
    assert "gantry.deadline_s" in str(e)


def test_unknown_field_in_set():
    with pytest.raises(cb.SceneError) as info:
        cb.Scene.load(SCENE, set={"gantry.no_such_key": 1})
    assert "no_such_key" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(cb.SceneError) as info:
        cb.Scene.load(tmp_path / "none.toml")
    assert info.value.path == str(tmp_path / "none.toml")
    assert "cannot read" in str(info.value)


def test_set_applies_like_the_flag():
    s = cb.Scene.load(SCENE, set={"gantry.policy": "replan", "gantry.deadline_s": 0.15})
    text = s.to_toml()
    assert 'policy = "replan"' in text and "deadline_s = 0.15" in text
    with pytest.raises(TypeError, match="str, bool, int or float"):
        cb.Scene.load(SCENE, set={"gantry.center_m": [0.0, 1.0]})
