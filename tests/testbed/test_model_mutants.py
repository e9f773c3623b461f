"""load_model's checks against planted bad model files, and its ids against MuJoCo's own
name look-up (issue 22, tools/mutants.py on testbed/model.py).  Each test names the defects it kills."""
import mujoco
import pytest

from testbed.model import DEFAULT_MODEL_PATH, REQUIRED, ModelError, load_model

MODELS = DEFAULT_MODEL_PATH.parent


def _planted(tmp_path, file: str, old: str, new: str):
    """A copy of the scene with one edit in ``file``; returns the scene's path."""
    for name in ("actuator.xml", "scene.xml"):
        text = (MODELS / name).read_text()
        if name == file:
            assert text.count(old) == 1, old
            text = text.replace(old, new)
        (tmp_path / name).write_text(text)
    return tmp_path / "scene.xml"


@pytest.mark.parametrize("file, old, new, message", [
    ("actuator.xml", '<joint name="load_joint" class="load_hinge"/>',
     '<joint name="load_joint" class="load_hinge" type="slide"/>', "joint 'load_joint' must be a hinge"),
    ("actuator.xml", '<joint name="motor_joint" class="motor_hinge"/>',
     '<joint name="motor_joint" class="motor_hinge" type="slide"/>', "joint 'motor_joint' must be a hinge"),
    ("scene.xml", '<freejoint name="mallet_joint"/>', '<joint name="mallet_joint" type="ball"/>',
     "joint 'mallet_joint' must be a free joint"),
    ("scene.xml", '<body name="probe" mocap="true"', '<body name="probe"',
     "body 'probe' must be a mocap body"),
    ("actuator.xml", '<force name="contact_force" site="contact"/>',
     '<torque name="contact_force" site="contact"/>', "must be force/torque sensors"),
    ("actuator.xml", '<torque name="contact_torque" site="contact"/>',
     '<force name="contact_torque" site="contact"/>', "must be force/torque sensors"),
])
def test_each_wrong_kind_of_element_is_refused_by_name(tmp_path, file, old, new, message):
    """Kills each type check inverted (== / != on the joint type, < 0 made <= 0 or dropped for the
    mocap id, 'or' made 'and' between the two sensor checks): the planted model is refused with
    the element named, and the real scene (test_the_ids_are_mujocos) loads."""
    with pytest.raises(ModelError, match=message):
        load_model(_planted(tmp_path, file, old, new))


def test_the_ids_are_mujocos():
    """Kills any id or address taken from the wrong element or shifted: each ModelIds field
    against mj_name2id and the joint's qpos/dof addresses, and the default path is scene.xml."""
    model, ids = load_model()
    assert DEFAULT_MODEL_PATH.name == "scene.xml" and DEFAULT_MODEL_PATH.is_file()
    obj = mujoco.mjtObj
    jid = lambda n: mujoco.mj_name2id(model, obj.mjOBJ_JOINT, n)  # noqa: E731
    for name, joint in (("motor", "motor_joint"), ("load", "load_joint"), ("mallet", "mallet_joint")):
        assert getattr(ids, f"{name}_qpos") == model.jnt_qposadr[jid(joint)]
        assert getattr(ids, f"{name}_dof") == model.jnt_dofadr[jid(joint)]
    for field, kind, name in (("load_body", "BODY", "load"), ("pad_body", "BODY", "pad"),
                              ("mallet_body", "BODY", "mallet"), ("contact_site", "SITE", "contact"),
                              ("spring_tendon", "TENDON", "spring"), ("motor_actuator", "ACTUATOR", "motor"),
                              ("probe_eq", "EQUALITY", "probe_coupling"), ("mallet_head_geom", "GEOM", "mallet_head"),
                              ("striker_geom", "GEOM", "striker")):
        assert getattr(ids, field) == mujoco.mj_name2id(model, getattr(obj, f"mjOBJ_{kind}"), name), field
    probe = mujoco.mj_name2id(model, obj.mjOBJ_BODY, "probe")
    assert ids.probe_mocap == model.body_mocapid[probe] >= 0
    for field, name in (("force_adr", "contact_force"), ("torque_adr", "contact_torque")):
        assert getattr(ids, field) == model.sensor_adr[mujoco.mj_name2id(model, obj.mjOBJ_SENSOR, name)]


def test_a_missing_actuator_element_lists_what_the_rig_needs_without_the_bench_hint(tmp_path):
    """Kills the bench hint given for every missing element (the `in _BENCH` test inverted) and a
    message that drops REQUIRED's list: a missing site of the actuator is not a bench element."""
    p = _planted(tmp_path, "actuator.xml", '<site name="contact"', '<site name="elsewhere"')
    for name in ("actuator.xml", "scene.xml"):
        (tmp_path / name).write_text((tmp_path / name).read_text().replace('site="contact"', 'site="elsewhere"'))
    with pytest.raises(ModelError) as err:
        load_model(p)
    msg = str(err.value)
    assert "lacks the site 'contact'" in msg and "load a scene" not in msg
    for kind, names in REQUIRED.items():
        for name in names:
            assert f"{kind} {name!r}" in msg


def test_the_ids_are_immutable():
    """Kills ModelIds' frozen=True dropped: the rig's resolved ids cannot be rebound."""
    import dataclasses
    _, ids = load_model()
    with pytest.raises(dataclasses.FrozenInstanceError):
        ids.load_qpos = 0


def test_in_an_installed_wheel_the_default_model_is_the_packages_scene(monkeypatch):
    """Kills ``files("testbed.models") / "scene.xml"`` made ``*`` (seen only where the wheel
    ships models/ as the package testbed.models, pyproject.toml): with the package's resources
    at the models directory, the default path is its scene.xml and names a file."""
    from testbed import model as model_module
    asked = []
    monkeypatch.setattr(model_module, "files", lambda pkg: asked.append(pkg) or MODELS)
    path = model_module._default_model_path()
    assert asked == ["testbed.models"] and path == MODELS / "scene.xml" and path.is_file()
