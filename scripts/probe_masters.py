"""What each co-simulation master does with the FMUs, measured through a tracing shim.

The shim (scripts/fmi_trace.c, built here with the system C compiler) replaces the binary of
a copy of each FMU and logs every FMI call with its arguments (times in full precision) and
status; it can also make one chosen call report another status. With it this script runs the
closed loop in FMPy (both couplings, scripts/cosim.py), libcosim and Ecos (scripts/masters.py)
and prints, as JSON, per master: the doStep times and step sizes (and whether they are those
masters.master_clock reconstructs), the calls of initialization and of one step in order, and
what the master does when an FMU returns fmi2Warning, fmi2Discard, fmi2Error or fmi2Fatal from
fmi2DoStep or refuses an initial value. Each case runs in a child process, so that a master
that aborts the process is seen doing so. docs/masters.md reports the findings.

Usage: .venv/bin/python scripts/probe_masters.py [--steps N] [--clock-steps N] [--dt DT] [--keep DIR]
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import masters  # noqa: E402
from cosim import CONTROLLER_FMU, PLANT_FMU  # noqa: E402

HERE = Path(__file__).resolve().parent
STATUS = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}


def build_shim(out_dir):
    """Compile the tracing shim; returns the path of the shared object."""
    so = Path(out_dir) / "fmi_trace.so"
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-O1", "-shared", "-fPIC", "-o", str(so), str(HERE / "fmi_trace.c"), "-ldl", "-lpthread"],
                   check=True)
    return so


def traced_fmu(fmu, shim, out_dir):
    """A copy of `fmu` whose binary is the shim, the real binary beside it as <id>.so.real."""
    out = Path(out_dir) / Path(fmu).name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename.startswith("binaries/linux64/") and item.filename.endswith(".so"):
                dst.writestr(item.filename + ".real", data)
                dst.writestr(item.filename, Path(shim).read_bytes())
            else:
                dst.writestr(item, data)
    return out


def run_master(master, controller, plant, steps, dt, controller_params):
    """Run `steps` steps of the default closed loop in `master`; returns a summary dict."""
    try:
        run = masters.run(master, steps * dt, dt, controller_params=controller_params, controller_path=controller,
                          plant_path=plant)
    except Exception as e:  # cosim raises on a controller status above fmi2Warning; the harnesses on a refusal
        return {"completed": None, "error": f"{type(e).__name__}: {e}"}
    return {"completed": len(run["t"]), "error": run.get("failure") or run.get("plant_failure"),
            "alarm": int(run["alarm"].max()) if len(run["alarm"]) else None,
            "mode": sorted(set(int(m) for m in run["mode"])),
            "messages": [m for m in run["messages"] if "logEvents" not in m][:4]}


def child(args):
    """The body of one child process: a master, a case, a trace file (arguments in JSON)."""
    spec = json.loads(args.child)
    os.environ["FMI_TRACE"] = spec["trace"]
    if spec.get("inject"):
        os.environ["FMI_TRACE_INJECT"] = spec["inject"]
    summary = run_master(spec["master"], spec["controller"], spec["plant"], spec["steps"], spec["dt"],
                         spec.get("controller_params", {}))
    print("SUMMARY " + json.dumps(summary, default=str), flush=True)


def spawn(master, case, controller, plant, steps, dt, work, inject=None, controller_params=None):
    """Run one case in a child process; returns its exit code, summary, output tail and trace lines."""
    trace = Path(work) / f"{master}-{case}.trace"
    trace.unlink(missing_ok=True)
    spec = dict(master=master, controller=str(controller), plant=str(plant), steps=steps, dt=dt,
                trace=str(trace), inject=inject, controller_params=controller_params or {})
    proc = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)], capture_output=True, text=True,
                          timeout=600)
    summary = None
    for line in proc.stdout.splitlines():
        if line.startswith("SUMMARY "):
            summary = json.loads(line[len("SUMMARY "):])
    output = [ln for ln in (proc.stdout + proc.stderr).splitlines() if not ln.startswith("SUMMARY ")]
    lines = trace.read_text().splitlines() if trace.exists() else []
    return dict(returncode=proc.returncode, summary=summary, output=output[-8:], trace=lines)


def is_controller(instance):
    """Whether a traced instance name is the controller's (Ecos names instances by the FMU's path)."""
    return instance == "controller" or instance.endswith("MfoscPlanar2R.fmu")


def do_steps(lines):
    """(instance, t, h) of every fmi2DoStep in a trace, in call order."""
    pat = re.compile(r"^(\S+) fmi2DoStep t=(\S+) \(\S+\) h=(\S+) \(\S+\)")
    return [(m.group(1), float(m.group(2)), float(m.group(3))) for m in map(pat.match, lines) if m]


def one_step(lines, k):
    """The calls between the k-th and the (k+1)-th controller doStep (the k-th step's traffic),
    one entry per call: instance, function, count of values; LOG lines left out."""
    idx = [i for i, ln in enumerate(lines) if " fmi2DoStep " in ln and is_controller(ln.split()[0])]
    if len(idx) < k + 2:
        return []
    calls = []
    for ln in lines[idx[k]:idx[k + 1]]:
        parts = ln.split()
        if parts[1] == "LOG":
            continue
        n = next((p for p in parts if p.startswith("n=")), "")
        calls.append(f"{parts[0]} {parts[1]} {n}".strip())
    return calls


def init_calls(lines):
    """Calls up to the first doStep, with consecutive repeats folded."""
    first = next((i for i, ln in enumerate(lines) if " fmi2DoStep " in ln), len(lines))
    calls = []
    for ln in lines[:first]:
        parts = ln.split()
        if parts[1] == "LOG":
            continue
        n = next((p for p in parts if p.startswith("n=")), "")
        calls.append(f"{parts[0]} {parts[1]} {n}".strip())
    return calls


def clock_summary(master, lines, dt):
    """The controller's doStep times and step sizes: the most frequent sizes, the first times,
    the largest |t_k - k dt|, and whether all are exactly those masters.master_clock gives."""
    steps = [(t, h) for inst, t, h in do_steps(lines) if is_controller(inst)]
    sizes = Counter(repr(h) for _, h in steps)
    deviation = max((abs(t - k * dt) for k, (t, _) in enumerate(steps)), default=0.0)
    times, hs = masters.master_clock(master, len(steps), dt)
    expected = [(k * dt, dt) for k in range(len(steps))] if times is None else \
        [(t, b - t if hs is None else hs[k]) for k, (t, b) in enumerate(zip(times, times[1:]))]
    return dict(step_sizes=dict(sizes.most_common(6)), distinct_step_sizes=len(sizes),
                times=[repr(t) for t, _ in steps[:8]], max_time_minus_k_dt=deviation, steps=len(steps),
                as_master_clock=steps == expected)


def logs(lines):
    return [ln for ln in lines if " LOG " in ln or "INJECTED" in ln]


def probe(steps, clock_steps, dt, work):
    """All cases for all masters; returns a JSON-able report."""
    shim = build_shim(work)
    controller, plant = (traced_fmu(p, shim, work) for p in (CONTROLLER_FMU, PLANT_FMU))
    report = {}
    for master in masters.MASTERS:
        base = spawn(master, "clock", controller, plant, clock_steps, dt, work)
        entry = dict(normal=dict(returncode=base["returncode"], summary=base["summary"], output=base["output"]),
                     clock=clock_summary(master, base["trace"], dt), init=init_calls(base["trace"]),
                     step_1=one_step(base["trace"], 1), logs=logs(base["trace"])[:6])
        names = {"controller": "controller", "plant": "plant"} if master != "ecos" else {
            "controller": str(controller), "plant": str(plant)}
        cases = {f"doStep {STATUS[s]} (controller, step 3)": dict(inject=f"fmi2DoStep:{names['controller']}:3:{s}")
                 for s in (1, 2, 3, 4)}
        cases["doStep fmi2Error (plant, step 3)"] = dict(inject=f"fmi2DoStep:{names['plant']}:3:3")
        cases["initial value refused (sample_time = -1)"] = dict(controller_params={"sample_time": -1.0})
        cases["sample_time 0.003 (every doStep refused)"] = dict(controller_params={"sample_time": 0.003})
        for name, kwargs in cases.items():
            res = spawn(master, re.sub(r"\W+", "_", name), controller, plant, steps, dt, work, **kwargs)
            entry[name] = dict(returncode=res["returncode"], summary=res["summary"], output=res["output"],
                               do_steps=len(do_steps(res["trace"])),
                               last_calls=[ln.split(" ->")[0][:140] for ln in res["trace"][-4:]],
                               logs=logs(res["trace"])[:4])
        report[master] = entry
    return report


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=6, help="steps of each error case")
    ap.add_argument("--clock-steps", type=int, default=150, help="steps of the run whose clock is reported")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--keep", help="keep the traced FMUs and the traces in this directory")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="probe_masters_"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        print(json.dumps(probe(args.steps, args.clock_steps, args.dt, work), indent=1, default=str))
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
