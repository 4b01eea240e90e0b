"""The controller FMU computes what it computed when tests/regression/planar2r.npz was recorded
(scripts/regression.py): one short run per law and feature, every torque and diagnostic within
1e-9 of the recording relative to its scale. A refactoring keeps this; a change meant to change
the outputs re-records it (`scripts/regression.py --record`) and says so in its commit."""
import numpy as np
import pytest
from regression import CASES, COLUMNS, RECORDING, differences, run_case

# Relative to max(1, |recording|): far above the rounding of one reordered sum (1e-16), far below
# any change of the law (a torque that differs by 1e-9 N m is not a different controller).
TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def recording():
    with np.load(RECORDING) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_outputs_agree_with_the_recording(case, recording):
    key = case[0]
    recorded = {k: v for k, v in recording.items() if k.startswith(f"{key}/")}
    assert sorted(recorded) == sorted(f"{key}/{c}" for c in COLUMNS)
    now = {f"{key}/{c}": v for c, v in run_case(case).items()}
    diff = differences(recorded, now)
    bad = {k: d for k, d in diff.items() if d is None or not d <= TOLERANCE}
    assert not bad, f"outputs differ from {RECORDING.name}: {bad}"
