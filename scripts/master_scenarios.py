"""The closed-loop scenarios run in every master (scripts/masters.py): their parameters, the
runs in a process pool, their metrics, and the table of docs/sampling.md.

- hold: the default closed loop (reference held at the start position x0, the plant's x_ee at
  t = 0); hold_direct: the same with sampling = direct_feedthrough (10 ms only);
- circle: radius 0.1 m, period 8 s, starting at x0 at the switch to control;
- wall: law = hybrid, f_d = 10 N against scripts/scenarios.py's wall and wall reference
  (1e3 N/m at 10 ms, 1e4 N/m at 1 ms).
At 10 ms every run lasts the default 20 s (hold_direct 13 s); at 1 ms the control phase is
shortened: 3 s (hold), 4 s (circle), 5 s (wall: the force loop's time constant on 1e4 N/m is
B / k = 0.05 s, settled by exp(-40) 2 s after the 2 s approach). The excitation keeps its
defaults (11 s).

Usage: .venv/bin/python scripts/master_scenarios.py [--write-docs]
prints the table (about 3 min on 2 cores); --write-docs also puts it into docs/sampling.md.
"""
import concurrent.futures
import multiprocessing
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import masters  # noqa: E402
import runs  # noqa: E402
import scenarios  # noqa: E402
from baselines import circle_reference  # noqa: E402
from cosim import CONTROLLER_FMU, PLANT_FMU  # noqa: E402

DTS = (0.01, 0.001)
T_SWITCH = scenarios.T_EXC                      # the controller's default excitation_time
DURATION = {0.01: {"hold": 20.0, "hold_direct": 13.0, "circle": 20.0, "wall": 20.0},
            0.001: {"hold": 14.0, "circle": 15.0, "wall": 16.0}}
FORCE_FROM = {0.01: scenarios.T_WALL_SETTLED, 0.001: 4.0}   # force metrics from this long after the switch
WALL = {0.01: scenarios.WALL, 0.001: scenarios.STIFF_WALL}
F_DESIRED = 10.0
HYBRID = {"law": 4, "f_desired[1]": F_DESIRED}   # law item 4: hybrid
FORCE_TOLERANCE = 0.03         # of f_d, the mean force; its standard deviation within 5 %
SAMPLINGS = {"hold": 2, "hold_direct": 1}   # sampling: one_sample_delay (the default), direct_feedthrough


def scenario(kind, dt, x0):
    """(controller parameters, plant parameters, reference) of a scenario at step dt."""
    if kind in SAMPLINGS:
        return {"sampling": SAMPLINGS[kind]}, {}, None
    if kind == "circle":
        return {}, {}, circle_reference(x0, t_start=T_SWITCH)
    return HYBRID, WALL[dt], runs.wall_reference(x0, T_SWITCH)


def simulate(job):
    """One run (in a worker process): job = (master, dt, kind, clock_of), clock_of naming the
    master whose communication points an FMPy loop follows, or None."""
    master, dt, kind, clock_of = job
    x0 = masters.start_position(PLANT_FMU, {})
    cparams, pparams, reference = scenario(kind, dt, x0)
    duration = DURATION[dt][kind]
    times, steps = masters.master_clock(clock_of, int(round(duration / dt)), dt)
    clock = {"times": times, "steps": steps} if clock_of else {}
    return masters.run(master, duration, dt, controller_params=cparams, plant_params=pparams, reference=reference,
                       controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU, **clock)


def run_jobs(jobs):
    """{job: record or the exception it raised}, in two worker processes."""
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        futures = {job: pool.submit(simulate, job) for job in jobs}
        out = {}
        for job, future in futures.items():
            try:
                out[job] = future.result()
            except Exception as e:  # reported by whoever reads this run
                out[job] = e
    return out


def control_phase(rec):
    """Rows from the switch to control (the first mode != 0) on."""
    switched = np.flatnonzero(rec["mode"] != 0)
    assert switched.size, "the controller never left the excitation"
    sel = np.zeros(len(rec["t"]), bool)
    sel[switched[0]:] = True
    return sel


def distance(rec):
    return np.linalg.norm(rec["x_ee"] - rec["r"][:, :2], axis=1)


def settled_force(rec, dt):
    """The contact force the arm exerts (the plant's f is the wall's on the end-effector, along
    -x) from FORCE_FROM after the switch."""
    return -rec["f"][rec["t"] >= T_SWITCH + FORCE_FROM[dt], 0]


def force_regulated(rec, dt):
    """The settled force within FORCE_TOLERANCE of f_d (std within 5 %), in control throughout
    and without an alarm."""
    control = control_phase(rec)
    force = settled_force(rec, dt)
    return (np.all(rec["mode"][control] == 1) and not rec["alarm"][control].any()
            and abs(force.mean() - F_DESIRED) <= FORCE_TOLERANCE * F_DESIRED and force.std() <= 0.05 * F_DESIRED)


def table():
    """The Markdown table of docs/sampling.md: per master and step, the largest distance from
    the held reference after the switch, the circle's RMS over the control phase, the wall's
    settled force (or the alarm when the contact is lost)."""
    kinds = ("hold", "circle", "wall")
    jobs = [(m, dt, kind, None) for dt in DTS for kind in kinds for m in masters.MASTERS]
    jobs += [(m, 0.01, "hold_direct", None) for m in masters.MASTERS]
    runs = run_jobs(jobs)
    rows = ["| master | dt [ms] | hold: max after the switch [mm] | circle RMS [mm] | hybrid wall: force [N] (std) "
            "| direct feedthrough, hold [mm] |", "|---|---|---|---|---|---|"]
    for dt in DTS:
        for m in masters.MASTERS:
            hold, circle, wall = (runs[(m, dt, k, None)] for k in kinds)
            cells = [f"{1e3 * distance(hold)[control_phase(hold)].max():.3g}",
                     f"{1e3 * np.sqrt(np.mean(distance(circle)[control_phase(circle)] ** 2)):.3g}"]
            force = settled_force(wall, dt)
            alarm = int(np.bitwise_or.reduce(wall["alarm"][control_phase(wall)]))
            cells.append(f"{force.mean():.2f} ({force.std():.2g})" + (f", alarm {alarm}" if alarm else ""))
            direct = runs.get((m, dt, "hold_direct", None))
            cells.append(f"{1e3 * distance(direct)[control_phase(direct)].max():.3g}" if direct is not None else "")
            rows.append(f"| {m} | {1e3 * dt:g} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write-docs", action="store_true", help="put the table into docs/sampling.md")
    args = ap.parse_args()
    text = table()
    print(text)
    if args.write_docs:
        from docs_tables import ROOT, splice
        splice(ROOT / "docs" / "sampling.md", "master_scenarios", "Measured with `.venv/bin/python scripts/master_scenarios.py --write-docs`:\n\n" + text)


if __name__ == "__main__":
    main()
