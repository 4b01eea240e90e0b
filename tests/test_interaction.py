"""Interaction scenarios through FMPy (scripts/scenarios.py): bias removal under
gravity, the interaction laws in free space and against a wall.

Against the wall the hybrid and impedance laws run with their force loop (src/interaction.rs,
a departure from the thesis, docs/design.md "The force loop"): the thesis' laws as written are position
control, which the force_loop-off cases show. The wall metrics run from 6 s after the start of
tracking, 4 s after the approach ends: the force loop's time constant B / k_wall is 0.5 s on the
1e3 N/m wall and 0.05 s on the 1e4 N/m one, so the transient has decayed by exp(-8) or more.
At 10 ms the laws cannot hold contact with the 1e4 N/m wall (reported by the alarm);
at 1 ms they can.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import scenarios  # noqa: E402

KEYS = ["hinf_circle", "gravity_hinf_circle", "gravity_bias_circle", "hybrid_circle", "impedance_circle",
        "wall_free_hinf", "wall_free_hinf_1ms", "wall_hinf", "wall_hybrid", "wall_hybrid_fd5", "wall_hybrid_thesis",
        "wall_impedance", "wall_impedance_thesis", "wall_hinf_stiff", "wall_hybrid_stiff", "wall_hybrid_stiff_1ms",
        "wall_impedance_stiff_1ms", "wall_impedance_stiff_1ms_dither"]
WALL_1E3, WALL_1E4 = 1e3, 1e4
DEPTH = 0.03                 # the reference's final depth behind the wall surface (m)
K_IMPEDANCE = 300.0          # the default impedance_stiffness (N/m)


@pytest.fixture(scope="module")
def results(controller_fmu, plant_fmu):
    """The interaction laws without computational delay (sampling = direct_feedthrough in the
    Gauss-Seidel loop): the contact at 10 ms holds only there, and for the default excitation
    seed (docs/results.md, "Contact at 10 ms"); at 1 ms the default sampling holds it too
    (tests/test_masters.py)."""
    res, runs = scenarios.run_all(set(KEYS), sampling="direct_feedthrough")
    return {m["key"]: m for m in res}, runs


def test_bias_removal_holds_against_gravity(results):
    """With bias removal the arm tracks under gravity within twice its gravity-free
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


def stable(m):
    return not m["diverged"] and m["alarm"] == 0 and m["mode_control"]


# f_d = 5 N at 10 ms is lost since the excitation settles with the hold's gains (30, 10) instead
# of (100, 40), which drove the lightest arms of scripts/family.py unstable: contact at 10 ms holds
# for some excitations and not others (docs/sampling.md, "Contact at 10 ms"); strict, so that a fix shows
LOST_AT_10MS = pytest.mark.xfail(strict=True, reason="contact at 10 ms, lost with the settle gains (30, 10)")


@pytest.mark.parametrize("key, f_d, free", [("wall_hybrid", 10.0, "wall_free_hinf"),
                                             pytest.param("wall_hybrid_fd5", 5.0, "wall_free_hinf", marks=LOST_AT_10MS),
                                             ("wall_hybrid_stiff_1ms", 10.0, "wall_free_hinf_1ms")])
def test_hybrid_settles_the_contact_force_at_f_desired(results, key, f_d, free):
    """With f_d set the contact force settles near f_d while the tangential motion
    keeps tracking. The integral force loop has no steady-state error against a static wall, so
    2 % of f_d bounds the mean (measured within 0.01 N) and 5 % its fluctuation while the arm
    slides; the tangential error stays below the 0.1 mm the free-space laws are held to
    (measured 0.01 to 0.054 mm, the same reference without a wall 0.005 / 0.017 mm)."""
    m, m_free = results[0][key], results[0][free]
    assert stable(m), m
    assert abs(m["force_mean"] - f_d) <= 0.02 * f_d, m
    assert m["force_std"] <= 0.05 * f_d, m
    assert m["rms_tangential"] <= 1e-4, m
    assert m_free["rms_tangential"] <= m["rms_tangential"], (m_free, m)   # contact costs accuracy, it is not free


@pytest.mark.parametrize("key", ["wall_hinf", "wall_hybrid_thesis", "wall_impedance_thesis"])
def test_without_the_force_loop_the_laws_are_position_control(results, key):
    """hinf, and the hybrid and impedance laws as the thesis writes them: the end-effector goes
    where the reference is, 3 cm into the 1e3 N/m wall, and the contact force is the wall
    spring's k DEPTH = 30 N whatever f_d (within 3 %: the law's own tracking error)."""
    m = results[0][key]
    assert stable(m), m
    assert abs(m["force_mean"] - WALL_1E3 * DEPTH) <= 0.03 * WALL_1E3 * DEPTH, m


@pytest.mark.parametrize("key, k_wall", [("wall_impedance", WALL_1E3), ("wall_impedance_stiff_1ms", WALL_1E4)])
def test_impedance_yields_with_its_stiffness(results, key, k_wall):
    """Under impedance the arm yields; the apparent stiffness at the end-effector
    (contact force over |x_r - x|) is impedance_stiffness, far below that of free-space
    tracking (hinf against the same wall: above 1e6 N/m). The force is that of K in series
    with the wall, k K / (k + K) DEPTH; 5 % covers the law's own tracking error."""
    m, hinf = results[0][key], results[0]["wall_hinf"]
    assert stable(m), m
    assert abs(m["stiffness"] - K_IMPEDANCE) <= 0.05 * K_IMPEDANCE, m
    assert m["stiffness"] < 1e-2 * hinf["stiffness"], (m, hinf)
    series = k_wall * K_IMPEDANCE / (k_wall + K_IMPEDANCE) * DEPTH
    assert abs(m["force_mean"] - series) <= 0.05 * series, (m, series)


def test_dither_keeps_the_impedance_predictor_current_in_contact(results):
    """Impedance at 1 ms in contact is smooth: the window's rank stays below the gate, the
    free-space predictor is never refreshed and misses the wall's force (tangential error
    2.0 mm). A 2 % dither keeps the window informative and the tangential error drops by more
    than 4x (measured 12x), the force and the stiffness unchanged."""
    plain, dithered = results[0]["wall_impedance_stiff_1ms"], results[0]["wall_impedance_stiff_1ms_dither"]
    assert stable(dithered), dithered
    assert dithered["rms_tangential"] < 0.25 * plain["rms_tangential"], (dithered, plain)
    assert abs(dithered["stiffness"] - K_IMPEDANCE) <= 0.05 * K_IMPEDANCE, dithered
    series = WALL_1E4 * K_IMPEDANCE / (WALL_1E4 + K_IMPEDANCE) * DEPTH
    assert abs(dithered["force_mean"] - series) <= 0.05 * series, (dithered, series)


@pytest.mark.parametrize("key", ["wall_hinf_stiff", "wall_hybrid_stiff"])
def test_contact_with_a_stiff_wall_at_10_ms_is_reported(results, key):
    """At 10 ms the laws cannot hold contact with a 1e4 N/m wall (docs/design.md, "The force loop"); the alarm says so."""
    assert results[0][key]["alarm"] != 0, results[0][key]
