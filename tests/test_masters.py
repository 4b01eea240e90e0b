"""The closed loop in every standard co-simulation master: FMPy with Gauss-Seidel and Jacobi
coupling (scripts/cosim.py), libcosim and Ecos (scripts/masters.py), at 10 ms and 1 ms, in the
scenarios of scripts/master_scenarios.py, each run once (module fixture, two worker processes).

- hold: after the switch to control the arm stays within 1 mm of the held reference;
- circle: its RMS error over the control phase within twice FMPy Gauss-Seidel's;
- wall (hybrid): at 1 ms the force is regulated within 3 % of f_d; at 10 ms, the known limit,
  it is regulated or the alarm is raised;
- hold_direct (10 ms, sampling = direct_feedthrough): holds only in the Gauss-Seidel loop; in
  every coupling and either sampling the controller's record of the torque it applied
  (tau_recorded) is the torque the plant received.

Exact agreement: an FMPy Jacobi loop on libcosim's (Ecos's) communication points and step
sizes reproduces that master's plant trajectory to 1e-12 (all are deterministic), and every
record's tau, fed to the plant alone, reproduces its y: tau is the torque the plant held.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import masters  # noqa: E402
from cosim import PLANT_FMU, Slave, communication_points  # noqa: E402
from master_scenarios import (DTS, DURATION, SAMPLINGS, T_SWITCH, control_phase, distance,  # noqa: E402
                              force_regulated, run_jobs, settled_force)

HOLD_TOLERANCE = 1e-3          # m, largest distance after the switch
CIRCLE_FACTOR = 2.0            # RMS against FMPy Gauss-Seidel's
AGREEMENT = 1e-12
REPLICAS = {"libcosim", "ecos"}   # masters an FMPy Jacobi loop on their clock must reproduce


def jobs():
    """Every run, the long ones first."""
    out = [(m, dt, kind, None) for dt in sorted(DTS) for kind in ("wall", "circle", "hold") for m in masters.MASTERS]
    out += [("fmpy_jacobi", dt, "circle", m) for dt in sorted(DTS) for m in sorted(REPLICAS)]
    out += [(m, 0.01, "hold_direct", None) for m in masters.MASTERS]
    return out


@pytest.fixture(scope="module")
def runs(controller_fmu, plant_fmu):
    """{job: record or the exception it raised}; each run done once, in two processes."""
    return run_jobs(jobs())


def record(runs, master, dt, kind, clock_of=None):
    """The record of one run, or the run's exception raised again."""
    rec = runs[(master, dt, kind, clock_of)]
    if isinstance(rec, Exception):
        raise rec
    return rec


def completed(rec, dt, kind):
    """The run went the whole way: no failed step, one row per step."""
    n = int(round(DURATION[dt][kind] / dt))
    assert rec.get("failure") is None and rec["plant_failure"] is None, (rec.get("failure"), rec["plant_failure"])
    assert len(rec["t"]) == n, (len(rec["t"]), n)


def circle_rms(rec):
    return float(np.sqrt(np.mean(distance(rec)[control_phase(rec)] ** 2)))


def ids(value):
    return f"{value * 1e3:g}ms" if isinstance(value, float) else str(value)


@pytest.mark.parametrize("dt", DTS, ids=ids)
@pytest.mark.parametrize("master", masters.MASTERS)
def test_the_default_loop_holds_the_arm(runs, master, dt):
    rec = record(runs, master, dt, "hold")
    completed(rec, dt, "hold")
    control = control_phase(rec)
    assert abs(rec["t"][control][0] - T_SWITCH) < 2 * dt, rec["t"][control][0]
    worst = float(distance(rec)[control].max())
    assert worst < HOLD_TOLERANCE, f"{master} at {dt} s: {worst * 1e3:.4g} mm from the reference after the switch"


@pytest.mark.parametrize("dt", DTS, ids=ids)
@pytest.mark.parametrize("master", masters.MASTERS)
def test_the_circle_is_tracked_within_twice_the_gauss_seidel_error(runs, master, dt):
    rec = record(runs, master, dt, "circle")
    completed(rec, dt, "circle")
    reference = circle_rms(record(runs, "fmpy_gauss_seidel", dt, "circle"))
    rms = circle_rms(rec)
    assert rms <= CIRCLE_FACTOR * reference, f"{master} at {dt} s: RMS {rms * 1e3:.4g} mm, Gauss-Seidel {reference * 1e3:.4g} mm"


@pytest.mark.parametrize("master", masters.MASTERS)
def test_hybrid_holds_the_wall_and_regulates_the_force_at_1_ms(runs, master):
    rec = record(runs, master, 0.001, "wall")
    completed(rec, 0.001, "wall")
    assert force_regulated(rec, 0.001), (f"{master}: force {settled_force(rec, 0.001).mean():.4g} N, "
                                         f"alarm {set(rec['alarm'][control_phase(rec)].tolist())}")


@pytest.mark.parametrize("master", masters.MASTERS)
def test_hybrid_at_10_ms_regulates_the_force_or_raises_the_alarm(runs, master):
    """The known limit (docs/results.md, "Contact at 10 ms"): at 10 ms the contact with the
    1e3 N/m, 50 N s/m wall is held or lost depending on the last bits of the run (excitation
    seed, the master's clock), in either sampling. Wherever it is lost, the FMU says so."""
    rec = record(runs, master, 0.01, "wall")
    control = control_phase(rec)
    assert force_regulated(rec, 0.01) or rec["alarm"][control].any()


@pytest.mark.parametrize("dt", DTS, ids=ids)
@pytest.mark.parametrize("master", sorted(REPLICAS))
def test_an_fmpy_jacobi_loop_on_the_masters_clock_reproduces_it(runs, master, dt):
    theirs = record(runs, master, dt, "circle")
    ours = record(runs, "fmpy_jacobi", dt, "circle", clock_of=master)
    times, _ = masters.master_clock(master, len(theirs["t"]), dt)
    assert np.array_equal(theirs["t"], times[:-1]), "the master's clock is not the one documented"
    assert np.array_equal(ours["t"], theirs["t"])
    for key in ("y", "x_ee", "f", "tau"):
        np.testing.assert_allclose(ours[key], theirs[key], rtol=0, atol=AGREEMENT, err_msg=key)


def replay(rec, master, dt, duration):
    """The plant alone, driven by rec["tau"] on the master's clock: y at every row."""
    times, steps = masters.master_clock(master, int(round(duration / dt)), dt)
    clock, _ = communication_points(duration, dt, times, steps)
    plant = Slave(PLANT_FMU, "replayed-plant")
    try:
        plant.fmu.enterInitializationMode()
        vr_tau, vr_y = plant.vrs("tau", 2), plant.vrs("y", 6)
        plant.fmu.setReal(vr_tau, list(rec["tau"][0]))
        plant.fmu.exitInitializationMode()
        ys = [plant.fmu.getReal(vr_y)]
        for k, (t, h) in enumerate(clock[:len(rec["t"]) - 1]):
            plant.fmu.setReal(vr_tau, list(rec["tau"][k]))
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            ys.append(plant.fmu.getReal(vr_y))
        return np.asarray(ys)
    finally:
        plant.close()


@pytest.mark.parametrize("dt", DTS, ids=ids)
@pytest.mark.parametrize("master", masters.MASTERS)
def test_the_recorded_torque_is_the_one_the_plant_held(runs, master, dt):
    """Fed rec["tau"][k] over [t_k, t_k+1) on the master's clock, the plant alone retraces the
    recorded states y[k+1] (y[0]'s qddot depends on what the master set during initialization)."""
    rec = record(runs, master, dt, "hold")
    np.testing.assert_array_equal(replay(rec, master, dt, DURATION[dt]["hold"])[1:], rec["y"][1:])


@pytest.mark.parametrize("kind", sorted(SAMPLINGS))
@pytest.mark.parametrize("master", masters.MASTERS)
def test_the_controller_records_the_torque_the_plant_received(runs, master, kind):
    """For either sampling, in every coupling: the torque the controller recorded as applied
    over [t_k, t_k+1) (its tau_recorded, read at t_k+1) is exactly the one the master passed
    to the plant for that interval, in excitation and in control alike, also where the loop is
    lost (direct feedthrough in a Jacobi master: the controller's torque then reaches the plant
    one step late, computed from the y of the step before)."""
    rec = record(runs, master, 0.01, kind)
    np.testing.assert_array_equal(rec["tau_recorded"][1:], rec["tau"][:-1])
    assert np.any(rec["tau"] != 0.0)


@pytest.mark.parametrize("master", masters.MASTERS)
def test_direct_feedthrough_holds_the_arm_only_where_the_master_passes_y_first(runs, master):
    """What docs/sampling.md says of sampling = direct_feedthrough: right in a Gauss-Seidel loop
    (the plant's y reaches the controller before its torque is read), lost in a Jacobi master."""
    rec = record(runs, master, 0.01, "hold_direct")
    worst = float(distance(rec)[control_phase(rec)].max())
    if master == "fmpy_gauss_seidel":
        assert worst < HOLD_TOLERANCE, worst
    else:
        assert worst > 0.1, worst
