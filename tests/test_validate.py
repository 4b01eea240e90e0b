"""`fmpy validate` on both packaged FMUs: schema, names, start values, causality and
variability combinations, units, and ModelStructure."""
import pytest
from fmpy.validation import validate_fmu

from conftest import CONTROLLER_FMU, PLANT_FMU, _require


@pytest.mark.parametrize("path", [CONTROLLER_FMU, PLANT_FMU], ids=lambda p: p.stem)
def test_fmpy_validate_finds_no_problem(path):
    problems = validate_fmu(str(_require(path)))
    assert problems == [], problems


def test_controller_documentation_has_the_bode_plot_of_the_default_weights():
    import re
    import zipfile

    from cosim import CONTROLLER_FMU
    with zipfile.ZipFile(CONTROLLER_FMU) as z:
        index = z.read("documentation/index.html").decode()
        svg = z.read("documentation/weights_bode.svg").decode()
    assert '<img src="weights_bode.svg"' in index
    assert svg.count("<polyline") == 8          # s-domain and Tustin curve of four weights
    coords = [float(v) for v in re.findall(r"(-?\d+\.\d+)", " ".join(re.findall(r'points="([^"]*)"', svg)))]
    assert coords and min(coords) >= 0.0 and max(coords) <= 640.0   # every point on the canvas
