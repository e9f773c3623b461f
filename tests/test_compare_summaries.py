"""tools/compare_summaries.py, the before/after check of `sea reproduce` summaries (issue 20):
it passes two out dirs that differ only in wall times, versions and their own paths, and
names a planted changed leaf, a missing key and a missing scenario."""
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from compare_summaries import compare, main  # noqa: E402


def _out(root: Path, summaries: dict) -> Path:
    for name, s in summaries.items():
        (root / name).mkdir(parents=True)
        (root / name / "summary.json").write_text(json.dumps(s))
    return root


def _summary(root: Path, rms=0.022, seconds=1.0):
    return {"stiffness": {"feedforward": {"gp": {"rms_line_error": rms, "wall_time_s": seconds}},
                          "models": {"gp": str(root.resolve() / "classify" / "model.npz")},
                          "versions": {"numpy": "2.4" if seconds == 1.0 else "2.5"}}}


def test_runs_that_differ_only_in_times_versions_and_their_paths_are_identical(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _out(a, _summary(a)), _out(b, _summary(b, seconds=7.5))
    assert compare(a, b) == {"stiffness": []}
    assert main(["x", str(a), str(b)]) == 0


def test_a_planted_change_a_missing_key_and_a_missing_scenario_are_named(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    before = _summary(a)
    before["stiffness"]["extra"] = 1
    _out(a, {**before, "arm": {"samples": 660}})
    _out(b, _summary(b, rms=0.023))
    diffs = compare(a, b)
    assert diffs["stiffness"] == [("/extra", "only in before"), ("/feedforward/gp/rms_line_error", "0.022 vs 0.023")]
    assert diffs["arm"] == [("", "no summary.json under the second out dir")]
    assert main(["x", str(a), str(b)]) == 1
    assert "rms_line_error: 0.022 vs 0.023" in capsys.readouterr().out


def test_bad_arguments_get_one_line_and_status_2(tmp_path, capsys):
    assert main(["x", str(tmp_path / "nowhere"), str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
