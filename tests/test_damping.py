"""Optimal damping (damping = optimal, thesis Section 6.3 / Theorem 6.1 in the working form of
docs/design.md, "Optimal damping") in closed loop with the plant FMU, at 10 ms, against the
best fixed lambda of the sweep in docs/design.md (0.5 on the circle, 1 on the bang-bang
reference), with the published lambda checked against its allowed range."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from cosim import CONTROLLER_FMU, Slave  # noqa: E402
from scenarios import T_EXC, run_controller_case  # noqa: E402

OPTIMAL = {"damping": 2}
RANGE = (0.5, 10.0)   # the default [lambda_min_allowed, lambda_max_allowed]


@pytest.fixture(scope="module")
def runs():
    cases = {
        "circle_fixed": ("circle", {"lambda_fixed": 0.5}),
        "circle_optimal": ("circle", OPTIMAL),
        "bang_fixed": ("bang", {"lambda_fixed": 1.0}),
        "bang_optimal": ("bang", OPTIMAL),
    }
    return {key: run_controller_case((key, key, kind, 0.01, params, {})) for key, (kind, params) in cases.items()}


@pytest.mark.parametrize("kind", ["circle", "bang"])
def test_optimal_damping_tracks_within_1_2x_of_the_best_fixed_lambda(runs, kind):
    fixed, _ = runs[f"{kind}_fixed"]
    optimal, _ = runs[f"{kind}_optimal"]
    assert not optimal["diverged"] and optimal["mode_control"]
    # the target: RMS tracking error at most 1.2 x that of the best fixed lambda
    assert optimal["rms"] <= 1.2 * fixed["rms"], (optimal["rms"], fixed["rms"])


def test_lambda_is_published_within_its_range_and_fixed_lambda_is_reported_as_set(runs):
    _, fixed = runs["circle_fixed"]
    control = fixed["t"] >= T_EXC
    assert np.all(fixed["lambda"] == 0.5)
    for key in ("circle_optimal", "bang_optimal"):
        _, run = runs[key]
        lam = run["lambda"][run["t"] >= T_EXC]
        assert np.all(np.isfinite(lam)) and lam.min() >= RANGE[0] and lam.max() <= RANGE[1], (lam.min(), lam.max())
    assert control.any()


@pytest.mark.parametrize("params, part", [
    ({"lambda_min_allowed": 0.0}, "parameter lambda_min_allowed = 0 must be > 0 with damping = optimal"),
    ({"lambda_max_allowed": 0.2}, "parameter lambda_max_allowed = 0.2 must be finite and >= lambda_min_allowed"),
    ({"delta_d": 0.0}, "parameter delta_d = 0 must be > 0 (rad/s) with damping = optimal"),
    ({"damping_w3_gain": 0.0}, "parameter damping_w3_gain = 0 must be > 0 with damping = optimal"),
])
def test_impossible_damping_parameters_are_refused_at_initialization(params, part):
    s = Slave(CONTROLLER_FMU, f"damping_{next(iter(params))}", {**OPTIMAL, **params})
    try:
        s.fmu.enterInitializationMode()
        with pytest.raises(Exception):
            s.fmu.exitInitializationMode()
        assert any(part in m[2] for m in s.messages), s.messages
    finally:
        s.close()
