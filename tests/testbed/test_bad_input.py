"""Bad input: a clear error naming the problem, nothing half-written."""
import subprocess
import sys

import pytest

from testbed import DEFAULT_MODEL_PATH, ModelError, Rig, run


def test_missing_model_file(tmp_path):
    with pytest.raises(ModelError, match="model file not found"):
        Rig(tmp_path / "nope.xml")


def test_malformed_model_file(tmp_path):
    p = tmp_path / "broken.xml"
    p.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelError, match="does not compile"):
        Rig(p)


MODELS = DEFAULT_MODEL_PATH.parent  # scene.xml includes actuator.xml from its own directory


@pytest.mark.parametrize("file, element, replacement, kind", [
    ("actuator.xml", '<site name="contact"', '<site name="elsewhere"', "site 'contact'"),
    ("actuator.xml", '<joint name="load_joint" class="load_hinge"/>', '<joint name="hinge" class="load_hinge"/>',
     "joint 'load_joint'"),
    ("actuator.xml", '<force name="contact_force" site="contact"/>', '', "sensor 'contact_force'"),
    ("scene.xml", '<freejoint name="mallet_joint"/>', '<freejoint name="free"/>', "joint 'mallet_joint'"),
])
def test_model_lacking_required_element(tmp_path, file, element, replacement, kind):
    for name in ("actuator.xml", "scene.xml"):
        text = (MODELS / name).read_text()
        if name == file:
            assert element in text
            text = text.replace(element, replacement)
            # keep the file compiling: references follow the renamed element
            if "hinge" in replacement:
                text = text.replace('joint="load_joint"', 'joint="hinge"')
            if "elsewhere" in replacement:
                text = text.replace('site="contact"', 'site="elsewhere"')
        (tmp_path / name).write_text(text)
    with pytest.raises(ModelError, match=f"lacks the {kind}"):
        Rig(tmp_path / "scene.xml")


def test_actuator_file_alone_names_the_scene():
    """The actuator file is the robot alone: the error says which file has the bench."""
    with pytest.raises(ModelError, match=r"lacks the joint 'mallet_joint'.*load a scene that includes it, "
                                         r"like models/scene\.xml"):
        Rig(MODELS / "actuator.xml")


@pytest.mark.parametrize("duration", [-1.0, 0.0, float("nan")])
def test_bad_duration(rig, duration):
    with pytest.raises(ValueError, match="duration must be a positive"):
        run(rig, lambda t, th, thd: 0.0, duration)


def _sea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], cwd=cwd,
                          capture_output=True, text=True)


def test_cli_negative_duration_clear_error_nothing_written(tmp_path):
    out = tmp_path / "out"
    r = _sea("run", "identify", "--duration", "-3", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2
    assert "--duration must be a positive" in r.stderr
    assert "Traceback" not in r.stderr
    # nothing written: no file anywhere under the working directory, out/ included
    assert [p for p in tmp_path.rglob("*") if not p.is_dir()] == []


def test_cli_unwritable_out_dir(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    r = _sea("run", "identify", "--out", str(blocker / "sub"), cwd=tmp_path)
    assert r.returncode == 2
    assert "cannot write to output directory" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_missing_model(tmp_path):
    r = _sea("run", "identify", "--model", str(tmp_path / "x.xml"), "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "model file not found" in r.stderr
    assert not any((tmp_path / "o").glob("*"))


def test_cli_unknown_scenario(tmp_path):
    r = _sea("run", "identifyy", cwd=tmp_path)
    assert r.returncode == 2 and "unknown scenario 'identifyy'" in r.stderr
