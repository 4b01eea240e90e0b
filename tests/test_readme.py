"""The README's variable tables are the ones the model descriptions generate."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from variables_table import table  # noqa: E402


@pytest.mark.parametrize("model", ["MfoscPlanar2R", "Planar2RArm"])
def test_readme_variable_table_is_current(model):
    generated = table(str(ROOT / "modelDescription" / f"{model}.xml"))
    readme = (ROOT / "README.md").read_text()
    assert generated in readme, f"README's {model} table is stale: regenerate it with scripts/variables_table.py"
