"""docs/architecture.md matches the code: every file, folder and function it names exists."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

TOP = Path(__file__).resolve().parents[2]
DOC = TOP / "docs" / "architecture.md"
# `path/file.py`: `name`, `Class.method`, ...   (names bound to the path before them)
REF = re.compile(r"`([\w/]+(?:\.py|/))`(?::\s*((?:`[\w.]+`(?:,\s*|\s+and\s+)?)+))?")


def references() -> list[tuple[str, list[str]]]:
    refs = []
    for line in DOC.read_text().splitlines():
        for m in REF.finditer(line):
            names = re.findall(r"`([\w.]+)`", m.group(2) or "")
            refs.append((m.group(1), names))
    return refs


def defined_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
            if isinstance(node, ast.ClassDef):
                names |= {f"{node.name}.{n.name}" for n in node.body if isinstance(n, ast.FunctionDef)}
    return names


def test_the_document_names_things():
    assert len(references()) > 30


@pytest.mark.parametrize("path, names", references(), ids=lambda v: v if isinstance(v, str) else None)
def test_reference_exists(path, names):
    target = TOP / path
    assert target.exists(), f"docs/architecture.md names {path}, which does not exist"
    if names:
        missing = set(names) - defined_names(target)
        assert not missing, f"docs/architecture.md: {path} defines no {sorted(missing)}"
