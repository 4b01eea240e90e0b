"""One closed-loop run from its flat parameters (a "spec"), and its metrics: what every scenario
table of scripts/ and every campaign task (scripts/campaign.py) runs, so that there is one way to
run a scenario.

A spec maps names to values: `dt`, `duration`, `controller_fmu`, `plant_fmu` (names in
target/fmu/ or paths), `series_every`, `baseline` (osc or jpd: a model-based baseline of
scripts/baselines.py on the plant instead of the controller FMU) and `baseline_model` (exact or
nominal), `key` and `label` (names only), `fault`; and SECTION.NAME for the sections
  controller  a parameter of the controller FMU
  plant       a parameter of the plant FMU
  arm         a two-link arm of uniform rods: l1, l2, m1, m2, friction (the plant gets the masses
              and inertias, the controller the lengths only)
  wall        a wall of normal +x at `gap` in front of the reference's centre: stiffness, damping,
              gap, from_switch (there from the switch to control, or from t = 0)
  reference   kind (circle, bang, wall, stretch, hold), centre ([x, y]; "rest": where the
              excitation leaves the arm, for gravity; default F(q_start)), radius, period,
              amplitude, ramp_time
"""
import atexit
import io
import os
import shutil
import tempfile
import time
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

import sys
sys.path.insert(0, str(Path(__file__).resolve().parent))
from baselines import Q0, ArmModel, bang_sine_reference, circle_reference, metrics, run_baseline  # noqa: E402
from cosim import cosimulate  # noqa: E402

T_EXC = 11.0            # s: the controller's default excitation_time, the switch to control
T_BASELINE = 12.0       # s: a baseline tracks from t = 0 for this long
T_WALL_SETTLED = 6.0    # s: the wall metrics run from this long after the switch (4 s after the approach)
STRETCH_REACH = 1.995   # m, of the 2 m the default arm reaches: q2 = 0.14 rad at the far end
REFERENCES = ("circle", "bang", "wall", "stretch", "hold")
SECTIONS = ("controller", "plant", "arm", "wall", "reference")
RUN_KEYS = ("dt", "duration", "controller_fmu", "plant_fmu", "series_every", "fault", "baseline", "baseline_model",
            "key", "label")
ARM_KEYS = {"l1": 1.0, "l2": 1.0, "m1": 1.0, "m2": 1.0, "friction": 0.0}
WALL_KEYS = {"stiffness": 1e3, "damping": 50.0, "gap": 0.02, "from_switch": True}
REFERENCE_KEYS = ("kind", "centre", "radius", "period", "amplitude", "ramp_time")


class SpecError(ValueError):
    """A spec that cannot be run, with the reason."""


def check_name(name):
    """Refuse a parameter name that is neither a run key nor SECTION.NAME of a known section."""
    if name not in RUN_KEYS and ("." not in name or name.split(".", 1)[0] not in SECTIONS):
        raise SpecError(f"{name!r}: one of {RUN_KEYS} or SECTION.NAME with SECTION in {SECTIONS}")


# ------------------------------------------------------------------------------- the ingredients
def arm(l1, l2, m1, m2, friction=0.0):
    """Plant parameters of a two-link arm of uniform rods (friction: viscous, half of it Coulomb)."""
    p = {"link_length[1]": l1, "link_length[2]": l2, "link_mass[1]": m1, "link_mass[2]": m2,
         "com_distance[1]": l1 / 2, "com_distance[2]": l2 / 2,
         "link_inertia[1]": m1 * l1 * l1 / 12, "link_inertia[2]": m2 * l2 * l2 / 12}
    if friction:
        p.update({f"viscous_friction[{j}]": friction for j in (1, 2)})
        p.update({f"coulomb_friction[{j}]": friction / 2 for j in (1, 2)})
    return p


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


def errors(run):
    """|x_r - x_ee| per row."""
    return np.linalg.norm(run["r"][:, :2] - run["x_ee"], axis=1)


def rms(e, mask):
    return float(np.sqrt(np.mean(e[mask] ** 2))) if mask.any() else float("nan")


def wall_metrics(run, t_start=T_EXC):
    """Contact force along the wall normal (the plant's f is the force of the wall on the
    end-effector, along -x here: the end-effector pushes with -f), in control and once settled
    (T_WALL_SETTLED after the switch at t_start), the tangential error once settled, and the
    apparent stiffness: settled force over the settled |x_r - x| along the normal (+ 0.0: no "-0"
    in the tables)."""
    fx = -run["f"][:, 0]
    control = run["t"] >= t_start
    late = run["t"] >= t_start + T_WALL_SETTLED
    if not late.any():
        nan = float("nan")
        return dict(force_mean=nan, force_std=nan, force_max=nan, rms_tangential=nan, stiffness=nan)
    e_tan = run["r"][late, 1] - run["x_ee"][late, 1]
    force = float(fx[late].mean())
    deviation = float((run["r"][late, 0] - run["x_ee"][late, 0]).mean())
    return dict(force_mean=force, force_std=float(fx[late].std()), force_max=float(fx[control].max()) + 0.0,
                rms_tangential=float(np.sqrt(np.mean(e_tan ** 2))),
                stiffness=force / abs(deviation) if force > 0.1 else float("nan"))


# ------------------------------------------------------------------------------- the FMUs in a process
class FmuFile(NamedTuple):
    """An FMU's bytes (a campaign sends them to each worker once, scripts/campaign.py)."""
    name: str
    digest: str
    data: bytes


_EXTRACTED = {}   # digest -> directory, in this process
_SCRATCH = []


def extracted(fmu):
    """The directory of `fmu` extracted in this process, once (removed when the process exits)."""
    d = _EXTRACTED.get(fmu.digest)
    if d is None:
        if not _SCRATCH:
            _SCRATCH.append(tempfile.mkdtemp(prefix="mfosc-runs-"))
            atexit.register(shutil.rmtree, _SCRATCH[0], True)
        d = os.path.join(_SCRATCH[0], fmu.digest[:16])
        with zipfile.ZipFile(io.BytesIO(fmu.data)) as z:
            z.extractall(d)
        _EXTRACTED[fmu.digest] = d
    return d


# ------------------------------------------------------------------------------- a run
class RunTimeout(Exception):
    """A run that went past its wall-clock deadline."""


class Setup(NamedTuple):
    controller: dict   # the controller FMU's parameters
    plant: dict        # the plant FMU's parameters
    reference: dict    # the reference's keys
    duration: float
    t_start: float     # the switch to control (0 for a baseline)
    lead: float        # s the reference is fed ahead (reference_preview = lead)


def setup(spec):
    """The parameters of the FMUs and the reference of `spec` (the wall placed later, once the
    centre is known: see centre_and_wall)."""
    sections = {s: {} for s in SECTIONS}
    for key, value in spec.items():
        check_name(key)
        if "." in key:
            section, name = key.split(".", 1)
            sections[section][name] = value
    for section, keys in (("arm", ARM_KEYS), ("wall", WALL_KEYS), ("reference", REFERENCE_KEYS)):
        unknown = set(sections[section]) - set(keys)
        if unknown:
            raise SpecError(f"{section}.{sorted(unknown)[0]}: the {section}'s keys are {sorted(keys)}")
    if sections["reference"].get("kind", "circle") not in REFERENCES:
        raise SpecError(f"reference {sections['reference']['kind']!r}: one of {REFERENCES}")
    controller, plant = {}, {}
    if sections["arm"]:
        a = {**ARM_KEYS, **sections["arm"]}
        plant.update(arm(a["l1"], a["l2"], a["m1"], a["m2"], a["friction"]))
        controller.update({"link_length[1]": a["l1"], "link_length[2]": a["l2"]})   # told the lengths, nothing else
    plant.update(sections["plant"])
    controller.update(sections["controller"])
    baseline = bool(spec.get("baseline"))
    t_start = 0.0 if baseline else float(controller.get("excitation_time", T_EXC))
    # with reference_preview = lead (4) the master feeds the reference `horizon` samples ahead
    lead = controller.get("horizon", 10) * spec["dt"] if controller.get("reference_preview") == 4 else 0.0
    duration = float(spec.get("duration", T_BASELINE if baseline else t_start + 12.0))
    return Setup(controller, plant, {"kind": "circle", **sections["reference"]}, duration, t_start, lead), sections["wall"]


def centre_and_wall(s, wall, rest):
    """The reference's centre (`rest()` computes where the excitation leaves the arm) and the plant
    parameters with the wall placed in front of it."""
    ref, plant = s.reference, dict(s.plant)
    if isinstance(ref.get("centre"), str):
        if ref["centre"] != "rest":
            raise SpecError(f"reference.centre {ref['centre']!r}: [x, y] or \"rest\"")
        centre = rest()
    elif "centre" in ref:
        centre = np.asarray(ref["centre"], float)
    else:
        q_start = np.array([plant.get("q_start[1]", Q0[0]), plant.get("q_start[2]", Q0[1])], float)
        centre = ArmModel.from_params(plant).fk(q_start)
    if wall:
        w = {**WALL_KEYS, **wall}
        plant.update({"wall_enabled": True, "wall_normal[1]": 1.0, "wall_normal[2]": 0.0,
                      "wall_offset": float(centre[0]) + w["gap"], "wall_stiffness": w["stiffness"],
                      "wall_damping": w["damping"], **({"wall_time": s.t_start} if w["from_switch"] else {})})
    return centre, plant


def reference(ref, centre, t_start):
    """r(t) of the reference keys `ref` through `centre` from t_start (None: hold the start)."""
    kind = ref["kind"]
    if kind == "circle":
        return circle_reference(centre, radius=ref.get("radius", 0.1), period=ref.get("period", 8.0), t_start=t_start)
    if kind == "bang":
        return bang_sine_reference(centre, amplitude=ref.get("amplitude", 0.1), t_start=t_start)
    if kind == "wall":
        return wall_reference(centre, t_start, ramp_time=ref.get("ramp_time", 2.0))
    if kind == "stretch":
        return stretch_reference(centre, t_start)
    return None


def simulate(spec, fmus, deadline=None, before_step=None):
    """Run `spec` with the FmuFiles `fmus` (name -> FmuFile); (metrics, run). Raises RunTimeout
    after the wall-clock time `deadline` (time.monotonic) and SpecError for a spec it cannot run;
    `before_step(k, controller, plant)` as cosim.cosimulate's (a controller run only)."""
    s, wall = setup(spec)
    controller_path = extracted(fmus[spec.get("controller_fmu", "MfoscPlanar2R")])
    plant_path = extracted(fmus[spec.get("plant_fmu", "Planar2RArm")])

    def rest():   # where the excitation leaves the end-effector (gravity makes the arm sag under the joint hold)
        return cosimulate(s.t_start, spec["dt"], controller_params=s.controller, plant_params=s.plant,
                          controller_path=controller_path, plant_path=plant_path)["x_ee"][-1]

    centre, plant = centre_and_wall(s, wall, rest)
    r = reference(s.reference, centre, s.t_start)
    if spec.get("baseline"):
        run = run_baseline(spec["baseline"], r, s.duration, spec["dt"], plant, spec.get("baseline_model"),
                           plant_path=plant_path)
    else:
        def watchdog(k, controller, plant_slave):
            if deadline is not None and k % 50 == 0 and time.monotonic() > deadline:
                raise RunTimeout(f"still running at t = {k * spec['dt']:.2f} s of {s.duration:g} s")
            if before_step is not None:
                before_step(k, controller, plant_slave)

        run = cosimulate(s.duration, spec["dt"], controller_params=s.controller, plant_params=plant, reference=r,
                         controller_path=controller_path, plant_path=plant_path, before_step=watchdog,
                         reference_lead=s.lead)
    return measure(run, spec, s.t_start, plant), run


def _f(x):
    """A metric as a plain float (NaN for none)."""
    return float("nan") if x is None else float(x)


def measure(run, spec, t_start, plant):
    """The metrics of a run (SI units; t_start: the switch to control), docs/campaigns.md "A row".

    rms, max: |x_r - x_ee| from t_start on; rms_after_2s: from t_start + 2 s; rms_final: over the
    last 2 s; rms_settled (bang): from 1 s after each jump to 0.15 s before the next; tau_max;
    diverged (non-finite, |q - q_start| > 1.5 rad, or the plant refused a step), t_diverged;
    plant_failed (non-finite, or the plant refused a step);
    alarm: the alarm bits seen in control; changes: the change detections in control;
    control_fraction: of the samples after the switch, those in control mode (the controller
    stays in excitation, with a warning, until a predictor passes its rank gate); warnings: the
    controller's log messages of status warning and above. With plant.load_time: rms_before
    (from 2 s after the switch to the change), max_after (2 s after it), rms_late (from 2 s after
    it). With a wall or the wall reference: wall_metrics, and the largest error and force of the
    approach (the T_WALL_SETTLED after the switch)."""
    t, e = run["t"], errors(run)
    control = t >= t_start - 1e-9
    out = {"steps": int(len(t))}
    if control.any():
        m = metrics(run, t0=t_start, settled=2.0 if spec.get("reference.kind") == "bang" else None)
        out.update(rms=m["rms"], max=m["max"], tau_max=m["tau_max"], diverged=m["diverged"], t_diverged=_f(m["t_diverged"]))
        if "rms_settled" in m:
            out["rms_settled"] = m["rms_settled"]
    else:
        # a run that ends before the switch to control has no tracking metrics
        out.update(rms=float("nan"), max=float("nan"), tau_max=float("nan"), diverged=False, t_diverged=float("nan"))
    if run.get("plant_failure") is not None:
        out["diverged"], out["t_diverged"] = True, float(run["plant_failure"][0])
    # the plant refused a step or the error is not finite (diverged also counts an arm thrown far)
    out["plant_failed"] = bool(run.get("plant_failure") is not None or not np.all(np.isfinite(e)))
    out["diverged"] = bool(out["diverged"] or out["plant_failed"])
    out["rms_after_2s"] = rms(e, t >= t_start + 2.0)
    out["rms_final"] = rms(e, t >= t[-1] - 2.0 + 1e-9)
    if "mode" in run:   # the controller FMU's diagnostics (a baseline has none)
        out["control_fraction"] = float(np.mean(run["mode"][control] == 1)) if control.any() else float("nan")
        out["warnings"] = int(sum(status >= 1 for status, _, _ in run["messages"]))
        out["alarm"] = int(np.bitwise_or.reduce(run["alarm"][control])) if control.any() else 0
        out["changes"] = int(np.sum(np.diff(run["change_detected"][control].astype(int)) > 0)) if control.any() else 0
    load_time = plant.get("load_time")
    if load_time is not None:
        after = (t >= load_time) & (t < load_time + 2.0)
        out.update(rms_before=rms(e, (t >= t_start + 2.0) & (t < load_time)),
                   max_after=float(e[after].max()) if after.any() else float("nan"),
                   rms_late=rms(e, t >= load_time + 2.0))
    if plant.get("wall_enabled") or spec.get("reference.kind") == "wall":
        approach = (t >= t_start) & (t < t_start + T_WALL_SETTLED)
        out.update(wall_metrics(run, t_start),
                   max_error_approach=float(e[approach].max()) if approach.any() else float("nan"),
                   force_max_approach=float((-run["f"][approach, 0]).max()) if approach.any() else float("nan"))
    every = int(spec.get("series_every", 0) or 0)
    if every > 0:
        out.update({"series.t": t[::every].tolist(), "series.x_ee": run["x_ee"][::every].tolist(),
                    "series.r": run["r"][::every, :2].tolist(), "series.tau": run["tau"][::every].tolist()})
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in out.items()}


def series(row):
    """The time series kept in a row (series_every) as the arrays of a run: t, x_ee, r, tau."""
    return {"t": np.asarray(row["series.t"]), "x_ee": np.asarray(row["series.x_ee"]),
            "r": np.asarray(row["series.r"]), "tau": np.asarray(row["series.tau"])}
