"""The documentation site builds with ``mkdocs build --strict`` (broken links, anchors,
snippets or API references fail it), nothing the project ships points outside it, and its
test command is one line wherever it is written."""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.commands.build import build
from mkdocs.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def test_mkdocs_build_strict(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # pymdownx.snippets reads its base paths from here
    config = load_config(str(ROOT / "mkdocs.yml"), site_dir=str(tmp_path / "site"), strict=True)
    build(config)
    site = tmp_path / "site"
    for page in ("index.html", "guide/evaluate/index.html", "reference/configuration/index.html"):
        assert (site / page).is_file(), page
    evaluate = (site / "guide" / "evaluate" / "index.html").read_text()
    assert "-1163.89" in evaluate  # the generated reproduction table is included
    api = (site / "reference" / "api" / "index.html").read_text()
    assert "minimize" in api  # mkdocstrings rendered the optimisers' docstrings


FOLDERS = {
    "docs": "*.md",
    "gaitlab": "*.py",
    "conf": "*.yaml",
    "tests": "*.py",
    "hydra_plugins": "*.py",
    "plugins": "*.[mp][dy]",
    "examples": "*.py",
}


def shipped_text_files() -> list[Path]:
    """README, changelog, docs, code, configs, tests and plug-ins (not this file)."""
    files = [ROOT / "README.md", ROOT / "mkdocs.yml"]
    for folder, pattern in FOLDERS.items():
        files += sorted((ROOT / folder).rglob(pattern))
    here = Path(__file__).resolve()
    return [f for f in files if "build" not in f.relative_to(ROOT).parts and f != here]


def test_nothing_points_outside_the_repository_or_dates_a_change():
    """The history goes to CHANGELOG.md, which is not scanned."""
    outside = re.compile(r"\.\./shared|PAPER-NOTES|the issue\b|issue \d+", re.I)
    dated = re.compile(r"\b\d{1,2} Dec(ember)? 20\d\d|\b(since|until|up to) \d{1,2} Dec\b", re.I)
    offenders = []
    for path in shipped_text_files():
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if outside.search(line) or dated.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_the_test_command_is_the_same_everywhere():
    """The README's Quick start, Getting started, Contributing and CI run one test command."""
    ci = (ROOT / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert ci.startswith("pip install uv && ") and ci.endswith(" && pytest gaitlab/tests")
    for page in ("README.md", "docs/getting-started.md", "docs/contributing.md"):
        assert ci in (ROOT / page).read_text().splitlines(), page
