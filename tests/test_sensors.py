"""Sensors (docs/design.md, "Measured and differenced y"; docs/results.md, "Sensor noise").

The plant's encoder rounds q; the controller can take qdot and qddot as backward differences of q
instead of its y inputs; with an encoder of 1e-5 rad and q only, the family of arms of
scripts/family.py tracks at 10 ms through a payload with `refresh_in_control` off.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import family  # noqa: E402
from baselines import ArmModel, circle_reference  # noqa: E402
from cosim import cosimulate  # noqa: E402

DIFFERENCED = {"differenced_velocity": True, "differenced_acceleration": True}


def test_the_encoder_rounds_q_to_its_resolution_and_nothing_else(controller_fmu, plant_fmu):
    delta = 1e-5
    run = cosimulate(12.0, 0.01, plant_params={"encoder_resolution": delta})
    q = run["y"][:, :2]
    assert np.max(np.abs(q / delta - np.round(q / delta))) < 1e-6, "q is not on the encoder's grid"
    # within half a count of the arm's q: the tip position x_ee (exact) against F(q read), a
    # change of at most (l1 + l2) |dq1| + l2 |dq2| <= 1.5 delta on the default arm
    arm = ArmModel.from_params({})
    gap = np.array([np.linalg.norm(arm.fk(qk) - x) for qk, x in zip(q, run["x_ee"])])
    assert gap.max() <= 1.5 * delta * (1 + 1e-9) and gap.max() > 0.1 * delta, gap.max()
    # qdot and qddot are not rounded
    d = run["y"][:, 2:] / delta
    assert np.max(np.abs(d - np.round(d))) > 0.1


def test_differenced_derivatives_ignore_the_y_inputs_they_replace(controller_fmu, plant_fmu):
    ref = circle_reference(family.centre("default"), t_start=family.T_EXC)

    def zero_derivatives(k, controller, plant):
        controller.fmu.setReal(controller.vrs("y")[2:], [0.0] * 4)

    fed = cosimulate(14.0, 0.01, controller_params=DIFFERENCED, reference=ref)
    zeroed = cosimulate(14.0, 0.01, controller_params=DIFFERENCED, reference=ref, before_step=zero_derivatives)
    # the same torques, bit for bit: the measured qdot and qddot never entered
    assert np.array_equal(fed["tau"], zeroed["tau"])
    # and the law tracks the circle from q alone (measured 0.001 mm RMS, 0.001 mm with y measured)
    control = fed["t"] >= family.T_EXC + 1.0
    e = np.linalg.norm(fed["r"][control, :2] - fed["x_ee"][control], axis=1)
    assert np.sqrt(np.mean(e ** 2)) < 0.01e-3, np.sqrt(np.mean(e ** 2))


@pytest.fixture(scope="module")
def encoder_runs(controller_fmu, plant_fmu):
    plant, controller = family.sensor("encoder", 0.01)
    return {name: family.payload(name, 0.01, {**controller, "refresh_in_control": False}, plant)[0] for name in family.ARMS}


@pytest.mark.parametrize("name", list(family.ARMS))
def test_an_encoder_and_q_only_track_a_payload_at_10_ms_on_every_arm(encoder_runs, name):
    m = encoder_runs[name]
    print(name, m)
    assert not m["failed"], m
    # measured 0.010-0.107 mm RMS before the payload, at most 0.229 mm in the 2 s after it,
    # 0.009-0.115 mm RMS later; the encoder's count is 0.01-0.02 mm at the tip (1e-5 rad times
    # 1 to 2.4 m of arm): within half a millimetre before and after, one millimetre through it
    assert m["before"] <= 0.5e-3, m
    assert m["max_after"] <= 1e-3, m
    assert m["late"] <= 0.5e-3, m
