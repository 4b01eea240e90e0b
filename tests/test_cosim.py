"""The two FMUs coupled in FMPy: the excitation phase end to end (controller MfoscPlanar2R,
plant Planar2RArm), and the plant under FMPy's own simulate_fmu with an input signal."""
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from cosim import PLANT_FMU, cosimulate  # noqa: E402

DT = 1e-3
DURATION = 2.0


@pytest.fixture(scope="module")
def run():
    return cosimulate(DURATION, DT)


def test_excitation_moves_the_arm_and_stays_within_the_torque_limits(run):
    q = run["y"][:, :2]
    excursion = np.abs(q - q[0]).max(axis=0)
    # PRBS 8 / 3 N m held 50 ms on the 1 kg, 1 m arm with the weak hold 30 (q0 - q) - 10 qdot:
    # the prototype's 8 s excitation spanned about +-0.15 rad; in 2 s each joint must move more
    # than 10 mrad (excited) and stay within 0.5 rad (held near q0).
    assert np.all(excursion > 0.01) and np.all(excursion < 0.5), excursion
    assert np.all(np.abs(run["tau"]) <= 200.0)  # tau_max default
    # Both PRBS levels appear on both joints.
    for j in range(2):
        assert run["tau"][:, j].max() > 5.0 - 3.0 * j and run["tau"][:, j].min() < -(5.0 - 3.0 * j)
    assert np.all(run["mode"] == 0)
    assert np.all(run["lambda"] == 5.0)  # lambda_fixed until optimal damping exists
    # x is the operational state of the arm computed by the controller from y: its position
    # part is the plant's end-effector position (same kinematics, same q). With the default
    # sampling (one_sample_delay) the outputs read at t_k were computed in the step from
    # t_k-1, from the y of t_k-1.
    np.testing.assert_allclose(run["x"][1:, :2], run["x_ee"][:-1], rtol=0, atol=1e-12)
    # The torque the controller recorded as applied is the one the plant held.
    np.testing.assert_array_equal(run["tau_recorded"][1:], run["tau"][:-1])


def test_a_run_is_deterministic_for_a_fixed_seed(run):
    again = cosimulate(DURATION, DT)
    for key in ("y", "tau", "x"):
        assert np.array_equal(run[key], again[key]), key
    other = cosimulate(0.5, DT, controller_params={"excitation_seed": 2})
    n = len(other["t"])
    assert not np.array_equal(run["tau"][:n], other["tau"])


def test_simulate_fmu_with_the_recorded_torque_reproduces_the_coupled_plant(run):
    """FMPy's own master runs the plant with the controller's torque as an input signal."""
    signal = np.zeros(len(run["t"]), dtype=[("time", np.float64), ("tau[1]", np.float64), ("tau[2]", np.float64)])
    signal["time"] = run["t"]
    signal["tau[1]"], signal["tau[2]"] = run["tau"][:, 0], run["tau"][:, 1]
    result = fmpy.simulate_fmu(str(PLANT_FMU), start_time=0.0, stop_time=DURATION - DT, output_interval=DT,
                               input=signal, output=["y[1]", "y[2]", "y[3]", "y[4]"])
    n = len(run["t"])
    assert len(result) == n
    np.testing.assert_allclose(result["time"], run["t"], rtol=0, atol=1e-12)
    for j in range(4):
        # The same torque held over the same steps: the same RK4 arithmetic, to rounding.
        np.testing.assert_allclose(result[f"y[{j + 1}]"], run["y"][:, j], rtol=1e-12, atol=1e-12)
