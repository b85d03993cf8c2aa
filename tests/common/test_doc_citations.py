"""Every document the code and the docs cite by name (`SPEC.md 3.7`, `docs/ZENOH.md`) is in the repository."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CITED = re.compile(r"(?<![\w/.-])((?:docs/)?[A-Z][A-Z_]*\.md)\b")
SOURCES = ("swarical", "planner", "sensing", "agent", "orchestrator", "deploy", "bench", "tests", "docs")


def test_every_cited_document_exists():
    files = [REPO / "README.md", *(p for d in SOURCES for p in (REPO / d).rglob("*") if p.suffix in {".py", ".md",
                                                                                                      ".sh", ".yaml"})]
    missing = set()
    cited = 0
    for path in files:
        for name in CITED.findall(path.read_text(errors="replace")):
            cited += 1
            if not ((REPO / name).is_file() or (REPO / "docs" / name).is_file()):
                missing.add(f"{path.relative_to(REPO)} cites {name}")
    assert cited > 20, "the pattern found too few citations to mean anything"
    assert not missing, sorted(missing)
