"""Rewrite the README's variable tables from the model descriptions (after `fmu-build --update`).

Usage: .venv/bin/python scripts/update_readme_tables.py
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from variables_table import table  # noqa: E402


def replace_table(text, heading, new):
    """Replace the first Markdown table after `heading` by `new`."""
    start = text.index(heading)
    lines = text[start:].splitlines(keepends=True)
    offset = start
    for ln in lines:
        if ln.startswith("|"):
            break
        offset += len(ln)
    end = offset
    for ln in text[offset:].splitlines(keepends=True):
        if not ln.startswith("|"):
            break
        end += len(ln)
    return text[:offset] + new.rstrip("\n") + "\n" + text[end:]


def main():
    readme = ROOT / "README.md"
    text = readme.read_text()
    for model, heading in (("MfoscPlanar2R", "### MfoscPlanar2R"), ("Planar2RArm", "### Planar2RArm")):
        text = replace_table(text, heading, table(str(ROOT / "modelDescription" / f"{model}.xml")))
    readme.write_text(text)


if __name__ == "__main__":
    main()
