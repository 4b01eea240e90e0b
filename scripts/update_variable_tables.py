"""Rewrite the variable tables of docs/variables.md from the checked-in model descriptions
(after `cargo run -p fmu-build -- --update`). Each table lives between the markers
`<!-- variables_<model>:begin/end -->` (scripts/docs_tables.py); tests/test_readme.py checks
that they are current.

Usage: .venv/bin/python scripts/update_variable_tables.py
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from docs_tables import splice  # noqa: E402
from variables_table import table  # noqa: E402

MODELS = ("MfoscPlanar2R", "Planar2RArm")
DOC = ROOT / "docs" / "variables.md"


def main():
    for model in MODELS:
        splice(DOC, f"variables_{model}", table(str(ROOT / "modelDescription" / f"{model}.xml")))


if __name__ == "__main__":
    main()
