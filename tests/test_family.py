"""Sudden changes on a family of two-link arms (scripts/family.py, docs/results.md "Sudden changes").

A payload doubled after 8 s of calm tracking, at 10 ms, on five arms of other masses, lengths and
friction than the default, the controller told the link lengths only: the largest error in the 2 s
after the change stays within 5 mm on every arm with the default change detection (measured at
most 0.53 mm, on friction), where without it four arms are thrown 18 mm to 0.84 m away. The 1 ms
figures and the first-contact tables are the script's (a 1 ms run costs 30 s).

light_long's figure no longer hangs on rounding (docs/results.md, "light_long's figure at 10 ms
hangs on rounding"): with gamma moved by one part in 1e12 it stays at 0.048 mm, where without
change_after_calm it was 3.9 to 38 mm.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import family  # noqa: E402


@pytest.fixture(scope="module")
def payload_runs(controller_fmu, plant_fmu):
    return {name: family.payload(name, 0.01) for name in family.ARMS}


@pytest.mark.parametrize("name", list(family.ARMS))
def test_a_payload_after_calm_tracking_throws_no_arm_of_the_family_about(payload_runs, name):
    m, run = payload_runs[name]
    print(name, m)
    assert not m["failed"], m
    assert m["max_after"] <= 5e-3, m
    # the predictor is held in the second after the payload: a change detected then (light_long:
    # after 0.41 s, change_after_calm), or one detected earlier still holding it (friction: from
    # 17.2 s to 19.4 s)
    t = run["t"]
    after = (t >= family.T_LOAD) & (t < family.T_LOAD + 1.0)
    assert run["change_detected"][after].any(), t[1:][np.diff(run["change_detected"]) != 0]
    # and tracking recovers: within 0.5 mm RMS from 2 s after (measured 0.024-0.23 mm)
    assert m["late"] <= 0.5e-3, m


def test_predictor_age_counts_from_the_accepted_predictor(payload_runs):
    _, run = payload_runs["default"]
    t, age = run["t"], run["predictor_age"]
    control = t >= family.T_EXC
    # it grows by one sample between refreshes and falls back to 0 at each acceptance
    d = np.diff(age[control])
    assert np.all((np.abs(d - 0.01) < 1e-9) | (age[control][1:] < 0.01 + 1e-9)), d[np.abs(d - 0.01) > 1e-9][:5]
    # the predictor is held after the change: no acceptance for a window (2.19 s) after its detection
    first = t[1:][np.diff(run["change_detected"]) > 0][0]
    held = (t > first + 0.02) & (t < first + 2.0)
    assert np.all(np.diff(age[held]) > 0), "a predictor was accepted while the change held it"


@pytest.mark.parametrize("factor", [1 + 1e-12, 1 - 1e-12])
def test_the_payload_figure_of_light_long_does_not_hang_on_rounding(controller_fmu, plant_fmu, factor):
    """light_long's calm windows are rejected for the 8 s before the payload; the first window the
    gate would accept after it is the change (change_after_calm), withheld 0.4 s after the payload,
    before a predictor of both regimes throws the arm. gamma moved by one part in 1e12 (the order of
    the synthesis' rounding) then changes nothing: measured 0.048 mm both ways."""
    def log_control(k, controller, plant):
        if k == 0:
            controller.fmu.setDebugLogging(True, ["logControl"])

    m, run = family.payload("light_long", 0.01, {"gamma_factor": 1.1 * factor}, before_step=log_control)
    print(m)
    assert not m["failed"] and m["max_after"] <= 5e-3, m
    t = run["t"]
    first = t[1:][np.diff(run["change_detected"]) > 0][0]
    assert family.T_LOAD < first < family.T_LOAD + 0.5, first
    assert any("change_after_calm" in text for _, _, text in run["messages"]), run["messages"][-5:]


def test_without_change_after_calm_the_payload_throws_light_long_further(controller_fmu, plant_fmu):
    # what the rule buys (measured 3.85 mm, against 0.048 mm with it; 4 to 38 mm under a 1e-12
    # perturbation of gamma)
    m, _ = family.payload("light_long", 0.01, {"change_after_calm": False})
    print(m)
    assert m["max_after"] > 1e-3, m


def test_without_change_detection_the_payload_throws_the_default_arm_about(controller_fmu, plant_fmu):
    # what the mechanism buys, on the default arm: without it the 5 mm target is missed (0.073 mm
    # with it). How far the arm is thrown hangs on rounding: 242 mm on one build, 36 mm on
    # another whose gamma bounds differ by rounding only.
    m, _ = family.payload("default", 0.01, {"change_threshold": 0.0, "change_after_calm": False})
    print(m)
    assert m["max_after"] > 5e-3, m


def assert_first_contact_targets(m):
    """The targets for a first contact at 5 cm/s (docs/results.md): 30 mm and 50 N during the
    approach, the force then within 2 % of f_d."""
    assert not m["failed"] and m["max_error"] <= 30e-3 and m["max_force"] <= 50.0, m
    assert abs(m["force_mean"] - family.F_DESIRED) <= 0.02 * family.F_DESIRED, m


def test_change_at_contact_brings_a_heavy_arm_through_a_first_contact_at_10_ms(controller_fmu, plant_fmu):
    def log_control(k, controller, plant):
        if k == 0:
            controller.fmu.setDebugLogging(True, ["logControl"])

    m, run = family.contact("heavy_short", 0.01, "hybrid", {"change_at_contact": True}, before_step=log_control)
    print(m)
    assert_first_contact_targets(m)   # measured 22.3 mm, 23.5 N
    touched = run["t"][np.argmax(-run["f"][:, 0] > 1.0)]
    assert run["change_detected"][(run["t"] > touched) & (run["t"] < touched + 0.1)].all()
    assert any("a contact started" in text for _, _, text in run["messages"]), run["messages"][-5:]
    # without it the contact throws the arm (measured 2.67 m, 522 N)
    base, _ = family.contact("heavy_short", 0.01, "hybrid")
    assert base["max_error"] > 1.0, base


RIDGE = {"ridge": 1e-4, "refresh_in_control": False}


@pytest.mark.parametrize("name", list(family.ARMS))
def test_a_ridge_on_the_kept_prbs_predictor_holds_a_first_contact_at_10_ms(controller_fmu, plant_fmu, name):
    # measured 20.1-20.5 mm, 17.3-22.2 N, where the defaults throw every arm 1.5-4.2 m
    m, _ = family.contact(name, 0.01, "hybrid", RIDGE)
    print(name, m)
    assert_first_contact_targets(m)
