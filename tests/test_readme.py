"""The README a newcomer reads first (issue 20): short, and every path it names exists."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: Issue 20: "The README is at most 150 lines".
MAX_LINES = 150
#: Markdown links and images with a relative target: ](path) or ](path#anchor).
LINK = re.compile(r"\]\((?!https?://|#)([^)#\s]+)(?:#[^)]*)?\)")
#: Back-quoted paths of the repository's own files and folders, e.g. `models/arm2.xml`.
CODE_PATH = re.compile(r"`((?:models|testbed|learning|controllers|scenarios|tests|benchmarks|docs|examples)/[\w./-]*)`")


def _missing(text: str) -> list[str]:
    targets = set(LINK.findall(text)) | {p.rstrip("/") for p in CODE_PATH.findall(text)}
    return sorted(t for t in targets if not (ROOT / t).exists())


def test_the_readme_is_at_most_150_lines():
    n = len(README.read_text().splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines; issue 20 allows {MAX_LINES}: move detail into docs/"


def test_every_path_the_readme_names_exists():
    assert _missing(README.read_text()) == []


def test_the_path_check_catches_a_planted_dead_link():
    planted = "See [the design](docs/no-such-file.md) and `learning/no_such_module.py`; [ok](docs/cli.md)."
    assert _missing(planted) == ["docs/no-such-file.md", "learning/no_such_module.py"]


def test_the_readme_keeps_the_seven_claims():
    rows = re.findall(r"^\| (C\d) \|", README.read_text(), flags=re.M)
    assert rows == [f"C{i}" for i in range(1, 8)], rows


# Issue 20: "every number in it is one that `sea reproduce` or a benchmark prints".  The
# printout of the full `sea reproduce` is kept in docs/reproduce/ (docs/reproduce/README.md);
# benchmarks' printouts are recorded in the pages the README's rows link.
REPORT = ROOT / "docs" / "reproduce" / "REPORT.md"
RECORDS = [ROOT / "docs" / n for n in ("learning.md", "modes.md", "passivity.md", "sweeps.md", "arm.md", "results.md")]
RECORDS.append(ROOT / "benchmarks" / "README.md")
NUMBER = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?(?:e-?\d+)?)(\s*%)?")
#: relative difference allowed between the quick run's decimals and the full printout's
QUICK_RTOL = 0.05


def _table_rows(text: str, first_cell: str) -> list[list[str]]:
    """The body rows of the markdown table whose header's first cell is ``first_cell``."""
    lines, rows, inside = text.splitlines(), [], False
    for k, line in enumerate(lines):
        if line.startswith("|") and [c.strip() for c in line.strip("|").split("|")][0] == first_cell \
                and k + 1 < len(lines) and lines[k + 1].startswith("|---"):
            inside = True
            continue
        if inside and line.startswith("|---"):
            continue
        if inside and line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif inside:
            break
    return rows


def _numbers(text: str) -> list[tuple[str, bool]]:
    """(number as written, followed by %) for each number in ``text``, the claim labels (C1) and
    file names left out."""
    text = re.sub(r"`[^`]*`|\bC\d\b|\[[^\]]*\]\([^)]*\)", " ", text)
    return [(m.group(1), bool(m.group(2))) for m in NUMBER.finditer(text)]


def _values(text: str) -> list[float]:
    return [float(n) for n, _ in _numbers(text)] + [float(n) / 100 for n, pct in _numbers(text) if pct]


def _matches(written: str, percent: bool, values: list[float]) -> bool:
    """Does the number as written round from one of ``values`` (a percentage also from a share)?"""
    x = float(written)
    if "e" in written:
        digits = len(written.split("e")[0].replace(".", "")) - 1
        return any(v != 0 and f"{v:.{digits}e}" == f"{x:.{digits}e}" for v in values)
    decimals = len(written.split(".")[1]) if "." in written else 0
    candidates = values + ([100 * v for v in values] if percent else [])
    return any(abs(round(v, decimals) - x) < 1e-9 for v in candidates)


def _blocks(text: str) -> list[list[float]]:
    """The values of each paragraph or table of a page (blank-line separated)."""
    return [_values(b) for b in re.split(r"\n\s*\n", text) if b.strip()]


def unbacked_numbers(readme: str, report: str, records: list[str]) -> list[str]:
    """'ROW: numbers' for every clause of the README's two tables whose numbers no source
    states together: the claims C2-C7 from the same row of the printout; C1 and the rows past
    the paper each clause (split at ';') from one paragraph or table of the printout or of a
    benchmark's record, all its numbers in that one block (a number found somewhere in a
    long page is no evidence)."""
    claims = {r[0]: r for r in _table_rows(report, "#")}
    blocks = [v for t in (report, *records) for v in _blocks(t)]
    out = []

    def backed(clause, sources):
        nums = _numbers(clause)
        return not nums or any(all(_matches(n, pct, v) for n, pct in nums) for v in sources)

    rows = [(r[0], r[-1]) for r in _table_rows(readme, "#")] + [(r[0][:40], r[-1]) for r in
                                                                _table_rows(readme, "measured")]
    for label, cell in rows:
        if label in claims and label != "C1":
            row = [_values(" ".join(claims[label][1:]))]
            out += [f"{label}: {n}" for n, pct in _numbers(cell) if not _matches(n, pct, row[0])]
            continue
        for clause in re.split(r";\s*", cell):
            if not backed(clause, blocks):
                out.append(f"{label}: {' '.join(n for n, _ in _numbers(clause))}")
    return out


def test_every_number_in_the_readme_tables_is_printed_by_reproduce_or_a_benchmark():
    records = [p.read_text() for p in RECORDS]
    assert unbacked_numbers(README.read_text(), REPORT.read_text(), records) == []


def test_a_planted_stale_number_is_found():
    readme, report = README.read_text(), REPORT.read_text()
    records = [p.read_text() for p in RECORDS]
    c4 = next(line for line in readme.splitlines() if line.startswith("| C4 |"))
    stale = c4.replace("gp-sgn 0.022", "gp-sgn 0.019")
    assert stale != c4
    assert unbacked_numbers(readme.replace(c4, stale), report, records) == ["C4: 0.019"]
    # a number of another row does not back this one: C5's 0.114 is not C4's
    assert unbacked_numbers(readme.replace(c4, c4.replace("analytic 0.127", "analytic 0.114")), report,
                            records) == ["C4: 0.114"]
    past = next(line for line in readme.splitlines() if "payload modes found without labels" in line)
    assert unbacked_numbers(readme.replace(past, past.replace("96.8 %", "97.7 %")), report, records) == [
        "payload modes found without labels, with: 97.7 94.6"]


def drift(quick: str, full: str, rtol: float = QUICK_RTOL) -> list[str]:
    """'ROW: ...' wherever the claims C2-C7 of two REPORTs differ: in their words, or in a
    decimal by more than ``rtol`` (integers are the protocol's counts, which quick mode
    shortens).  tests/scenarios/test_reproduce.py runs it on the suite's `sea reproduce --quick`."""
    def split(cell):
        words = NUMBER.sub("#", cell)
        return words, [float(n) for n, _ in _numbers(cell) if "." in n or "e" in n]

    q, f = ({r[0]: r[-1] for r in _table_rows(t, "#")} for t in (quick, full))
    out = []
    for label in [f"C{i}" for i in range(2, 8)]:
        (wq, nq), (wf, nf) = split(q[label]), split(f[label])
        if wq != wf or len(nq) != len(nf):
            out.append(f"{label}: the words differ")
            continue
        out += [f"{label}: {a} against {b}" for a, b in zip(nq, nf) if abs(a - b) > rtol * max(abs(b), 1e-12)]
    return out


def test_the_drift_check_catches_a_planted_change():
    full = REPORT.read_text()
    c3 = next(line for line in full.splitlines() if line.startswith("| C3 |"))
    assert drift(full, full) == []
    assert drift(full.replace(c3, c3.replace("0.0515", "0.0600")), full) == ["C3: 0.06 against 0.0515"]
    assert drift(full.replace(c3, c3.replace("0.0515", "0.0520")), full) == []  # within 5 %
    assert drift(full.replace(c3, c3.replace("with", "without")), full) == ["C3: the words differ"]
