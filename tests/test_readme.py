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
