"""The closed-loop scenarios: the controller FMU against the plant FMU, and the model-based
baselines on the same plant, with the same references and metrics (docs/results.md).

Every controller run excites the arm for the default 11 s and then tracks for 12 s; the
reference starts at t = 11 s, and the metrics cover t >= 11 s. The baselines start at rest at
the same point and track the same reference from t = 0 for 12 s (scripts/baselines.py).
Metrics (scripts/baselines.metrics): RMS and max of |x_r - x_ee| (harness timing: rows at t_k
before the step), settled RMS on the bang-bang reference (1.0 s after a jump to 0.15 s before
the next), max |tau|, diverged (|q - q_start| > 1.5 rad or the plant failed), and the
controller's alarm output.

Usage: .venv/bin/python scripts/scenarios.py [--out DIR] [--only KEY,...] [--no-plots] [--sampling S]
                                             [--write-docs [--docs-block NAME]]
writes DIR/scenarios.md (the tables) and DIR/scenario_<key>.png; default DIR out/;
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
from baselines import (XC, bang_sine_reference, circle_reference, heavy_link2,  # noqa: E402
                       metrics, run_baseline)
from cosim import ROOT, cosimulate  # noqa: E402

T_EXC = 11.0     # the controller's default excitation_time
T_CTRL = 12.0    # tracking time after it
THESIS = {"n1_form": 2, "reference_preview": 1, "gamma_rule": 2}   # the thesis' law as written
LOADS = {"load_time": T_EXC}


GRAVITY = {"gravity": 9.81}
WALL = {"wall_enabled": True, "wall_normal[1]": 1.0, "wall_normal[2]": 0.0, "wall_offset": float(XC[0]) + 0.02,
        "wall_stiffness": 1e3, "wall_damping": 50.0}
STIFF_WALL = {**WALL, "wall_stiffness": 1e4}   # the stiff wall, held at 1 ms
T_WALL_SETTLED = 6.0   # the wall metrics run from this long after the start of tracking (4 s after the approach)


def reference(kind, t_start, centre=XC):
    if kind == "wall":
        return wall_reference(centre, t_start)
    if kind == "stretch":
        return stretch_reference(centre, t_start)
    return {"circle": circle_reference, "bang": bang_sine_reference}[kind](centre, t_start=t_start)


def wall_reference(centre, t_start, depth=0.05, period=4.0, amplitude=0.05, ramp_time=2.0):
    """x: a ramp of `depth` towards +x over `ramp_time` (the wall is 2 cm in front of the centre,
    so the reference ends 3 cm behind it; 2 s: 2.5 cm/s), y: a sine of `amplitude` along the wall
    from t_start + 2 s."""
    c = np.asarray(centre, float)
    w = 2 * np.pi / period

    def r(t):
        s = t - t_start
        ramp = min(max(s / ramp_time, 0.0), 1.0)
        ty = max(s - 2.0, 0.0)
        on = 1.0 if s > 2.0 else 0.0
        return np.array([c[0] + depth * ramp, c[1] + amplitude * np.sin(w * ty),
                         depth / ramp_time if 0.0 < s < ramp_time else 0.0, on * amplitude * w * np.cos(w * ty),
                         0.0, -on * amplitude * w * w * np.sin(w * ty)])
    return r


STRETCH_REACH = 1.995   # m, of the 2 m the arm reaches: q2 = 0.14 rad at the far end


def stretch_reference(centre, t_start, reach=STRETCH_REACH, period=4.0):
    """From `centre` out along the radius to `reach` from the base and back, a cosine profile of
    `period` repeated: the stretched-arm singularity (q2 = 0 at 2 m) approached three times."""
    c = np.asarray(centre, float)
    u = c / np.linalg.norm(c)
    a = reach - np.linalg.norm(c)
    w = 2 * np.pi / period

    def r(t):
        s = max(t - t_start, 0.0)
        on = 1.0 if t >= t_start else 0.0
        return np.concatenate([c + u * a * (1 - np.cos(w * s)) / 2, on * u * a * w * np.sin(w * s) / 2,
                               on * u * a * w * w * np.cos(w * s) / 2])
    return r


def rest_position(dt, cparams, pparams):
    """Where the excitation leaves the end-effector at t = 11 s (gravity makes the arm sag
    under the joint hold): the centre of the references of the gravity scenarios."""
    run = cosimulate(T_EXC, dt, controller_params=cparams, plant_params=pparams)
    return run["x_ee"][-1]


# (key, label, reference kind, dt, controller parameters, plant parameters)
CONTROLLER_CASES = [
    ("hinf_circle", "hinf, nominal", "circle", 0.01, {}, {}),
    ("hinf_bang", "hinf, nominal", "bang", 0.01, {}, {}),
    ("lead_circle", "hinf, reference fed 10 samples ahead (lead)", "circle", 0.01, {"reference_preview": 4}, {}),
    ("lead_bang", "hinf, reference fed 10 samples ahead (lead)", "bang", 0.01, {"reference_preview": 4}, {}),
    ("lead_bang_thesis_gamma", "hinf, lead, gamma_rule = thesis (3.29)", "bang", 0.01,
     {"reference_preview": 4, "gamma_rule": 2}, {}),
    ("h2_circle", "h2 with preview, nominal", "circle", 0.01, {"law": 2}, {}),
    ("h2_bang", "h2 with preview, nominal", "bang", 0.01, {"law": 2}, {}),
    ("robust_circle", "robust (Theorem 3.3), nominal", "circle", 0.01, {"law": 3}, {}),
    ("robust_bang", "robust (Theorem 3.3), nominal", "bang", 0.01, {"law": 3}, {}),
    ("robust_bang_load3", "robust, m2 x3 at the switch to control", "bang", 0.01, {"law": 3}, {**LOADS, "load_factor": 3.0}),
    ("hinf_circle_heavy2", "hinf, excited and run on m2 = 2", "circle", 0.01, {}, heavy_link2(2.0)),
    ("hinf_bang_heavy2", "hinf, excited and run on m2 = 2", "bang", 0.01, {}, heavy_link2(2.0)),
    ("hinf_circle_heavy3", "hinf, excited and run on m2 = 3", "circle", 0.01, {}, heavy_link2(3.0)),
    ("hinf_bang_heavy3", "hinf, excited and run on m2 = 3", "bang", 0.01, {}, heavy_link2(3.0)),
    ("hinf_circle_load2", "hinf, m2 x2 at the switch to control", "circle", 0.01, {}, {**LOADS, "load_factor": 2.0}),
    ("hinf_bang_load2", "hinf, m2 x2 at the switch to control", "bang", 0.01, {}, {**LOADS, "load_factor": 2.0}),
    ("hinf_circle_load3", "hinf, m2 x3 at the switch to control", "circle", 0.01, {}, {**LOADS, "load_factor": 3.0}),
    ("hinf_bang_load3", "hinf, m2 x3 at the switch to control", "bang", 0.01, {}, {**LOADS, "load_factor": 3.0}),
    ("gravity_hinf_circle", "hinf, gravity on", "circle", 0.01, {}, GRAVITY),
    ("gravity_bias_circle", "bias_removal, gravity on", "circle", 0.01, {"law": 6}, GRAVITY),
    ("gravity_hinf_bang", "hinf, gravity on", "bang", 0.01, {}, GRAVITY),
    ("gravity_bias_bang", "bias_removal, gravity on", "bang", 0.01, {"law": 6}, GRAVITY),
    ("hybrid_circle", "hybrid, free space", "circle", 0.01, {"law": 4}, {}),
    ("impedance_circle", "impedance, free space", "circle", 0.01, {"law": 5}, {}),
    ("wall_free_hinf", "hinf, the wall reference without a wall", "wall", 0.01, {}, {}),
    ("wall_hinf", "hinf, wall 1e3 N/m", "wall", 0.01, {}, WALL),
    ("wall_hybrid", "hybrid, f_d = 10 N, wall 1e3 N/m", "wall", 0.01, {"law": 4, "f_desired[1]": 10.0}, WALL),
    ("wall_hybrid_fd5", "hybrid, f_d = 5 N, wall 1e3 N/m", "wall", 0.01, {"law": 4, "f_desired[1]": 5.0}, WALL),
    ("wall_hybrid_thesis", "hybrid as the thesis writes it (force_loop off), f_d = 10 N, wall 1e3 N/m", "wall", 0.01,
     {"law": 4, "f_desired[1]": 10.0, "force_loop": False}, WALL),
    ("wall_impedance", "impedance, K = 300 N/m, wall 1e3 N/m", "wall", 0.01, {"law": 5}, WALL),
    ("wall_impedance_thesis", "impedance as the thesis writes it (force_loop off), wall 1e3 N/m", "wall", 0.01,
     {"law": 5, "force_loop": False}, WALL),
    ("wall_hinf_stiff", "hinf, wall 1e4 N/m", "wall", 0.01, {}, STIFF_WALL),
    ("wall_hybrid_stiff", "hybrid, f_d = 10 N, wall 1e4 N/m", "wall", 0.01, {"law": 4, "f_desired[1]": 10.0}, STIFF_WALL),
    ("wall_free_hinf_1ms", "hinf, the wall reference without a wall, dt = 1 ms", "wall", 0.001, {}, {}),
    ("wall_hinf_stiff_1ms", "hinf, wall 1e4 N/m, dt = 1 ms", "wall", 0.001, {}, STIFF_WALL),
    ("wall_hybrid_stiff_1ms", "hybrid, f_d = 10 N, wall 1e4 N/m, dt = 1 ms", "wall", 0.001,
     {"law": 4, "f_desired[1]": 10.0}, STIFF_WALL),
    ("wall_impedance_stiff_1ms", "impedance, K = 300 N/m, wall 1e4 N/m, dt = 1 ms", "wall", 0.001, {"law": 5}, STIFF_WALL),
    ("wall_impedance_stiff_1ms_dither", "impedance, K = 300 N/m, dither 2 %, wall 1e4 N/m, dt = 1 ms", "wall", 0.001,
     {"law": 5, "dither": 0.02}, STIFF_WALL),
    ("thesis_circle", "hinf as the thesis writes it", "circle", 0.01, THESIS, {}),
    ("thesis_bang", "hinf as the thesis writes it", "bang", 0.01, THESIS, {}),
    ("h2_thesis_circle", "h2 as the thesis writes it (3.65)", "circle", 0.01, {**THESIS, "law": 2}, {}),
    ("gamma_thesis_circle", "hinf, gamma_rule = thesis (3.29)", "circle", 0.01, {"gamma_rule": 2}, {}),
    ("gamma_thesis_bang", "hinf, gamma_rule = thesis (3.29)", "bang", 0.01, {"gamma_rule": 2}, {}),
    ("hinf_circle_1ms", "hinf, nominal, dt = 1 ms (defaults)", "circle", 0.001, {}, {}),
    ("hinf_bang_1ms", "hinf, nominal, dt = 1 ms (defaults)", "bang", 0.001, {}, {}),
    ("hinf_circle_load2_1ms", "hinf, m2 x2 at the switch, dt = 1 ms", "circle", 0.001, {}, {**LOADS, "load_factor": 2.0}),
    ("hinf_bang_load2_1ms", "hinf, m2 x2 at the switch, dt = 1 ms", "bang", 0.001, {}, {**LOADS, "load_factor": 2.0}),
    ("hinf_circle_load3_1ms", "hinf, m2 x3 at the switch, dt = 1 ms", "circle", 0.001, {}, {**LOADS, "load_factor": 3.0}),
    ("hinf_bang_load3_1ms", "hinf, m2 x3 at the switch, dt = 1 ms", "bang", 0.001, {}, {**LOADS, "load_factor": 3.0}),
]

# (key, label, baseline, reference kind, plant parameters, model)
BASELINE_CASES = [
    ("osc_circle", "OSC computed torque, exact model", "osc", "circle", {}, "exact"),
    ("osc_bang", "OSC computed torque, exact model", "osc", "bang", {}, "exact"),
    ("jpd_circle", "joint PD + DLS IK", "jpd", "circle", {}, "nominal"),
    ("jpd_bang", "joint PD + DLS IK", "jpd", "bang", {}, "nominal"),
    ("osc_nominal_circle_heavy2", "OSC, nominal model on m2 = 2", "osc", "circle", heavy_link2(2.0), "nominal"),
    ("osc_nominal_bang_heavy2", "OSC, nominal model on m2 = 2", "osc", "bang", heavy_link2(2.0), "nominal"),
    ("osc_nominal_circle_heavy3", "OSC, nominal model on m2 = 3", "osc", "circle", heavy_link2(3.0), "nominal"),
    ("osc_nominal_bang_heavy3", "OSC, nominal model on m2 = 3", "osc", "bang", heavy_link2(3.0), "nominal"),
    ("osc_circle_1ms", "OSC computed torque, exact model, dt = 1 ms", "osc", "circle", {}, "exact"),
    ("osc_bang_1ms", "OSC computed torque, exact model, dt = 1 ms", "osc", "bang", {}, "exact"),
]


def rms_after(run, t_from):
    """RMS of |x_r - x_ee| from t_from on (2 s after the start of tracking: the recovery window
    of a load change)."""
    late = run["t"] >= t_from
    e = np.linalg.norm(run["r"][late, :2] - run["x_ee"][late], axis=1)
    return float(np.sqrt(np.mean(e ** 2))) if late.any() else float("nan")


def wall_metrics(run):
    """Contact force along the wall normal (the plant's f is the force of the wall on the
    end-effector, along -x here: the end-effector pushes with -f), in control and once settled
    (T_WALL_SETTLED after the start), the tangential error once settled, and the apparent
    stiffness: settled force over the settled |x_r - x| along the normal (+ 0.0: no "-0" in the table)."""
    fx = -run["f"][:, 0]
    control = run["t"] >= T_EXC
    late = run["t"] >= T_EXC + T_WALL_SETTLED
    if not late.any():
        nan = float("nan")
        return dict(force_mean=nan, force_std=nan, force_max=nan, rms_tangential=nan, stiffness=nan)
    e_tan = run["r"][late, 1] - run["x_ee"][late, 1]
    force = float(fx[late].mean())
    deviation = float((run["r"][late, 0] - run["x_ee"][late, 0]).mean())
    return dict(force_mean=force, force_std=float(fx[late].std()), force_max=float(fx[control].max()) + 0.0,
                rms_tangential=float(np.sqrt(np.mean(e_tan ** 2))),
                stiffness=force / abs(deviation) if force > 0.1 else float("nan"))


def run_controller_case(case):
    key, label, kind, dt, cparams, pparams = case
    centre = rest_position(dt, cparams, pparams) if pparams.get("gravity", 0.0) else XC
    # with reference_preview = lead (4) the master feeds the reference `horizon` samples ahead
    lead = cparams.get("horizon", 10) * dt if cparams.get("reference_preview") == 4 else 0.0
    run = cosimulate(T_EXC + T_CTRL, dt, controller_params=cparams, plant_params=pparams,
                     reference=reference(kind, T_EXC, centre), reference_lead=lead)
    m = metrics(run, t0=T_EXC, settled=2.0 if kind == "bang" else None)
    control = run["t"] >= T_EXC - 1e-9
    if run["plant_failure"] is not None:
        m["diverged"], m["t_diverged"] = True, run["plant_failure"][0]
    m["alarm"] = int(np.bitwise_or.reduce(run["alarm"][control])) if control.any() else 0
    m["mode_control"] = bool(np.all(run["mode"][control] == 1)) if control.any() else False
    m["rms_after_2s"] = rms_after(run, T_EXC + 2.0)
    if kind == "wall":
        m.update(wall_metrics(run))
    m.update(key=key, label=label, kind=kind, dt=dt, source="controller")
    return m, run


def run_baseline_case(case, dt_override=None):
    key, label, name, kind, pparams, model = case
    dt = 0.001 if key.endswith("_1ms") else 0.01
    run = run_baseline(name, reference(kind, 0.0), T_CTRL, dt, pparams, model)
    m = metrics(run, t0=0.0, settled=2.0 if kind == "bang" else None)
    m["rms_after_2s"] = rms_after(run, 2.0)
    m.update(key=key, label=label, kind=kind, dt=dt, source="baseline", alarm=0)
    return m, run


SAMPLINGS = {"direct_feedthrough": 1, "one_sample_delay": 2}   # the controller's sampling items


def run_all(only=None, sampling=None):
    """Every case (or those keyed in `only`); `sampling` (an item of SAMPLINGS) overrides the
    controller's default one_sample_delay in every controller case."""
    results, runs = [], {}
    override = {} if sampling is None else {"sampling": SAMPLINGS[sampling]}
    for key, label, kind, dt, cparams, pparams in CONTROLLER_CASES:
        if only is None or key in only:
            m, run = run_controller_case((key, label, kind, dt, {**cparams, **override}, pparams))
            results.append(m)
            runs[key] = run
    for case in BASELINE_CASES:
        if only is None or case[0] in only:
            m, run = run_baseline_case(case)
            results.append(m)
            runs[case[0]] = run
    return results, runs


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
    results, runs = run_all(args.only, args.sampling)
    md = table(results)
    (args.out / "scenarios.md").write_text(md)
    if not args.no_plots:
        for key, run in runs.items():
            plot(key, run, args.out)
    print(md)
    print(f"{len(results)} runs in {time.time() - t0:.0f} s; table in {args.out / 'scenarios.md'}")
    if args.write_docs:
        write_docs(args.docs_block or "scenarios", md)


if __name__ == "__main__":
    main()
