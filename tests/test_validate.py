"""`fmpy validate` on both packaged FMUs: schema, names, start values, causality and
variability combinations, units, and ModelStructure."""
import pytest
from fmpy.validation import validate_fmu

from conftest import CONTROLLER_FMU, PLANT_FMU, _require


@pytest.mark.parametrize("path", [CONTROLLER_FMU, PLANT_FMU], ids=lambda p: p.stem)
def test_fmpy_validate_finds_no_problem(path):
    problems = validate_fmu(str(_require(path)))
    assert problems == [], problems
