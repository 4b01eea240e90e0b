"""The closed-loop scenarios: the controller FMU against the plant FMU, and the model-based
baselines on the same plant, with the same references and metrics (docs/results.md).

Every controller run excites the arm for the default 11 s and then tracks for 12 s; the
reference starts at t = 11 s, and the metrics cover t >= 11 s. The baselines start at rest at
the same point and track the same reference from t = 0 for 12 s (scripts/baselines.py).
Metrics (scripts/baselines.metrics): RMS and max of |x_r - x_ee| (harness timing: rows at t_k
before the step), settled RMS on the bang-bang reference (1.0 s after a jump to 0.15 s before
the next), max |tau|, diverged (|q - q_start| > 1.5 rad or the plant failed), and the
controller's alarm output.

The cases are the runs of scripts/campaigns/scenarios.toml, run by the campaign runner
(scripts/campaign.py: a LocalCluster of this machine's cores, or --plain, or --scheduler).

Usage: .venv/bin/python scripts/scenarios.py [--out DIR] [--only KEY,...] [--no-plots] [--sampling S]
                                             [--plain | --scheduler ADDRESS] [--resume]
                                             [--write-docs [--docs-block NAME]]
writes DIR/scenarios.md (the tables), DIR/scenario_<key>.png and the results DIR/scenarios.parquet
(from scratch unless --resume); default DIR out/;
--sampling direct_feedthrough runs every controller case with that sampling instead of the
default one_sample_delay; --write-docs also puts the tables into docs/results.md, between the
markers of NAME (default `scenarios`).
       .venv/bin/python scripts/scenarios.py --window-sweep [--write-docs]
prints the window-length table (bang-bang, nominal and m2 x3 at the switch); --write-docs also
puts it into docs/results.md (markers `window_sweep`).
       .venv/bin/python scripts/scenarios.py --damping-sweep [--write-docs] [--out DIR]
prints the damping tables (fixed lambda against damping = optimal: Figure 6.5's bang-bang
reference at 10 ms, nominal and with m2 x3 at the switch; the circle and the bang-bang at 1 ms;
a reach out to the stretched arm at 1 ms) and plots DIR/damping.png; --write-docs also puts the
tables into docs/results.md (markers `damping_sweep`) and the plot into docs/damping.png.
"""
import argparse
import shlex
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import campaign  # noqa: E402
import runs  # noqa: E402
from baselines import XC  # noqa: E402
from cosim import ROOT  # noqa: E402
from runs import STRETCH_REACH, T_EXC, T_WALL_SETTLED  # noqa: E402

T_CTRL = 12.0    # tracking time after the switch
CAMPAIGN = ROOT / "scripts" / "campaigns" / "scenarios.toml"   # the cases: one run each
SCENARIOS = campaign.load(CAMPAIGN)


def _plant_set(name):
    """The plant parameters of the named set of scripts/campaigns/scenarios.toml on the default arm."""
    params = {k: v for k, v in SCENARIOS["sets"][name].items() if not k.startswith("reference.")}
    s, wall = runs.setup({"dt": 0.01, **params})
    return runs.centre_and_wall(s, wall, rest=None)[1]


def _controller_set(name):
    return {k.split(".", 1)[1]: v for k, v in SCENARIOS["sets"][name].items() if k.startswith("controller.")}


THESIS = _controller_set("thesis")                 # the thesis' law as written
LOADS = _plant_set("load_at_switch")               # with load_factor: the load change at the switch
GRAVITY = {"gravity": _plant_set("gravity")["gravity"]}
WALL = _plant_set("wall")                          # 1e3 N/m, 2 cm in front of the centre
STIFF_WALL = _plant_set("stiff_wall")              # the stiff wall, held at 1 ms


def reference(kind, t_start, centre=XC):
    """r(t) of the reference `kind` through `centre` (default F(q_start) of the default arm) from t_start."""
    return runs.reference({"kind": kind}, centre, t_start)


def specs(only=None, sampling=None):
    """The runs of scripts/campaigns/scenarios.toml (those keyed in `only`), with `sampling` (an
    item of SAMPLINGS) for every controller run instead of the default one_sample_delay."""
    c = dict(SCENARIOS)
    if sampling is not None:
        c["controller"] = {**c.get("controller", {}), "sampling": SAMPLINGS[sampling]}
    return [s for s in campaign.expand(c) if only is None or s["key"] in only]


def spec_of(case):
    """The spec of a controller case (key, label, reference kind, dt, controller parameters, plant
    parameters) on the default arm; with gravity on, the reference is centred where the
    excitation leaves the arm."""
    key, label, kind, dt, cparams, pparams = case
    spec = {"key": key, "label": label, "reference.kind": kind, "dt": dt,
            **{f"controller.{k}": v for k, v in cparams.items()}, **{f"plant.{k}": v for k, v in pparams.items()}}
    if pparams.get("gravity", 0.0):
        spec["reference.centre"] = "rest"
    return spec


def result(spec, m):
    """A run's metrics as the tables and tests read them."""
    return {**m, "key": spec.get("key"), "label": spec.get("label"), "kind": spec["reference.kind"], "dt": spec["dt"],
            "source": "baseline" if spec.get("baseline") else "controller", "alarm": m.get("alarm", 0),
            "mode_control": m.get("control_fraction") == 1.0}


def run_spec(spec):
    """(metrics, run) of one spec, in this process."""
    m, run = runs.simulate(spec, campaign.default_fmu_files())
    return result(spec, m), run


def run_controller_case(case):
    """(metrics, run) of a controller case (spec_of)."""
    return run_spec(spec_of(case))


SAMPLINGS = {"direct_feedthrough": 1, "one_sample_delay": 2}   # the controller's sampling items


def run_all(only=None, sampling=None):
    """Every run of the scenario campaign (or those keyed in `only`), in this process; `sampling`
    (an item of SAMPLINGS) overrides the controller's default one_sample_delay."""
    results, out = [], {}
    for spec in specs(only, sampling):
        m, run = run_spec(spec)
        results.append(m)
        out[spec["key"]] = run
    return results, out


def fmt(x, spec):
    return "" if x is None or not np.isfinite(x) else format(x, spec)


def fmt_mm(x):
    return fmt(None if x is None else 1e3 * x, ".3g")


def table(results):
    head = ("| reference | controller | dt [ms] | RMS [mm] | max [mm] | settled RMS [mm] | RMS after 2 s [mm] "
            "| max torque [N m] | diverged | alarm |\n|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    for kind in ("circle", "bang"):
        for m in results:
            if m["kind"] != kind:
                continue
            div = f"yes ({m['t_diverged']:.2f} s)" if m["diverged"] else "no"
            rows.append(f"| {kind} | {m['label']} | {1e3 * m['dt']:g} | {fmt_mm(m['rms'])} | {fmt_mm(m['max'])} "
                        f"| {fmt_mm(m.get('rms_settled'))} | {fmt_mm(m['rms_after_2s'])} | {m['tau_max']:.3g} "
                        f"| {div} | {m['alarm'] or ''} |")
    out = head + "\n".join(rows) + "\n"
    walls = [m for m in results if m["kind"] == "wall"]
    if walls:
        out += (f"\n| wall scenario | contact force from {T_WALL_SETTLED:g} s [N] | its std [N] | max contact force [N] "
                f"| apparent stiffness [N/m] | tangential RMS from {T_WALL_SETTLED:g} s [mm] | max torque [N m] | diverged | alarm |"
                "\n|---|---|---|---|---|---|---|---|---|\n")
        for m in walls:
            div = f"yes ({m['t_diverged']:.2f} s)" if m["diverged"] else "no"
            out += (f"| {m['label']} | {fmt(m['force_mean'], '.3g')} | {fmt(m['force_std'], '.2g')} "
                    f"| {fmt(m['force_max'], '.3g')} | {fmt(m['stiffness'], '.3g')} | {fmt_mm(m['rms_tangential'])} | {m['tau_max']:.3g} | {div} "
                    f"| {m['alarm'] or ''} |\n")
    return out


def plot(key, run, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = run["t"]
    e = np.linalg.norm(run["r"][:, :2] - run["x_ee"], axis=1)
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for j, name in enumerate(("x", "y")):
        ax[0].plot(t, run["x_ee"][:, j], label=f"{name}")
        ax[0].plot(t, run["r"][:, j], "--", label=f"{name} reference")
    ax[0].set_ylabel("position [m]")
    ax[0].legend(ncol=4, fontsize=8)
    ax[1].semilogy(t, np.maximum(e, 1e-9))
    ax[1].set_ylabel("|x_r - x| [m]")
    ax[2].plot(t, run["tau"])
    ax[2].set_ylabel("torque [N m]")
    ax[2].set_xlabel("time [s]")
    fig.suptitle(key)
    fig.tight_layout()
    fig.savefig(out / f"scenario_{key}.png", dpi=90)
    plt.close(fig)


def window_sweep(windows=(150, 200, 250, 400, 500)):
    """The bang-bang reference with `window` set, nominal and with m2 x3 at the switch; prints
    the table row by row and returns it."""
    lines = ["| window j | nominal | m2 x3 at the switch |", "|---|---|---|"]
    print("\n".join(lines))
    for j in windows:
        cells = []
        for pparams in ({}, {**LOADS, "load_factor": 3.0}):
            m, _ = run_controller_case((f"window_{j}", "", "bang", 0.01, {"window": j}, pparams))
            if m["diverged"]:
                cells.append(f"diverges ({1e3 * m['rms']:.0f} mm)")
            else:
                cells.append(f"{1e3 * m['rms']:.1f} mm (settled {fmt_mm(m['rms_settled'])})")
        lines.append(f"| {j}{' (default)' if j == 200 else ''} | {cells[0]} | {cells[1]} |")
        print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


DAMPING_LAMBDAS = (0.05, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
OPTIMAL = {"damping": 2}


def damping_cell(m):
    if m["diverged"]:
        return f"lost ({1e3 * m['rms']:.0f} mm)"
    return f"{1e3 * m['rms']:.3g} mm, {m['tau_max']:.3g} N m"


def damping_sweep():
    """Fixed lambda against damping = optimal; returns (markdown, {label: run}) with the runs the
    plot shows. Cells: RMS of |x_r - x| in control, and the peak |tau|."""
    rows = [("bang-bang, 10 ms", "bang", 0.01, {}), ("bang-bang, 10 ms, m2 x3 at the switch", "bang", 0.01,
                                                     {**LOADS, "load_factor": 3.0}),
            ("circle, 10 ms", "circle", 0.01, {}), ("bang-bang, 1 ms", "bang", 0.001, {}),
            ("circle, 1 ms", "circle", 0.001, {}), (f"stretched arm (reach {STRETCH_REACH} m), 1 ms", "stretch", 0.001, {})]
    head = "| reference | " + " | ".join(f"lambda {lam:g}" for lam in DAMPING_LAMBDAS) + " | optimal |"
    lines = [head, "|" + "---|" * (len(DAMPING_LAMBDAS) + 2)]
    print("\n".join(lines))
    jobs = [(label, kind, dt, pparams, lam) for label, kind, dt, pparams in rows
            for lam in (*(DAMPING_LAMBDAS if dt == 0.01 else DAMPING_LAMBDAS[:6]), None)]
    with Pool(2) as pool:
        done = pool.map(damping_job, jobs, chunksize=1)
    shown = {}
    for label, kind, dt, pparams in rows:
        mine = [(lam, m, run) for (lab, _, _, _, lam), (m, run) in zip(jobs, done) if lab == label]
        fixed = [damping_cell(m) for lam, m, _ in mine if lam is not None]
        optimal = [damping_cell(m) for lam, m, _ in mine if lam is None]
        cells = fixed + ["-"] * (len(DAMPING_LAMBDAS) - len(fixed)) + optimal
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
        if kind == "stretch":
            shown = {("optimal" if lam is None else f"lambda {lam:g}"): run for lam, _, run in mine if lam in (None, 0.05, 1.0)}
    return "\n".join(lines) + "\n", shown


def damping_job(job):
    label, kind, dt, pparams, lam = job
    return run_controller_case((f"damping_{kind}", label, kind, dt, OPTIMAL if lam is None else {"lambda_fixed": lam}, pparams))


def damping_plot(shown, path):
    """lambda over time beside the singularity distance |det J| = l1 l2 |sin q2| (the default arm)
    and the peak torque, on the stretched-arm reference."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for label, run in shown.items():
        t, control = run["t"], run["t"] >= T_EXC
        ax[0].plot(t[control], run["lambda"][control], label=label)
        ax[1].plot(t[control], np.abs(np.sin(run["y"][control, 1])), label=label)
        ax[2].plot(t[control], np.abs(run["tau"][control]).max(axis=1), label=label)
    ax[0].set_ylabel("lambda")
    ax[1].set_ylabel("|det J| = |sin q2|")
    ax[2].set_ylabel("max |tau| [N m]")
    ax[2].set_yscale("log")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.legend(fontsize=8)
    fig.suptitle(f"Out to the stretched arm (reach {STRETCH_REACH} m) and back, 1 ms")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print(f"wrote {path}")


def write_docs(block, text):
    """Splice `text`, headed by the command that measured it, into docs/results.md between the
    markers of `block` (scripts/docs_tables.py)."""
    from docs_tables import ROOT as DOCS_ROOT, splice
    command = shlex.join([".venv/bin/python", "scripts/scenarios.py", *sys.argv[1:]])
    splice(DOCS_ROOT / "docs" / "results.md", block, f"Measured with `{command}`:\n\n{text}")
    print(f"wrote the table into docs/results.md ({block})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "out")
    ap.add_argument("--only", type=lambda s: set(s.split(",")), default=None)
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--window-sweep", action="store_true")
    ap.add_argument("--damping-sweep", action="store_true")
    ap.add_argument("--sampling", choices=sorted(SAMPLINGS), default=None,
                    help="the controller's sampling in every case (default: its own default, one_sample_delay)")
    ap.add_argument("--write-docs", action="store_true", help="also put the table into docs/results.md")
    ap.add_argument("--plain", action="store_true", help="run one after another in this process, not on a LocalCluster")
    ap.add_argument("--scheduler", help="run on the Dask cluster of this scheduler (tcp://HOST:PORT)")
    ap.add_argument("--resume", action="store_true", help="keep the runs already in DIR/scenarios*.parquet")
    ap.add_argument("--docs-block", default=None,
                    help="the markers in docs/results.md the table goes between (default: scenarios, "
                         "or window_sweep with --window-sweep)")
    args = ap.parse_args()
    if args.damping_sweep:
        text, shown = damping_sweep()
        args.out.mkdir(parents=True, exist_ok=True)
        damping_plot(shown, (ROOT / "docs" if args.write_docs else args.out) / "damping.png")
        if args.write_docs:
            write_docs(args.docs_block or "damping_sweep", text)
        return
    if args.window_sweep:
        text = window_sweep()
        if args.write_docs:
            write_docs(args.docs_block or "window_sweep", text)
        return
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    rows = run_campaign(args)
    md = table(rows)
    (args.out / "scenarios.md").write_text(md)
    if not args.no_plots:
        for row in rows:
            plot(row["key"], runs.series(row), args.out)
    print(md)
    print(f"{len(rows)} runs in {time.time() - t0:.0f} s; table in {args.out / 'scenarios.md'}")
    if args.write_docs:
        write_docs(args.docs_block or "scenarios", md)


def run_campaign(args):
    """The scenario campaign (the runs of --only, with --sampling) through the campaign runner, from
    scratch unless --resume; its rows in the file's order, as `result` gives them. Exits with the
    errors if a run failed."""
    c = dict(SCENARIOS)
    c["name"] = "scenarios" + ("" if args.sampling is None else f"_{args.sampling}")
    if args.sampling is not None:
        c["controller"] = {"sampling": SAMPLINGS[args.sampling]}
    if args.only is not None:
        c["runs"] = [r for r in c["runs"] if r["key"] in args.only]
    if not args.no_plots:
        c["series_every"] = 1
    path = args.out / f"{c['name']}.parquet"
    if not args.resume:
        path.unlink(missing_ok=True)
    results, _ = campaign.run(c, path, scheduler=args.scheduler, plain=args.plain)
    rows = [results.rows[campaign.run_id(s)] for s in campaign.expand(c)]
    failed = [f"{r['key']}: {r['status']}: {r['error']}" for r in rows if r["status"] in campaign.FAILED]
    if failed:
        sys.exit("scenarios.py: runs failed:\n" + "\n".join(failed))
    return [result(r, r) for r in rows]


if __name__ == "__main__":
    main()
