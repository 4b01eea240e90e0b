"""Interaction scenarios of issue 5 through FMPy (scripts/scenarios.py): bias removal under
gravity, the interaction laws in free space and against a wall.

What is asserted is what holds: bias removal under gravity (the issue's criterion), the laws
running in the FMU, divergence against a stiff wall reported. Force regulation against the
wall does not work (README); nothing here pretends it does.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import scenarios  # noqa: E402

KEYS = ["hinf_circle", "gravity_hinf_circle", "gravity_bias_circle", "hybrid_circle", "impedance_circle",
        "wall_hybrid", "wall_impedance", "wall_hinf_stiff"]


@pytest.fixture(scope="module")
def results(controller_fmu, plant_fmu):
    res, runs = scenarios.run_all(set(KEYS))
    return {m["key"]: m for m in res}, runs


def test_bias_removal_holds_against_gravity(results):
    """Issue 5: with bias removal the arm tracks under gravity within twice its gravity-free
    error, where hinf without it does worse. Error measured from 2 s after the switch."""
    free, hinf, bias = (results[0][k] for k in ("hinf_circle", "gravity_hinf_circle", "gravity_bias_circle"))
    for m in (hinf, bias):
        assert not m["diverged"] and m["alarm"] == 0, m
    assert bias["rms_after_2s"] <= 2 * free["rms_after_2s"], (bias, free)
    assert hinf["rms_after_2s"] > 2 * bias["rms_after_2s"], (hinf, bias)


@pytest.mark.parametrize("key", ["hybrid_circle", "impedance_circle"])
def test_interaction_laws_track_in_free_space(results, key):
    m = results[0][key]
    assert not m["diverged"] and m["alarm"] == 0 and m["mode_control"], m
    assert m["rms"] <= 1e-4, m          # no contact: the force terms are zero, the hinf figure holds


@pytest.mark.parametrize("key", ["wall_hybrid", "wall_impedance"])
def test_interaction_laws_stay_stable_on_a_soft_wall(results, key):
    m = results[0][key]
    assert not m["diverged"] and m["alarm"] == 0, m
    assert m["force_mean"] > 0.0, m     # the end-effector is pushed into the wall


def test_divergence_on_a_stiff_wall_is_reported(results):
    m = results[0]["wall_hinf_stiff"]
    assert m["diverged"] and m["alarm"] != 0, m
