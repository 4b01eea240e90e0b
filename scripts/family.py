"""Sudden changes on a family of two-link arms (docs/results.md, "Sudden changes on a family of
arms"): a payload picked up after calm tracking, and a first contact with a wall, on five
`Planar2RArm` variants, the controller told the link lengths and nothing else.

The arms (uniform rods: centre of mass at l / 2, inertia m l^2 / 12):
  default       l = (1, 1) m,     m = (1, 1) kg
  heavy_short   l = (1, 0.6) m,   m = (3, 2) kg
  light_long    l = (1.2, 1.2) m, m = (0.5, 0.5) kg
  small         l = (0.6, 0.8) m, m = (2, 0.5) kg
  friction      l = (1, 1) m,     m = (1.5, 1) kg, viscous 0.5 N m s/rad, Coulomb 0.25 N m per joint

Scenarios (the controller's defaults except `link_length` and `sample_time`):
  payload   the 0.1 m circle through F(q_start) from the switch to control (11 s); at 19 s (after 8 s
            of calm tracking) link 2's mass and inertia double at once. Metrics: the largest error in
            the 2 s after, the RMS over the 6 s before it (from 13 s) and from 2 s to 8 s after it.
  contact   the wall reference of scripts/scenarios.py with a 1 s ramp (5 cm/s) against a wall 2 cm in
            front of the centre, there only from the switch to control (the plant's wall_time), so
            the excitation runs in free space; 1e3 N/m at 10 ms, 1e4 N/m at 1 ms (50 N s/m). Metrics:
            the largest |x_r - x| and contact force over the 6 s after the switch (the approach), then
            the force, the tangential RMS and the apparent stiffness (runs.wall_metrics).
  noise     the payload scenario with the sensors of `sensor`: q only, differenced by the controller, exact or
            from an encoder of ENCODER_RESOLUTION; or y measured with white noise of the same levels.

Usage: .venv/bin/python scripts/family.py [--only payload|contact|noise] [--dt 0.01|0.001] [--set NAME=VALUE ...]
                                          [--jobs N] [--write-docs [--block NAME]]
prints the tables; --set passes a controller parameter to every run (the mechanism tables);
--write-docs puts them into docs/results.md (markers `family`, or those of --block).
"""
import argparse
import json
import shlex
import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baselines import Q0, ArmModel, circle_reference  # noqa: E402
from cosim import cosimulate  # noqa: E402
from docs_tables import ROOT as DOCS_ROOT, splice  # noqa: E402
from runs import T_EXC, T_WALL_SETTLED, arm, errors, rms, wall_metrics, wall_reference  # noqa: E402

T_LOAD = T_EXC + 8.0    # the payload, after 8 s of calm tracking
F_DESIRED = 10.0        # N, hybrid
WALLS = {0.01: 1e3, 0.001: 1e4}   # N/m: the wall held at each sample time

ARMS = {
    "default": arm(1.0, 1.0, 1.0, 1.0),
    "heavy_short": arm(1.0, 0.6, 3.0, 2.0),
    "light_long": arm(1.2, 1.2, 0.5, 0.5),
    "small": arm(0.6, 0.8, 2.0, 0.5),
    "friction": arm(1.0, 1.0, 1.5, 1.0, friction=0.5),
}
CONTACT_LAWS = {"hinf": 1, "hybrid": 4, "impedance": 5}


def lengths(name):
    p = ARMS[name]
    return p["link_length[1]"], p["link_length[2]"]


def centre(name):
    """F(q_start) of the arm: where the excitation holds it, the centre of the references."""
    return ArmModel.from_params(ARMS[name]).fk(Q0)


def controller_params(name, extra=None):
    l1, l2 = lengths(name)
    return {"link_length[1]": l1, "link_length[2]": l2, **(extra or {})}


ENCODER_RESOLUTION = 1e-5   # rad: an encoder of 2^19 to 2^20 counts per turn
SENSORS = ("differenced", "encoder", "white")


def sensor(kind, dt):
    """(plant, controller) parameters of the sensors `kind` at sample time `dt`:
    differenced  q exact, qdot and qddot the controller's backward differences of it (no noise);
    encoder  q rounded to ENCODER_RESOLUTION, qdot and qddot the controller's backward differences of it;
    white    y measured, with white Gaussian noise of the standard deviations the encoder's differences
             have: delta / sqrt 12 on q, sqrt 2 times that / dt on qdot, sqrt 6 times that / dt^2 on qddot."""
    differenced = {"differenced_velocity": True, "differenced_acceleration": True}
    if kind == "differenced":
        return {}, differenced
    if kind == "encoder":
        return {"encoder_resolution": ENCODER_RESOLUTION}, differenced
    s = ENCODER_RESOLUTION / np.sqrt(12.0)
    return {"noise_std_q": s, "noise_std_qdot": np.sqrt(2.0) * s / dt, "noise_std_qddot": np.sqrt(6.0) * s / dt ** 2}, {}


def payload(name, dt, extra=None, plant_extra=None, before_step=None):
    """The payload scenario on arm `name` at `dt`: (metrics, run); `before_step` as cosim.cosimulate's."""
    plant = {**ARMS[name], "load_time": T_LOAD, "load_factor": 2.0, **(plant_extra or {})}
    run = cosimulate(T_LOAD + 8.0, dt, controller_params=controller_params(name, extra), plant_params=plant,
                     reference=circle_reference(centre(name), t_start=T_EXC), before_step=before_step)
    t, e = run["t"], errors(run)
    after = (t >= T_LOAD) & (t < T_LOAD + 2.0)
    m = dict(before=rms(e, (t >= T_EXC + 2.0) & (t < T_LOAD)), max_after=float(e[after].max()) if after.any() else np.nan,
             late=rms(e, t >= T_LOAD + 2.0), changes=int(np.sum(np.diff(run["change_detected"].astype(int)) > 0)),
             failed=run["plant_failure"] is not None or not np.all(np.isfinite(e)))
    return m, run


def contact(name, dt, law, extra=None, before_step=None):
    """The first-contact scenario on arm `name` at `dt` under `law`: (metrics, run); `before_step` as
    cosim.cosimulate's."""
    c = centre(name)
    plant = {**ARMS[name], "wall_enabled": True, "wall_normal[1]": 1.0, "wall_normal[2]": 0.0,
             "wall_offset": float(c[0]) + 0.02, "wall_stiffness": WALLS[dt], "wall_damping": 50.0, "wall_time": T_EXC}
    cp = {"law": CONTACT_LAWS[law], **({"f_desired[1]": F_DESIRED} if law == "hybrid" else {}), **(extra or {})}
    run = cosimulate(T_EXC + 12.0, dt, controller_params=controller_params(name, cp), plant_params=plant,
                     reference=wall_reference(c, T_EXC, ramp_time=1.0), before_step=before_step)
    t, e = run["t"], errors(run)
    approach = (t >= T_EXC) & (t < T_EXC + T_WALL_SETTLED)
    m = dict(max_error=float(e[approach].max()), max_force=float((-run["f"][approach, 0]).max()),
             failed=run["plant_failure"] is not None or not np.all(np.isfinite(e)), **wall_metrics(run))
    return m, run


def job(spec):
    kind, name, dt, law, extra = spec
    if kind == "noise":
        plant, controller = sensor(law, dt)
        m = payload(name, dt, {**controller, **(extra or {})}, plant)[0]
    else:
        m = (payload(name, dt, extra) if kind == "payload" else contact(name, dt, law, extra))[0]
    return {**m, "kind": kind, "arm": name, "dt": dt, "law": law}


def specs(only=None, dts=(0.01, 0.001), extra=None):
    out = []
    for dt in dts:
        for name in ARMS:
            if only in (None, "payload"):
                out.append(("payload", name, dt, None, extra))
            if only in (None, "contact"):
                out.extend(("contact", name, dt, law, extra) for law in CONTACT_LAWS)
            if only in (None, "noise"):
                out.extend(("noise", name, dt, kind, extra) for kind in SENSORS)
    return out


def mm(x, spec=".3f"):
    return "" if x is None or not np.isfinite(x) else format(x * 1e3, spec)


def payload_table(rows, sensors=False):
    """The lines of the payload table of `rows` (with a sensors column: the noise scenario)."""
    column = "| sensors " if sensors else ""
    lines = [f"| arm | dt {column}| RMS before (mm) | max in the 2 s after (mm) | RMS from 2 s after (mm) | changes detected | failed |",
             "|---|---|" + ("---|" if sensors else "") + "---|---|---|---|---|"]
    lines += [f"| {r['arm']} | {r['dt'] * 1e3:g} ms " + (f"| {r['law']} " if sensors else "")
              + f"| {mm(r['before'], '.4f')} | {mm(r['max_after'])} | {mm(r['late'], '.4f')} "
              f"| {r['changes']} | {'yes' if r['failed'] else 'no'} |" for r in rows]
    return lines + [""]


def tables(results):
    lines = []
    for kind in ("payload", "noise"):
        rows = [r for r in results if r["kind"] == kind]
        if rows:
            lines += payload_table(rows, sensors=kind == "noise")
    con = [r for r in results if r["kind"] == "contact"]
    if con:
        lines += ["| arm | dt | law | max error, approach (mm) | max force, approach (N) | force settled (N) | "
                  "tangential RMS settled (mm) | stiffness (N/m) | failed |",
                  "|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['arm']} | {r['dt'] * 1e3:g} ms | {r['law']} | {mm(r['max_error'], '.1f')} | {r['max_force']:.1f} "
                  f"| {r['force_mean']:.2f} | {mm(r['rms_tangential'], '.4f')} | {r['stiffness']:.0f} | {'yes' if r['failed'] else 'no'} |"
                  for r in con]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=["payload", "contact", "noise"])
    ap.add_argument("--dt", type=float, action="append")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--block", default="family", help="the docs/results.md block --write-docs replaces")
    args = ap.parse_args()
    extra = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.set)}
    with Pool(args.jobs) as pool:
        results = pool.map(job, specs(args.only, tuple(args.dt or (0.01, 0.001)), extra))
    text = tables(results)
    print(text)
    if args.write_docs:
        command = shlex.join([".venv/bin/python", "scripts/family.py", *sys.argv[1:]])
        splice(DOCS_ROOT / "docs" / "results.md", args.block, f"Measured with `{command}`:\n\n{text}")


if __name__ == "__main__":
    main()
