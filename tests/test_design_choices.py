"""Every **[choice: <name>]** marker of the code is listed in DESIGN.md's index of choices.

A choice is a place where the package decides what the paper leaves open (or gets
wrong), or a calibration (starts, constants). The code marks each where it is made,
``[choice: <name>]`` with a short stable kebab-case name; DESIGN.md marks it in its text
and lists it in section 13 ("Choices, by name") with the files that mark it. These tests
fail on a marker without a name, on a name missing from the index, and on a file that
marks a choice its index row does not name.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CODE_DIRS = ("gtp_env", "agents", "baselines", "gtp_udrive", "benchmarks", "configs")
"""Where the code lives (``tests/`` is not scanned: a test may cite a choice)."""
SUFFIXES = (".py", ".yaml", ".yml")
MARKER = re.compile(r"\[choice(?P<rest>[^\]\n]*)\]")
"""``[choice`` up to its closing bracket, on one line."""
NAME = re.compile(r"^: ([a-z0-9]+(?:-[a-z0-9]+)*)$")
"""What a well-formed marker holds after ``choice``: ``: <kebab-case name>``."""
INDEX_HEADING = "## 13. Choices, by name"
ROW = re.compile(r"^\| `(?P<name>[a-z0-9-]+)` \| (?P<where>[^|]*) \| (?P<what>[^|]+) \|$")


def markers(text: str) -> list[tuple[int, str | None, str]]:
    """``(line, name or None, marker text)`` of every ``[choice`` in ``text``; None for a
    marker without a well-formed name (``[choice]``, free text, a marker split over lines)."""
    out = []
    for m in re.finditer(r"\[choice", text):
        line = text.count("\n", 0, m.start()) + 1
        full = MARKER.match(text, m.start())
        rest = full.group("rest") if full else None
        name = NAME.match(rest) if rest is not None else None
        snippet = full.group(0) if full else text[m.start() : m.start() + 40].split("\n")[0]
        out.append((line, name.group(1) if name else None, snippet))
    return out


def code_markers(root: Path = ROOT) -> dict[str, list[tuple[str, int]]]:
    """Every named marker of the code: ``{name: [(file, line), ...]}``; raises on an
    unnamed one, listing them all."""
    found: dict[str, list[tuple[str, int]]] = {}
    bad = []
    for top in CODE_DIRS:
        for path in sorted((root / top).rglob("*")):
            if path.suffix not in SUFFIXES or not path.is_file():
                continue
            rel = path.relative_to(root).as_posix()
            for line, name, snippet in markers(path.read_text(encoding="utf-8")):
                if name is None:
                    bad.append(f"{rel}:{line}: {snippet!r}")
                else:
                    found.setdefault(name, []).append((rel, line))
    if bad:
        raise AssertionError(
            "choice markers without a name; write [choice: <kebab-case-name>] on one line and "
            "list the name in DESIGN.md section 13:\n  " + "\n  ".join(bad)
        )
    return found


def design_index(text: str) -> dict[str, set[str]]:
    """The index of DESIGN.md: ``{name: files of its row}``; raises on a duplicate name."""
    assert INDEX_HEADING in text, f"DESIGN.md has no section {INDEX_HEADING!r}"
    section = text.split(INDEX_HEADING, 1)[1].split("\n## ", 1)[0]
    index: dict[str, set[str]] = {}
    for row in section.splitlines():
        m = ROW.match(row)
        if m:
            assert m["name"] not in index, f"DESIGN.md index lists {m['name']!r} twice"
            index[m["name"]] = set(re.findall(r"`([^`]+)`", m["where"]))
    return index


@pytest.fixture(scope="module")
def design() -> str:
    return (ROOT / "DESIGN.md").read_text(encoding="utf-8")


def test_every_code_marker_is_named_and_listed(design):
    """Each named marker in the code is in DESIGN.md's index, whose row names its file."""
    index = design_index(design)
    missing, unlisted = [], []
    for name, places in sorted(code_markers().items()):
        if name not in index:
            missing.append(f"{name} ({places[0][0]}:{places[0][1]})")
            continue
        for rel, line in places:
            if rel not in index[name]:
                unlisted.append(f"{name}: {rel}:{line} is not in its row")
    assert not missing, f"choices missing from DESIGN.md section 13: {missing}"
    assert not unlisted, "\n".join(unlisted)


def test_design_indexes_what_it_marks(design):
    """DESIGN.md's own named markers are in its index, and a row that names no file
    (``(this file)``) is marked in DESIGN.md's text. (A row may name a file whose marker
    is not committed yet: the code's side is the test above.)"""
    index = design_index(design)
    body = design.split(INDEX_HEADING, 1)[0]
    named = {name for _, name, _ in markers(body) if name}
    # markers in DESIGN.md's text that are not named are prose about markers, not choices
    assert named <= set(index), f"marked in DESIGN.md, not indexed: {sorted(named - set(index))}"
    only_here = sorted(n for n, files in index.items() if not files and n not in named)
    assert not only_here, f"rows of no file, not marked in DESIGN.md either: {only_here}"


def test_marker_parser():
    """The parser takes a named marker and refuses the others (so the scan can fail)."""
    text = (
        "a **[choice: rear-semi-axis]** b\n"
        "c **[choice]** d\n"
        "e [choice: the signed Menger curvature] f\n"
        "g [choice:\nsplit-name] h\n"
        "i [choice: Bad_Name] j\n"
    )
    got = [(line, name) for line, name, _ in markers(text)]
    assert got == [(1, "rear-semi-axis"), (2, None), (3, None), (4, None), (6, None)]


def test_the_scan_sees_the_known_markers():
    """The scan reaches Python and YAML files in every code folder."""
    found = code_markers()
    assert "gtp_env/geometry/ellipse.py" in {f for f, _ in found["rear-semi-axis"]}
    assert {f for f, _ in found["case2-starts"]} == {"configs/scenarios/case2.yaml"}
    assert any(f.startswith("baselines/") for places in found.values() for f, _ in places)
