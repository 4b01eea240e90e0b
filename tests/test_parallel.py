"""The 3-RPR parallel manipulator in closed loop: the controller FMU MfoscPlanar3RPR on the plant
FMU Planar3RPR (docs/parallel.md), against exact-model computed torque in the same harness
(scripts/parallel_scenarios.py, scripts/parallel_baselines.py, which measure the figures of
docs/parallel.md). The 10 ms cases, and the 1 ms circle with `horizon` 20 (two runs of about
16 s); the other 1 ms figures are the scripts' (a run takes 15 s to 90 s).
"""
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import parallel_baselines as pb  # noqa: E402
import parallel_scenarios as ps  # noqa: E402

pytestmark = pytest.mark.skipif(not (ps.CONTROLLER.is_file() and ps.PLANT.is_file()),
                                reason="build the FMUs with `cargo run -p fmu-build`")

_cache = {}


def case(key):
    """A case of parallel_scenarios.CASES, run once per session; a run the controller ended with
    an error status (an arm lost through a singularity) counts as not held."""
    if key not in _cache:
        _, _, kind, dt, cp, pp = next(c for c in ps.CASES if c[0] == key)
        try:
            _cache[key] = ps.run_case(kind, dt, cp, pp)
        except FMICallException:
            lost = {"held": False, "rms_mm": np.inf, "worst_1s_mm": np.inf, "rms_mrad": np.inf}
            _cache[key] = (lost, None)
    return _cache[key]


def baseline(key):
    if ("ct", key) not in _cache:
        _cache[("ct", key)] = pb.run_baseline_case(key)
    return _cache[("ct", key)]


def rms_from(run, t0, dt):
    """RMS of the position error (mm) from t0 on."""
    c = run["t"] >= t0 - 1e-9
    e = np.linalg.norm(run["r"][c, :2] - run["x_ee"][c, :2], axis=1) * 1e3
    return float(np.sqrt(np.mean(e ** 2)))


def test_circle_at_10ms_tracks_with_the_defaults_in_both_coupling_orders():
    m, run = case("circle_10ms")
    assert m["held"], m
    # measured 0.285 mm RMS and 0.99 mm in the worst second (the circle's start, where the
    # reference's velocity jumps); the bounds leave 40 %, not an order of magnitude
    assert m["rms_mm"] < 0.4 and m["worst_1s_mm"] < 1.4, m
    assert m["rms_mrad"] < 0.1, m
    # a Jacobi master (libcosim, Ecos) gives the same loop: the controller's default sampling
    # delays its torque by one sample in either order
    mj, _ = ps.run_case("circle", 0.01, {"law": 7}, {}, coupling="jacobi")
    assert mj["held"] and abs(mj["rms_mm"] - m["rms_mm"]) < 1e-9, (mj, m)


def test_circle_at_10ms_beats_exact_model_computed_torque_with_its_settings():
    m, _ = case("circle_10ms_tuned")
    ct, _ = baseline("circle_10ms")
    assert m["held"] and ct["held"]
    assert m["rms_mm"] <= ct["rms_mm"], (m, ct)


def test_circle_at_1ms_within_0_1_mm_and_the_same_torques_without_gamma_min():
    # horizon 20 at 1 ms: measured 0.0997 mm RMS (the target is 0.1 mm); report_gamma_min =
    # false, whose sample costs 0.37 ms instead of 0.53 ms (docs/parallel.md, Per-sample cost),
    # gives the same torques to the bit and gamma_min 0
    m, run = ps.run_case("circle", 0.001, {"law": 7, "horizon": 20})
    lean, lean_run = ps.run_case("circle", 0.001, {"law": 7, "horizon": 20, "report_gamma_min": False})
    assert m["held"] and m["rms_mm"] <= 0.1, m
    assert np.array_equal(lean_run["tau"], run["tau"]) and lean == m
    control = run["mode"] == 1
    assert np.all(run["gamma_min"][control] > 0) and np.all(lean_run["gamma_min"] == 0)


def test_orientation_turn_is_tracked():
    m, _ = case("turn_10ms")
    # the 0.3 rad swing at 10 ms: measured 0.004 mrad RMS; 1 mrad is 0.3 % of the swing
    assert m["held"] and m["rms_mrad"] < 1.0 and m["rms_mm"] < 0.5, m


def test_payload_doubled_during_control_no_divergence_and_back_within_2x():
    m, run = case("payload_10ms")
    _, nominal = case("circle_10ms")
    assert m["held"], m
    t_back = ps.T_EXC + 4.0 + 2.0   # 2 s after the load change
    loaded, calm = rms_from(run, t_back, 0.01), rms_from(nominal, t_back, 0.01)
    assert loaded <= 2.0 * calm, (loaded, calm)


def test_loaded_passive_joints_are_held_with_or_without_tau_p():
    # with the predictor of the excitation kept (the default) tau_p buys nothing measurable
    # (docs/parallel.md): both track, within 40 % of the unloaded 0.285 mm
    fed, _ = case("loaded_fed")
    ignored, _ = case("loaded_ignored")
    assert fed["held"] and ignored["held"]
    assert fed["rms_mm"] < 0.4 and ignored["rms_mm"] < 0.4, (fed, ignored)


def test_fed_passive_torques_help_where_the_predictor_learns_in_control():
    fed, _ = case("refreshed_fed")
    ignored, _ = case("refreshed_ignored")
    written, _ = case("refreshed_written")
    # measured: fed 1.56 mm; ignored loses the arm (284 mm), as written too (the controller
    # stops with an error when the platform crosses a singularity). "Helps" asserted as: fed
    # holds within 2 mm, and each of the others is lost or at least twice as far off
    assert fed["held"] and fed["rms_mm"] < 2.0, fed
    for other in (ignored, written):
        assert not other["held"] or other["rms_mm"] > 2.0 * fed["rms_mm"], (other, fed)


def test_hybrid_law_holds_the_desired_force_against_a_wall_at_10ms():
    m, run = case("wall_hybrid_10ms")
    assert m["held"], m
    w = ps.wall_metrics(run)
    # measured 10.014 N, at most 0.23 N off f_d = 10 N, 0.018 mm along the wall; the bounds are
    # 5 % of f_d and the unloaded circle's 0.285 mm
    assert abs(w["force_mean"] - 10.0) < 0.1 and w["force_worst"] < 0.5 and w["along_rms_mm"] < 0.285, w
