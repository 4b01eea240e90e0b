"""The documentation: the variable tables of docs/variables.md are the ones the model
descriptions generate, README.md stays short, and every repository path (docs/, scripts/, ...)
and relative link that README.md and docs/*.md cite exists."""
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from docs_tables import block  # noqa: E402
from variables_table import table  # noqa: E402

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TOP = ("docs", "scripts", "tests", "src", "fmi2", "plant", "fmu-build", "benches", "fuzz", "modelDescription")


@pytest.mark.parametrize("model", ["MfoscPlanar2R", "Planar2RArm"])
def test_variable_table_is_current(model):
    generated = table(str(ROOT / "modelDescription" / f"{model}.xml"))
    doc = (ROOT / "docs" / "variables.md").read_text()
    assert block(doc, f"variables_{model}").strip() == generated.strip(), (
        f"docs/variables.md's {model} table is stale: rewrite it with scripts/update_variable_tables.py")


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 250, f"README.md has {len(lines)} lines; move detail into docs/"


def cited_paths(text):
    """The repository paths (docs/..., scripts/..., and those of the other top-level folders) a
    Markdown text cites: in code spans, in link targets, or bare, without a trailing anchor or
    punctuation."""
    return set(re.findall(rf"(?<![\w./-])((?:{'|'.join(TOP)})/[\w./-]*\w)", text))


def test_cited_paths_exist():
    missing = []
    for doc in DOCS:
        text = doc.read_text()
        for path in sorted(cited_paths(text)):
            if not (ROOT / path).exists():
                missing.append(f"{doc.relative_to(ROOT)}: {path}")
        # relative links inside docs/ ([sampling.md](sampling.md), [closed loop](closed_loop.png))
        for target in re.findall(r"\]\(([^)#\s]+)", text):
            if "://" in target:
                continue
            if not (doc.parent / target).exists():
                missing.append(f"{doc.relative_to(ROOT)}: link {target}")
    assert not missing, "cited paths that do not exist:\n" + "\n".join(missing)
