"""Optimal damping (damping = optimal, thesis Section 6.3 / Theorem 6.1 in the working form of
docs/design.md, "Optimal damping") in closed loop with the plant FMU, against the best fixed
lambda of the sweep in docs/results.md ("Optimal damping": 0.5 on the circle at 10 ms and 1 ms,
1 on the bang-bang reference at 10 ms and 1 ms), and out to the stretched arm at 1 ms against the
smallest fixed lambda that survives it (0.05); the published lambda is checked against its
allowed range."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from cosim import CONTROLLER_FMU, Slave  # noqa: E402
from scenarios import T_EXC, run_controller_case  # noqa: E402

OPTIMAL = {"damping": 2}
RANGE = (1.0, 10.0)   # the default [lambda_min_allowed, lambda_max_allowed]


@pytest.fixture(scope="module")
def runs():
    cases = {}
    for dt, tag in ((0.01, "10ms"), (0.001, "1ms")):
        cases.update({
            f"circle_fixed_{tag}": ("circle", dt, {"lambda_fixed": 0.5}),
            f"circle_optimal_{tag}": ("circle", dt, OPTIMAL),
            f"bang_fixed_{tag}": ("bang", dt, {"lambda_fixed": 1.0}),
            f"bang_optimal_{tag}": ("bang", dt, OPTIMAL),
        })
    cases["stretch_fixed_1ms"] = ("stretch", 0.001, {"lambda_fixed": 0.05})
    cases["stretch_optimal_1ms"] = ("stretch", 0.001, OPTIMAL)
    return {key: run_controller_case((key, key, kind, dt, params, {})) for key, (kind, dt, params) in cases.items()}


@pytest.mark.parametrize("tag", ["10ms", "1ms"])
@pytest.mark.parametrize("kind", ["circle", "bang"])
def test_optimal_damping_tracks_within_1_2x_of_the_best_fixed_lambda(runs, kind, tag):
    fixed, _ = runs[f"{kind}_fixed_{tag}"]
    optimal, _ = runs[f"{kind}_optimal_{tag}"]
    assert not optimal["diverged"] and optimal["mode_control"]
    # the target: RMS tracking error at most 1.2 x that of the best fixed lambda
    assert optimal["rms"] <= 1.2 * fixed["rms"], (optimal["rms"], fixed["rms"])


def test_out_to_the_stretched_arm_optimal_damping_holds_the_torque(runs):
    fixed, _ = runs["stretch_fixed_1ms"]
    optimal, _ = runs["stretch_optimal_1ms"]
    # lambda 0.05 survives the reach but saturates the torque (200 N m) near q2 = 0.14 rad
    assert not fixed["diverged"] and not optimal["diverged"]
    assert optimal["tau_max"] <= 0.5 * fixed["tau_max"], (optimal["tau_max"], fixed["tau_max"])
    # and it tracks to a fraction of a millimetre (0.16 mm measured, docs/results.md; bound about 6 times that)
    assert optimal["rms"] < 1e-3, optimal["rms"]


def test_lambda_is_published_within_its_range_and_fixed_lambda_is_reported_as_set(runs):
    _, fixed = runs["circle_fixed_10ms"]
    control = fixed["t"] >= T_EXC
    assert np.all(fixed["lambda"] == 0.5)
    for key in ("circle_optimal_10ms", "bang_optimal_10ms", "stretch_optimal_1ms"):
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
