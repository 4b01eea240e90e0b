"""Shared fixtures of the Python tests: the packaged FMUs under target/fmu/.

The README's test command builds them first (`cargo run -p fmu-build`); a missing FMU is an
error, not a skip.
"""
import shutil
import sys
from pathlib import Path

import fmpy
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT / "scripts"))
from cosim import CONTROLLER_FMU, PLANT_FMU  # noqa: E402  (one definition of where the FMUs are)


def _require(path):
    if not path.is_file():
        pytest.fail(f"{path} is missing: build the FMUs with `cargo run -p fmu-build` first", pytrace=False)
    return path


class Unzipped:
    """An extracted FMU: its model description, directory and variables by name."""

    def __init__(self, path):
        self.path = str(_require(path))
        self.md = fmpy.read_model_description(self.path)
        self.dir = fmpy.extract(self.path)
        self.vars = {v.name: v for v in self.md.modelVariables}

    def vr(self, name):
        return self.vars[name].valueReference

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(scope="session")
def controller_fmu():
    u = Unzipped(CONTROLLER_FMU)
    yield u
    u.close()


@pytest.fixture(scope="session")
def plant_fmu():
    u = Unzipped(PLANT_FMU)
    yield u
    u.close()
