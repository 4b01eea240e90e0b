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

Each run is a spec of scripts/runs.py (`spec`); the tables' runs go through the campaign runner
(scripts/campaign.py: a LocalCluster of this machine's cores, or the cluster of --scheduler), their
results to OUT/family.parquet (default out/), from scratch.

Usage: .venv/bin/python scripts/family.py [--only payload|contact|noise] [--dt 0.01|0.001] [--set NAME=VALUE ...]
                                          [--workers N | --scheduler ADDRESS] [--out OUT] [--write-docs [--block NAME]]
prints the tables; --set passes a controller parameter to every run (the mechanism tables);
--write-docs puts them into docs/results.md (markers `family`, or those of --block).
"""
import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import campaign  # noqa: E402
from baselines import Q0, ArmModel  # noqa: E402
from docs_tables import ROOT as DOCS_ROOT, splice  # noqa: E402
from runs import T_EXC, arm, simulate  # noqa: E402

T_LOAD = T_EXC + 8.0    # the payload, after 8 s of calm tracking
F_DESIRED = 10.0        # N, hybrid
WALLS = {0.01: 1e3, 0.001: 1e4}   # N/m: the wall held at each sample time

ARM_KEYS = {   # the family, as the runs' arm keys (scripts/runs.py)
    "default": dict(l1=1.0, l2=1.0, m1=1.0, m2=1.0),
    "heavy_short": dict(l1=1.0, l2=0.6, m1=3.0, m2=2.0),
    "light_long": dict(l1=1.2, l2=1.2, m1=0.5, m2=0.5),
    "small": dict(l1=0.6, l2=0.8, m1=2.0, m2=0.5),
    "friction": dict(l1=1.0, l2=1.0, m1=1.5, m2=1.0, friction=0.5),
}
ARMS = {name: arm(**a) for name, a in ARM_KEYS.items()}   # their plant parameters
CONTACT_LAWS = {"hinf": 1, "hybrid": 4, "impedance": 5}


def centre(name):
    """F(q_start) of the arm: where the excitation holds it, the centre of the references."""
    return ArmModel.from_params(ARMS[name]).fk(Q0)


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


def spec(kind, name, dt, law=None, extra=None, plant_extra=None):
    """The run (scripts/runs.py) of scenario `kind` (payload, contact, noise) on arm `name` at `dt`;
    `law`: the contact law, or the noise scenario's sensors; `extra`, `plant_extra`: more
    controller and plant parameters."""
    a = ARM_KEYS[name]
    out = {"key": f"{kind}/{name}/{dt:g}" + (f"/{law}" if law else ""), "dt": dt, **{f"arm.{k}": v for k, v in a.items()}}
    controller, plant = dict(extra or {}), dict(plant_extra or {})
    if kind in ("payload", "noise"):
        out.update({"reference.kind": "circle", "duration": T_LOAD + 8.0, "plant.load_time": T_LOAD,
                    "plant.load_factor": 2.0})
        if kind == "noise":
            sensor_plant, sensor_controller = sensor(law, dt)
            controller, plant = {**sensor_controller, **controller}, {**sensor_plant, **plant}
    else:
        out.update({"reference.kind": "wall", "reference.ramp_time": 1.0, "duration": T_EXC + 12.0,
                    "wall.stiffness": WALLS[dt], "wall.damping": 50.0, "wall.gap": 0.02, "wall.from_switch": True})
        controller = {"law": CONTACT_LAWS[law], **({"f_desired[1]": F_DESIRED} if law == "hybrid" else {}), **controller}
    out.update({f"controller.{k}": v for k, v in controller.items()})
    out.update({f"plant.{k}": v for k, v in plant.items()})
    return out


def figures(kind, m):
    """The figures of the tables from a run's metrics (runs.measure) of scenario `kind`."""
    if kind == "contact":
        return dict(max_error=m["max_error_approach"], max_force=m["force_max_approach"], failed=m["plant_failed"],
                    **{k: m[k] for k in ("force_mean", "force_std", "force_max", "rms_tangential", "stiffness")})
    return dict(before=m["rms_before"], max_after=m["max_after"], late=m["rms_late"], changes=m["changes"],
                failed=m["plant_failed"])


def _simulate(kind, name, dt, law=None, extra=None, plant_extra=None, before_step=None):
    m, run = simulate(spec(kind, name, dt, law, extra, plant_extra), campaign.default_fmu_files(), before_step=before_step)
    return figures(kind, m), run


def payload(name, dt, extra=None, plant_extra=None, before_step=None):
    """The payload scenario on arm `name` at `dt`: (figures, run); `before_step` as cosim.cosimulate's."""
    return _simulate("payload", name, dt, None, extra, plant_extra, before_step)


def contact(name, dt, law, extra=None, before_step=None):
    """The first-contact scenario on arm `name` at `dt` under `law`: (figures, run); `before_step` as
    cosim.cosimulate's."""
    return _simulate("contact", name, dt, law, extra, None, before_step)


def specs(only=None, dts=(0.01, 0.001), extra=None):
    """The runs of the tables: (kind, arm, dt, law) with their specs."""
    out = []
    for dt in dts:
        for name in ARMS:
            if only in (None, "payload"):
                out.append(("payload", name, dt, None))
            if only in (None, "contact"):
                out.extend(("contact", name, dt, law) for law in CONTACT_LAWS)
            if only in (None, "noise"):
                out.extend(("noise", name, dt, kind) for kind in SENSORS)
    return [(case, spec(*case, extra)) for case in out]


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
    ap.add_argument("--workers", type=int, help="the LocalCluster's workers (default: this machine's cores)")
    ap.add_argument("--scheduler", help="run on the Dask cluster of this scheduler (tcp://HOST:PORT)")
    ap.add_argument("--out", type=Path, default=DOCS_ROOT / "out", help="the results go to OUT/family.parquet")
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--block", default="family", help="the docs/results.md block --write-docs replaces")
    args = ap.parse_args()
    extra = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.set)}
    cases = specs(args.only, tuple(args.dt or (0.01, 0.001)), extra)
    path = args.out / "family.parquet"
    path.unlink(missing_ok=True)   # from scratch: the tables are of this build
    c = {"name": "family", "runs": [s for _, s in cases]}
    results, _ = campaign.run(c, path, scheduler=args.scheduler, workers=args.workers)
    rows = []
    for ((kind, name, dt, law), _), s in zip(cases, campaign.expand(c)):
        row = results.rows[campaign.run_id(s)]
        if row["status"] in campaign.FAILED:
            sys.exit(f"family.py: {s['key']}: {row['status']}: {row['error']}")
        rows.append({**figures(kind, row), "kind": kind, "arm": name, "dt": dt, "law": law})
    text = tables(rows)
    print(text)
    if args.write_docs:
        command = shlex.join([".venv/bin/python", "scripts/family.py", *sys.argv[1:]])
        splice(DOCS_ROOT / "docs" / "results.md", args.block, f"Measured with `{command}`:\n\n{text}")


if __name__ == "__main__":
    main()
