"""A recording of the controller FMU's outputs on short versions of the scenarios, one per law
and feature, so that a refactoring that must not change what the FMU computes can be checked
against it (tests/test_regression.py).

Each case runs 11 s of excitation and 3 s of tracking at 10 ms (14 s), through scripts/cosim.py,
and records per communication point the torque the plant holds and the controller's
diagnostics. The plant is deterministic, so equal torques mean equal trajectories.

Usage: .venv/bin/python scripts/regression.py --record   rewrites tests/regression/planar2r.npz
       .venv/bin/python scripts/regression.py            compares with it and prints the largest differences
Re-record only for a change that is meant to change the controller's outputs, and say so in its commit.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cosim import ROOT, cosimulate  # noqa: E402
from scenarios import GRAVITY, LOADS, THESIS, WALL, reference  # noqa: E402

RECORDING = ROOT / "tests" / "regression" / "planar2r.npz"
T_EXC = 11.0
DURATION = T_EXC + 3.0
DT = 0.01
# The columns recorded: the torque and every diagnostic the controller publishes.
COLUMNS = ("tau", "tau_recorded", "y_pred", "x", "lambda", "gamma", "gamma_min", "prediction_error",
           "tracking_error", "mode", "rank", "alarm")

# (key, reference kind, controller parameters, plant parameters, coupling)
CASES = [
    ("hinf_circle", "circle", {}, {}, "gauss_seidel"),
    ("hinf_circle_jacobi", "circle", {}, {}, "jacobi"),
    ("hinf_circle_feedthrough", "circle", {"sampling": 1}, {}, "gauss_seidel"),
    ("lead_bang_thesis_gamma", "bang", {"reference_preview": 4, "gamma_rule": 2}, {}, "gauss_seidel"),
    ("h2_circle", "circle", {"law": 2}, {}, "gauss_seidel"),
    ("robust_bang_load3", "bang", {"law": 3}, {**LOADS, "load_factor": 3.0}, "gauss_seidel"),
    ("gravity_bias_circle", "circle", {"law": 6}, GRAVITY, "gauss_seidel"),
    ("wall_hybrid", "wall", {"law": 4, "f_desired[1]": 10.0}, WALL, "gauss_seidel"),
    ("wall_hybrid_thesis", "wall", {"law": 4, "f_desired[1]": 10.0, "force_loop": False}, WALL, "gauss_seidel"),
    ("wall_impedance", "wall", {"law": 5}, WALL, "gauss_seidel"),
    ("thesis_circle", "circle", THESIS, {}, "gauss_seidel"),
    ("h2_thesis_circle", "circle", {**THESIS, "law": 2}, {}, "gauss_seidel"),
]


def run_case(case):
    """The recorded columns of one case, as float64 arrays."""
    _key, kind, cparams, pparams, coupling = case
    lead = cparams.get("horizon", 10) * DT if cparams.get("reference_preview") == 4 else 0.0
    # The references' centre: XC, or (gravity) the default of reference(); short runs need no
    # measured rest position, only the same one every time.
    run = cosimulate(DURATION, DT, controller_params=cparams, plant_params=pparams,
                     reference=reference(kind, T_EXC), reference_lead=lead, coupling=coupling)
    return {c: np.asarray(run[c], dtype=float) for c in COLUMNS}


def record_all():
    return {f"{case[0]}/{c}": v for case in CASES for c, v in run_case(case).items()}


def differences(recorded, now):
    """Per key, the largest absolute difference relative to max(1, the recording's largest |value|)
    (NaN where the two disagree on which entries are NaN), or None where the shapes differ."""
    out = {}
    for k, v in recorded.items():
        w = now.get(k)
        if w is None or w.shape != v.shape:
            out[k] = None
            continue
        if not np.array_equal(np.isnan(v), np.isnan(w)):
            out[k] = float("nan")
            continue
        finite = ~np.isnan(v)
        scale = max(1.0, float(np.abs(v[finite]).max())) if finite.any() else 1.0
        out[k] = float(np.abs(v[finite] - w[finite]).max() / scale) if finite.any() else 0.0
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--record", action="store_true", help=f"rewrite {RECORDING.relative_to(ROOT)}")
    args = ap.parse_args()
    now = record_all()
    if args.record:
        RECORDING.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(RECORDING, **now)
        print(f"wrote {RECORDING.relative_to(ROOT)}: {len(CASES)} cases, {len(now)} arrays")
        return
    with np.load(RECORDING) as f:
        recorded = {k: f[k] for k in f.files}
    diff = differences(recorded, now)
    bitwise = all(np.array_equal(recorded[k], now[k], equal_nan=True) for k in recorded if k in now)
    worst = sorted(((d if d is not None else float("inf")), k) for k, d in diff.items())[-5:]
    print(f"bit for bit: {bitwise}; largest relative differences:")
    for d, k in reversed(worst):
        print(f"  {k}: {d:.3e}")


if __name__ == "__main__":
    main()
