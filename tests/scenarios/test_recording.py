"""Tests for scenarios.report.recording (Rerun presentation layer)."""
from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
import rerun as rr

from scenarios.report import blueprint
from scenarios.report import recording as recmod
from scenarios.report.blueprint import default_blueprint
from scenarios.report.recording import Recording
from scenarios.report.rrd_format import entity_paths, read_scalars

FS = 1000.0  # Hz
N = 20_000


def _rerun_cli() -> str | None:
    cand = pathlib.Path(sys.executable).parent / "rerun"
    if cand.exists():
        return str(cand)
    return shutil.which("rerun")


def _series() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    t = np.arange(N) / FS
    return {
        "t": t,
        "/theta": np.sin(2 * np.pi * 0.5 * t),
        "/tau": rng.standard_normal(N),
        "/tau_ext": rng.standard_normal(N) * 1e-7,
        "/power": rng.standard_normal(N) * 1e3,
        "/energy": np.cumsum(rng.standard_normal(N)) / FS,
        "/passivity/gp/energy": rng.uniform(-1, 1, N) * np.pi,
    }


@pytest.fixture(scope="module")
def scalar_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[pathlib.Path, dict[str, np.ndarray]]:
    data = _series()
    t = data["t"]
    out = tmp_path_factory.mktemp("rec") / "recording.rrd"
    rec = Recording("test_scalars", recording_name="scalars")
    for path, v in data.items():
        if path != "t":
            rec.scalars(path, t, v)
    two = np.stack([data["/theta"], -data["/theta"] + 0.25], axis=1)
    data["/theta_pair"] = two
    rec.scalars("/theta_pair", t, two, name=["a", "b"], color=[[255, 0, 0], [0, 0, 255]])
    rec.text("/summary", "# Summary\n\nok")
    saved = rec.save(out)
    assert saved == out.resolve()
    return saved, data


def test_scalars_round_trip_exact(scalar_file):
    path, data = scalar_file
    t_ns_expected = np.round(data["t"] * 1e9).astype(np.int64)
    for entity in ["/theta", "/tau", "/tau_ext", "/power", "/energy", "/passivity/gp/energy"]:
        t_ns, v = read_scalars(path, entity)
        assert t_ns.dtype == np.int64 and v.dtype == np.float64
        assert v.shape == (N,)
        np.testing.assert_array_equal(t_ns, t_ns_expected)
        np.testing.assert_array_equal(v, data[entity])  # exact float64 round trip


def test_scalars_2d_round_trip(scalar_file):
    path, data = scalar_file
    t_ns, v = read_scalars(path, "/theta_pair")
    assert v.shape == (N, 2)
    np.testing.assert_array_equal(t_ns, np.round(data["t"] * 1e9).astype(np.int64))
    np.testing.assert_array_equal(v, data["/theta_pair"])


def test_time_conversion_is_rounded_not_truncated():
    t = np.arange(5000) / FS  # many of these are k*1e-3 with k*1e6 not exact in float
    ns = recmod.to_ns(t)
    np.testing.assert_array_equal(ns, np.arange(5000, dtype=np.int64) * 1_000_000)


def test_missing_entity_raises_keyerror_listing_paths(scalar_file):
    path, _ = scalar_file
    with pytest.raises(KeyError) as ei:
        read_scalars(path, "/does/not/exist")
    msg = str(ei.value)
    assert "/power" in msg and "/energy" in msg and "/passivity/gp/energy" in msg
    # an entity that exists but has no Scalars is also a KeyError
    with pytest.raises(KeyError):
        read_scalars(path, "/summary")


def test_entity_paths_lists_logged(scalar_file):
    path, _ = scalar_file
    paths = entity_paths(path)
    for p in ["/theta", "/tau", "/tau_ext", "/power", "/energy", "/passivity/gp/energy", "/summary"]:
        assert p in paths
    assert not any(p.startswith("/__properties") for p in paths)


def test_bad_shapes_rejected():
    rec = Recording("test_bad")
    with pytest.raises(ValueError):
        rec.scalars("/x", np.arange(10) / FS, np.zeros(9))
    with pytest.raises(ValueError):
        rec.scalars("/x", np.arange(10) / FS, np.zeros((10, 2)), name=["only-one"])
    rec.close()


def _world_recording(tmp_path: pathlib.Path, duration_s: float, max_rate_hz: float = 60.0):
    n = int(round(duration_s * FS))
    t = np.arange(n) / FS
    theta = 0.6 * np.sin(2 * np.pi * 0.7 * t)
    theta_m = theta + 0.1 * np.sin(2 * np.pi * 3 * t)
    mallet = np.column_stack([0.12 * np.ones(n), np.zeros(n), -0.05 * np.ones(n)])
    mallet[: n // 3] = np.nan  # parked / hidden
    probe = np.column_stack([0.1 * np.sin(theta), np.zeros(n), -0.1 * np.cos(theta)])
    rec = Recording("test_world", recording_name=f"world {duration_s}s")
    t0 = time.perf_counter()
    for p, v in [("/theta", theta), ("/theta_motor", theta_m), ("/tau", theta_m - theta),
                 ("/tau_ext", 0 * t), ("/power", theta * theta_m), ("/energy", np.cumsum(theta) / FS)]:
        rec.scalars(p, t, v)
    rec.actuator_world(t, theta, theta_m, mallet_pos=mallet, probe_pos=probe, max_rate_hz=max_rate_hz)
    out = rec.save(tmp_path / "world.rrd")
    return out, time.perf_counter() - t0, t, mallet


def _temporal_times(path: pathlib.Path, entity: str) -> np.ndarray:
    from rerun.chunk import RrdReader

    ts = [
        np.asarray(c.to_record_batch().column("sim_time").cast("int64").to_numpy(zero_copy_only=False))
        for c in RrdReader(path).stream()
        if c.entity_path == entity and not c.is_static
    ]
    return np.sort(np.concatenate(ts))


def test_actuator_world_entities_and_decimation(tmp_path):
    max_rate = 60.0
    out, _, t, mallet = _world_recording(tmp_path, duration_s=5.0, max_rate_hz=max_rate)
    paths = entity_paths(out)
    for p in ["/world", "/world/axis", "/world/base", "/world/link", "/world/link/bar",
              "/world/link/contact_site", "/world/rotor", "/world/rotor/ring",
              "/world/rotor/indicator", "/world/mallet", "/world/probe"]:
        assert p in paths, (p, paths)
    for entity in ["/world/link", "/world/rotor", "/world/mallet"]:
        tt = _temporal_times(out, entity)
        assert tt.size >= 2
        assert np.min(np.diff(tt)) >= 1e9 / max_rate - 1  # ns
        assert tt.size <= t[-1] * max_rate + 2
        assert tt.size >= 0.8 * t[-1] * max_rate  # not over-decimated
        # frames land on original sample times (exact ns)
        assert np.isin(tt, recmod.to_ns(t)).all()
    # scalars are NOT decimated
    t_ns, _ = read_scalars(out, "/theta")
    assert t_ns.size == t.size


def test_mallet_hidden_rows_are_empty(tmp_path):
    from rerun.chunk import RrdReader

    out, _, t, mallet = _world_recording(tmp_path, duration_s=3.0)
    lens, ts = [], []
    for c in RrdReader(out).stream():
        if c.entity_path == "/world/mallet" and not c.is_static:
            rb = c.to_record_batch()
            lens.append(np.diff(rb.column("Points3D:positions").offsets.to_numpy()))
            ts.append(rb.column("sim_time").cast("int64").to_numpy(zero_copy_only=False))
    lens_a, ts_a = np.concatenate(lens), np.concatenate(ts)
    idx = np.searchsorted(recmod.to_ns(t), ts_a)
    hidden = ~np.isfinite(mallet[idx]).all(axis=1)
    assert hidden.any() and (~hidden).any()
    np.testing.assert_array_equal(lens_a, np.where(hidden, 0, 1))


def test_decimation_indices():
    t = np.arange(10_000) / FS
    for rate in [60.0, 50.0, 30.0, 1000.0, 5000.0]:
        idx = recmod.decimation_indices(t, rate)
        assert idx[0] == 0
        assert np.min(np.diff(t[idx])) >= 1.0 / min(rate, FS) - 1e-12
    assert recmod.decimation_indices(t[:1], 60.0).tolist() == [0]


def test_rrd_verify(scalar_file, tmp_path):
    cli = _rerun_cli()
    if cli is None:
        pytest.skip("rerun CLI not found next to the Python interpreter or on PATH")
    out, _, _, _ = _world_recording(tmp_path, duration_s=2.0)
    for f in [scalar_file[0], out]:
        res = subprocess.run([cli, "rrd", "verify", str(f)], capture_output=True, text=True, timeout=60)
        assert res.returncode == 0, res.stdout + res.stderr


def test_default_blueprint_embedded(scalar_file):
    from rerun.chunk import RrdReader

    path, _ = scalar_file
    reader = RrdReader(path)
    bps = reader.blueprints()
    assert len(bps) == 1
    kinds, names, timeline = [], [], None
    for c in reader.stream(store=bps[0]):
        rb = c.to_record_batch()
        cols = rb.schema.names
        if "ViewBlueprint:class_identifier" in cols:
            kinds += [x[0] for x in rb.column("ViewBlueprint:class_identifier").to_pylist()]
        if "ViewBlueprint:display_name" in cols:
            names += [x[0] for x in rb.column("ViewBlueprint:display_name").to_pylist()]
        if "TimePanelBlueprint:timeline" in cols:
            timeline = rb.column("TimePanelBlueprint:timeline").to_pylist()[-1][0]
    # /theta + /theta_pair share a view; /tau + /tau_ext; /power; /energy + /passivity/gp/energy
    assert kinds.count("TimeSeries") == 4
    assert "TextDocument" in kinds
    assert timeline == "sim_time"
    assert any("Energy" in n for n in names) and any("Power" in n for n in names)


def test_default_blueprint_grouping():
    groups = {}
    for p in ["/theta", "/theta_motor", "/tau", "/tau_ext", "/power", "/energy", "/passivity/gp/energy", "/foo/x"]:
        groups.setdefault(blueprint._group_key(p), []).append(p)
    assert groups == {
        "theta": ["/theta", "/theta_motor"],
        "tau": ["/tau", "/tau_ext"],
        "power": ["/power"],
        "energy": ["/energy", "/passivity/gp/energy"],
        "foo": ["/foo/x"],
    }
    # no world: one column of time series, in the order theta, power
    root = default_blueprint(["/power", "/theta"], has_world=False).root_container
    assert type(root).__name__ == "Vertical"
    assert [type(c).__name__ for c in root.contents] == ["TimeSeriesView", "TimeSeriesView"]
    assert [c.name for c in root.contents] == ["Angles θ [rad]", "Power [W]"]
    # with the world: the 3D view beside the series
    root = default_blueprint(["/theta", "/power"], has_world=True).root_container
    assert [type(c).__name__ for c in root.contents] == ["Spatial3DView", "Vertical"]


def test_custom_blueprint_save_verifies(tmp_path):
    import rerun.blueprint as rrb

    rec = Recording("test_custom_bp")
    rec.scalars("/power", np.arange(100) / FS, np.ones(100))
    out = rec.save(tmp_path / "custom.rrd", blueprint=rrb.Blueprint(rrb.TimeSeriesView(origin="/")))
    t_ns, v = read_scalars(out, "power")  # leading slash optional
    assert t_ns.size == 100 and np.all(v == 1.0)
    cli = _rerun_cli()
    if cli is not None:
        res = subprocess.run([cli, "rrd", "verify", str(out)], capture_output=True, text=True, timeout=60)
        assert res.returncode == 0, res.stderr


def test_save_unwritable_dir_raises_and_leaves_nothing(tmp_path):
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("x")  # a file used as a directory: fails even for root
    rec = Recording("test_unwritable")
    rec.scalars("/power", np.arange(10) / FS, np.zeros(10))
    with pytest.raises(OSError, match="cannot write recording"):
        rec.save(blocker / "recording.rrd")
    with pytest.raises(OSError, match="cannot write recording"):
        rec.save(tmp_path / "missing_dir" / "recording.rrd")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not_a_dir"]
    # the data is still buffered: a retry to a good location works
    out = rec.save(tmp_path / "ok.rrd")
    assert read_scalars(out, "/power")[0].size == 10


def test_save_failure_inside_rerun_removes_temp(tmp_path, monkeypatch):
    rec = Recording("test_fail")
    rec.scalars("/power", np.arange(10) / FS, np.zeros(10))
    (tmp_path / "recording.rrd").write_bytes(b"old")

    def boom(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(rec.stream, "binary_stream", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        rec.save(tmp_path / "recording.rrd")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recording.rrd"]
    assert (tmp_path / "recording.rrd").read_bytes() == b"old"  # old file untouched


def test_save_replaces_existing_and_spawns_no_viewer(tmp_path, monkeypatch):
    def no_viewer(*a, **k):
        raise AssertionError("a viewer/server was started")

    for name in ["spawn", "connect_grpc", "serve_grpc"]:
        monkeypatch.setattr(rr.RecordingStream, name, no_viewer)
        monkeypatch.setattr(rr, name, no_viewer, raising=False)
    dest = tmp_path / "recording.rrd"
    dest.write_bytes(b"stale")
    rec = Recording("test_replace")
    rec.scalars("/energy", np.arange(50) / FS, np.arange(50.0))
    out = rec.save(dest)
    assert out == dest.resolve()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recording.rrd"]
    np.testing.assert_array_equal(read_scalars(dest, "/energy")[1], np.arange(50.0))
    # no rerun child process of this test process
    me = str(os.getpid())
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().split()
        except OSError:
            continue
        if fields[3] == me:
            assert "rerun" not in fields[1], fields[1]
    with pytest.raises(RuntimeError):
        rec.scalars("/energy", np.arange(5) / FS, np.zeros(5))  # saved recordings are closed


def test_two_recordings_in_one_process_are_independent(tmp_path):
    a, b = Recording("app_a"), Recording("app_b")
    a.scalars("/theta", np.arange(10) / FS, np.zeros(10))
    b.scalars("/tau", np.arange(20) / FS, np.ones(20))
    pa, pb = a.save(tmp_path / "a.rrd"), b.save(tmp_path / "b.rrd")
    assert "/tau" not in entity_paths(pa) and "/theta" not in entity_paths(pb)
    assert read_scalars(pb, "/tau")[0].size == 20


def test_context_manager(tmp_path):
    with Recording("test_ctx") as rec:
        rec.scalars("/power", np.arange(10) / FS, np.zeros(10))
        out = rec.save(tmp_path / "ctx.rrd")
    assert read_scalars(out, "/power")[1].size == 10


def test_same_seed_same_recording_by_rerun_compare(tmp_path):
    """A scenario's recording id comes from its seed, and the same seed records the same data
    (``rerun rrd compare``); a different seed does not.  Byte equality is out of reach: Rerun
    gives blueprints ids of their own and stamps the start time."""
    from scenarios import identify
    from scenarios.report import identify as identify_report

    assert Recording("a", key="seed=1").recording_id == Recording("a", key="seed=1").recording_id
    assert Recording("a", key="seed=1").recording_id != Recording("a", key="seed=2").recording_id
    cli = _rerun_cli()
    if cli is None:
        pytest.skip("rerun CLI not found next to the Python interpreter or on PATH")
    paths = {}
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        (tmp_path / name).mkdir()
        identify_report.present(identify.run_identify(identify.IdentifyConfig(seed=seed, duration=4.0, passes=1)),
                         tmp_path / name)
        paths[name] = str(tmp_path / name / "recording.rrd")

    def compare(x, y):
        return subprocess.run([cli, "rrd", "compare", "--unordered", paths[x], paths[y]], capture_output=True,
                              text=True, timeout=120).returncode

    assert compare("a", "b") == 0
    assert compare("a", "c") != 0
