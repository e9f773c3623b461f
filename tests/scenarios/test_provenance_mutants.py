"""Tests of ``scenarios/cli/provenance.py`` written against mutants that survived (issue 22,
docs/testing.md): planted directories, checked against docs/cli.md section 2."""
from __future__ import annotations

from scenarios.cli.provenance import describe_foreign, foreign_paths, read_record, write_record


def test_append_files_are_proven_by_name_whether_or_not_they_existed_when_recorded(tmp_path):
    """Kills the loop over ``append`` emptied in ``write_record`` and ``_proven``'s append rule
    negated: a journal that grows after the record is written (existing then or created
    later) is a run's own; a file the record does not name is foreign."""
    (tmp_path / "journal.jsonl").write_text("1\n")
    (tmp_path / "summary.json").write_text("{}")
    rec = write_record(tmp_path, "test", append=("journal.jsonl", "later.jsonl"))
    assert rec["files"]["journal.jsonl"] == {"append": True} and rec["files"]["later.jsonl"] == {"append": True}
    (tmp_path / "journal.jsonl").write_text("1\n2\n3\n")  # grew
    (tmp_path / "later.jsonl").write_text("x\n")  # created after the record
    assert foreign_paths(tmp_path) == []
    (tmp_path / "mine.txt").write_text("x")
    assert foreign_paths(tmp_path) == ["mine.txt"]


def test_a_foreign_folder_is_named_once_not_file_by_file(tmp_path):
    """Kills ``descend`` entering a folder the record does not name: the refusal names the
    folder ("b/", as in ``describe_foreign``'s "a.txt, b/ and 3 more"), not each file in it."""
    (tmp_path / "a.txt").write_text("a")
    write_record(tmp_path, "test")
    (tmp_path / "b").mkdir()
    for i in range(3):
        (tmp_path / "b" / f"{i}.txt").write_text("x")
    assert foreign_paths(tmp_path) == ["b/"]
    assert describe_foreign(["a", "b/", "c", "d"]) == "a, b/, c, d"
    assert describe_foreign(["a", "b/", "c", "d", "e", "f"]) == "a, b/, c, d and 2 more"
    assert read_record(tmp_path)["dirs"] == []
