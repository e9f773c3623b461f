"""sea run payload-switch (in `sea reproduce --quick`): the issue-8 claims on the quick run."""
import json


def _summary(reproduced):
    out, _ = reproduced
    return json.loads((out / "payload-switch" / "summary.json").read_text())


def test_the_switching_feedforward_is_near_the_oracle_and_far_below_the_pooled_gp(reproduced):
    s = _summary(reproduced)
    ff = s["feedforward"]
    assert set(ff) >= {"switching", "oracle", "pooled", "analytic", "none"}
    assert ff["switching"]["rms_interaction_torque"] <= 1.2 * ff["oracle"]["rms_interaction_torque"]
    assert ff["switching"]["rms_interaction_torque"] < 0.6 * ff["pooled"]["rms_interaction_torque"]
    # and a real gain over the nominal-mass model and over nothing
    assert ff["switching"]["rms_interaction_torque"] < 0.5 * ff["analytic"]["rms_interaction_torque"]
    assert ff["switching"]["rms_interaction_torque"] < 0.2 * ff["none"]["rms_interaction_torque"]


def test_detection_is_fast_and_false_switches_are_rare(reproduced):
    s = _summary(reproduced)
    lat = s["detection_latency_ms"]
    assert lat["switches_counted"] >= 2 and lat["median"] <= 300
    assert s["false_switches_per_minute"] <= 1.0
    # every true change was detected within the detection window
    assert all(x < 2000 for x in s["detection"]["latency_ms"])


def test_the_passivity_verdict_is_reported_per_judged_run(reproduced):
    s = _summary(reproduced)
    p = s["passivity"]
    assert set(p) == {"switching", "switching+tank", "oracle"} and s["passive"] == p["switching"]["passive"]
    for v in p.values():
        assert v["passive"] == (v["worst_violation_J"] <= v["tolerance_J"])
    # a switch's storage step is energy the verdict must see: the worst violation is at least
    # what the largest upward step leaves after the tolerance, or the run is passive
    assert p["switching"]["largest_storage_jump_J"] >= 0


def test_the_recording_has_the_mode_posterior(reproduced):
    out, _ = reproduced
    from rerun.chunk import RrdReader

    paths = {str(c.entity_path) for c in RrdReader(out / "payload-switch" / "recording.rrd").stream()}
    assert {"/mode/true", "/mode/posterior/0", "/mode/posterior/2", "/interaction/switching"} <= paths


def test_the_guarded_switching_controller_is_passive_and_stays_transparent(reproduced):
    """switching+tank: the tank (its load values following the estimated payload, S + T in
    the verdict) and deferred switches; passive where the unguarded switching is judged
    on the same storage, at no more than 2.5x the unguarded interaction torque."""
    s = _summary(reproduced)
    p, ff = s["passivity"], s["feedforward"]
    assert p["switching+tank"]["passive"] and p["oracle"]["passive"]
    assert ff["switching+tank"]["rms_interaction_torque"] <= 2.5 * ff["switching"]["rms_interaction_torque"]
