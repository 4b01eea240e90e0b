"""Co-simulation harness: the controller FMU MfoscPlanar2R coupled to the plant FMU
Planar2RArm in a fixed-step loop, driven through FMPy's FMI 2.0 API.

At every communication point t_k (step dt = the controller's sample time), coupling
"gauss_seidel" (the default):
  plant outputs y, tau_g, f  ->  controller inputs;  reference r(t_k) -> controller;
  controller output tau_opt  ->  plant input tau;    then both doStep(t_k, dt).
Coupling "jacobi", the way libcosim and Ecos couple (scripts/masters.py, docs/masters.md):
  both doStep(t_k, dt) with the inputs set at t_k; then every output is read (plant y, tau_g,
  f; controller tau_opt), then every input set for t_k+1.
The plant holds tau over [t_k, t_k + dt); its y at t_k + dt is measured at the end of the step
(qddot under the held torque), the controller's sampling convention.

Used by the tests and by the main job (scripts/run.py).
"""
import os
import shutil
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "fmu"
CONTROLLER_FMU = FMU_DIR / "MfoscPlanar2R.fmu"
PLANT_FMU = FMU_DIR / "Planar2RArm.fmu"

# FMPy's native logger proxy (fmpy.logging.addLoggerProxy) formats the variadic message,
# which ctypes cannot do, but keeps a single global Python callback: so all instances share one
# callback struct, and messages are routed by instance name.
_SINKS = {}
_CALLBACKS = None


def _shared_callbacks():
    global _CALLBACKS
    if _CALLBACKS is None:
        from ctypes import byref

        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE, calloc, free)
        from fmpy.logging import addLoggerProxy

        def logger(_env, name, status, category, message):
            sink = _SINKS.get(name.decode())
            if sink is not None:
                sink((status, category.decode(), message.decode()))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        _CALLBACKS = callbacks
    return _CALLBACKS


class Refused(ValueError):
    """A value an FMU refused, with the FMU's own message."""


class Slave:
    """One FMU instance with variables by name; parameters are set before initialization.

    `path`: the .fmu (extracted for this instance, the files removed at close), or the directory
    of an FMU extracted already (used as it is and left in place: a campaign worker extracts
    each FMU once, scripts/campaign.py)."""

    def __init__(self, path, name, params=None, logger=None):
        path = str(path)
        extracted = Path(path).is_dir()
        if not extracted and not Path(path).is_file():
            raise FileNotFoundError(f"{path} is missing: build the FMUs with `cargo run -p fmu-build`")
        if name in _SINKS:
            raise ValueError(f"an instance named {name!r} exists already (messages are routed by name)")
        self.md = fmpy.read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.messages = []
        self.name = name
        self.dir = None if extracted else fmpy.extract(path)
        unzipped = path if extracted else self.dir
        self.fmu = None
        try:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
            _SINKS[name] = logger or self.messages.append
            self.fmu.instantiate(callbacks=_shared_callbacks())
            self.fmu.setupExperiment(startTime=0.0)
            self.set(params or {})
        except BaseException:
            self.close()  # a refused parameter leaves neither an instance nor the extracted files
            raise

    def set(self, values):
        """Set variables by name; a value the FMU refuses raises Refused with the FMU's message."""
        for name, value in values.items():
            if name not in self.vr:
                raise KeyError(f"{self.name}: no variable {name!r} in {self.md.modelName}")
            vr, ty = self.vr[name], self.types[name]
            try:
                if ty == "Real":
                    self.fmu.setReal([vr], [float(value)])
                elif ty in ("Integer", "Enumeration"):
                    self.fmu.setInteger([vr], [int(value)])
                elif ty == "Boolean":
                    self.fmu.setBoolean([vr], [bool(value)])
                else:
                    raise TypeError(f"{name}: type {ty}")
            except FMICallException as exc:
                said = "; ".join(m[2] for m in self.messages[-2:]) or "(no message logged)"
                raise Refused(f"{self.name} refused {name} = {value!r}: {said}") from exc

    def vrs(self, name, n=None):
        """The value references of name[1..n] (n: all of the array's)."""
        n = self.size(name) if n is None else n
        return [self.vr[f"{name}[{k}]"] for k in range(1, n + 1)]

    def size(self, name):
        """The length of the array variable `name`."""
        n = 0
        while f"{name}[{n + 1}]" in self.vr:
            n += 1
        return n

    def close(self):
        fmu, self.fmu = self.fmu, None
        try:
            if fmu is not None and getattr(fmu, "component", None) is not None:
                try:
                    fmu.terminate()
                except Exception:
                    pass
                fmu.freeInstance()
            elif fmu is not None:
                fmu.freeLibrary()
        finally:
            _SINKS.pop(self.name, None)
            if self.dir is not None:
                shutil.rmtree(self.dir, ignore_errors=True)


def hold_reference(x0):
    """The reference that stays at the starting position x0 (l,)."""
    x0 = np.asarray(x0, float)
    r = np.concatenate([x0, np.zeros(2 * len(x0))])
    return lambda t: r


COUPLINGS = ("gauss_seidel", "jacobi")


class _Pair:
    """The controller and the plant, with the value references the loop moves between them."""

    def __init__(self, controller, plant):
        self.controller, self.plant = controller, plant
        # joints n and operational coordinates l of the arm (the 2R: 2 and 2; a URDF arm: n and 3, or 6 for its pose)
        self.n, self.l = controller.size("tau_opt"), controller.size("f")
        self.plant_out = [plant.vrs("y"), plant.vrs("tau_g"), plant.vrs("f"), plant.vrs("x_ee")]
        # a pose controller's wrench f[1..6] takes the plant's contact force in f[1..3]
        self.controller_in = [controller.vrs("y"), controller.vrs("tau_g"), controller.vrs("f")[:plant.size("f")]]
        self.fed_outputs = [0, 1, 2]
        # a parallel manipulator's passive joint torques tau_p, when both have them
        if controller.size("tau_p") and plant.size("tau_p"):
            self.plant_out.append(plant.vrs("tau_p"))
            self.controller_in.append(controller.vrs("tau_p"))
            self.fed_outputs.append(4)
        self.vr_r = controller.vrs("r")
        self.vr_tau_c, self.vr_tau_p = controller.vrs("tau_opt"), plant.vrs("tau")
        self.vr_diag = controller.vrs("x") + controller.vrs("y_pred") + [
            controller.vr[n] for n in ("lambda", "gamma", "gamma_min", "prediction_error", "tracking_error", "predictor_age")
        ] + controller.vrs("tau_recorded")
        self.vr_int = [controller.vr[n] for n in ("mode", "rank", "alarm")]
        self.vr_bool = [controller.vr["change_detected"]]

    def plant_outputs(self):
        """[y, tau_g, f, x_ee] of the plant (and tau_p of a parallel one): its state at the end of its last step."""
        return [self.plant.fmu.getReal(vr) for vr in self.plant_out]

    def feed_controller(self, plant_outputs, r):
        """The plant's y, tau_g, f (and tau_p) and the reference r into the controller's inputs."""
        for vr, k in zip(self.controller_in, self.fed_outputs):
            self.controller.fmu.setReal(vr, plant_outputs[k])
        self.controller.fmu.setReal(self.vr_r, list(np.asarray(r, float)))

    def torque(self):
        """The controller's tau_opt as a master reads it now."""
        return self.controller.fmu.getReal(self.vr_tau_c)

    def feed_plant(self, tau):
        self.plant.fmu.setReal(self.vr_tau_p, tau)

    def diagnostics(self):
        """The controller's diagnostic outputs (Real; mode, rank, alarm and change_detected as Integers) as a
        master reads them now."""
        flags = [int(b) for b in self.controller.fmu.getBoolean(self.vr_bool)]
        return self.controller.fmu.getReal(self.vr_diag), self.controller.fmu.getInteger(self.vr_int) + flags

    def gauss_seidel_exchange(self, r):
        """Plant outputs -> controller, r -> controller, then the controller's torque -> plant.
        Returns the plant outputs and the torque."""
        outputs = self.plant_outputs()
        self.feed_controller(outputs, r)
        tau = self.torque()
        self.feed_plant(tau)
        return outputs, tau

    def do_steps(self, t, h):
        """Both doStep(t, h), the controller first. Returns the controller's status (above
        fmi2Warning FMPy raises FMICallException) and whether the plant refused to continue (its
        state became non-finite: the loop diverged)."""
        status = self.controller.fmu.fmi2DoStep(self.controller.fmu.component, t, h, 1)
        try:
            self.plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except FMICallException:
            return status, True
        return status, False


def communication_points(duration, dt, times=None, steps=None):
    """(t_k, h_k) of every doStep, and the point where the last step ends.

    Without `times`: t_k = k dt and h_k = dt, k < round(duration / dt). With `times` (the
    communication points t_0 < ... < t_n of another master): h_k = `steps`[k] if given, else
    times[k+1] - times[k] (libcosim's arithmetic; Ecos passes its fixed step instead)."""
    if times is None:
        n = int(round(duration / dt))
        return [(k * dt, dt) for k in range(n)], n * dt
    times = [float(t) for t in times]
    steps = [b - a for a, b in zip(times, times[1:])] if steps is None else [float(h) for h in steps]
    if len(steps) != len(times) - 1:
        raise ValueError(f"{len(times)} communication points need {len(times) - 1} step sizes, got {len(steps)}")
    return list(zip(times[:-1], steps)), times[-1]


def cosimulate(duration, dt, controller_params=None, plant_params=None, reference=None,
               controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU, before_step=None, reference_lead=0.0,
               coupling="gauss_seidel", times=None, steps=None):
    """Run the closed loop for `duration` s at step `dt` (also the controller's sample time).

    `reference(t)` returns r = [x_r; xdot_r; xddot_r] (6,); default: hold the start position.
    `before_step(k, controller, plant)`, if given, runs before the k-th pair of doSteps (to
    switch debug logging, say). `reference_lead` (s): the controller is fed reference(t + lead)
    (its `reference_preview = lead` mode); the record keeps r = reference(t).
    `coupling`: "gauss_seidel" (at each t_k plant outputs -> controller, r(t_k) -> controller,
    controller tau_opt -> plant, then both doStep(t_k, h_k)) or "jacobi" (both doStep(t_k, h_k)
    first, then every output of both is read, then every input set for t_{k+1}: how libcosim and
    Ecos couple). Both start with the Gauss-Seidel exchange in initialization mode.
    `times`, `steps`: an explicit clock (communication_points), to reproduce another master's.
    Returns a dict of arrays, one row per communication point t_k before its step: t, y, x_ee, f
    (the plant at t_k), r = reference(t_k), tau (the torque the plant holds over [t_k, t_k+1)),
    the controller's diagnostics as the master reads them at t_k (gauss_seidel: after the
    exchange; jacobi: with the torque, after the step that ended at t_k or, at t_0, after
    exitInitializationMode), status (the controller's doStep from t_k); the controller's log
    messages, and plant_failure (None, or the time and the plant's messages when it refused a step).
    """
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling {coupling!r}: one of {COUPLINGS}")
    clock, t_end = communication_points(duration, dt, times, steps)
    cparams = {"sample_time": dt, **(controller_params or {})}
    controller = Slave(controller_path, "controller", cparams)
    try:
        plant = Slave(plant_path, "plant", plant_params or {})
    except BaseException:
        controller.close()
        raise
    try:
        for s in (controller, plant):
            s.fmu.enterInitializationMode()
        pair = _Pair(controller, plant)
        reference = reference or hold_reference(pair.plant_outputs()[3])

        def fed(t):
            return reference(t + reference_lead)

        points = [t for t, _ in clock] + [t_end]
        pair.gauss_seidel_exchange(fed(points[0]))
        for s in (controller, plant):
            s.fmu.exitInitializationMode()
        if coupling == "gauss_seidel":
            rec, plant_failure = _gauss_seidel(pair, clock, reference, fed, before_step)
        else:
            rec, plant_failure = _jacobi(pair, clock, points, reference, fed, before_step)
        out = _arrays(rec, pair.n, pair.l)
        out["messages"] = list(controller.messages)
        out["plant_failure"] = plant_failure
        return out
    finally:
        controller.close()
        plant.close()


def _record(rec, t, r, outputs, tau, diagnostics):
    """Append the row of communication point t."""
    y, _, f, x_ee = outputs[:4]
    for key, value in (("t", t), ("y", y), ("r", r), ("tau", tau), ("x_ee", x_ee), ("f", f),
                       ("diag", diagnostics[0]), ("mode_rank", diagnostics[1])):
        rec[key].append(value)


def _new_record():
    return {k: [] for k in ("t", "y", "r", "tau", "x_ee", "f", "diag", "mode_rank", "status")}


def _gauss_seidel(pair, clock, reference, fed, before_step):
    """At each t_k: the exchange (plant -> controller -> plant), then both doSteps."""
    rec = _new_record()
    for k, (t, h) in enumerate(clock):
        outputs, tau = pair.gauss_seidel_exchange(fed(t))
        _record(rec, t, np.asarray(reference(t), float), outputs, tau, pair.diagnostics())
        if before_step is not None:
            before_step(k, pair.controller, pair.plant)
        status, failed = pair.do_steps(t, h)
        rec["status"].append(status)
        if failed:
            return rec, (t, list(pair.plant.messages))
    return rec, None


def _jacobi(pair, clock, points, reference, fed, before_step):
    """At each t_k: both doSteps with the inputs set at t_k, then every output of both is read,
    then every input set for t_k+1 (`points`: t_0 .. t_n). The same transfer follows
    exitInitializationMode (as in libcosim and Ecos): the plant's outputs at t_0 then reflect
    the torque set in the exchange."""
    rec = _new_record()
    outputs, tau, diagnostics = _jacobi_transfer(pair, fed(points[0]))
    for k, ((t, h), t_next) in enumerate(zip(clock, points[1:])):
        _record(rec, t, np.asarray(reference(t), float), outputs, tau, diagnostics)
        if before_step is not None:
            before_step(k, pair.controller, pair.plant)
        status, failed = pair.do_steps(t, h)
        rec["status"].append(status)
        if failed:
            return rec, (t, list(pair.plant.messages))
        outputs, tau, diagnostics = _jacobi_transfer(pair, fed(t_next))
    return rec, None


def _jacobi_transfer(pair, r):
    """Read every output of both (plant outputs, torque, diagnostics), then set every input
    (the controller's from the plant's outputs and r, the plant's torque)."""
    outputs, tau, diagnostics = pair.plant_outputs(), pair.torque(), pair.diagnostics()
    pair.feed_controller(outputs, r)
    pair.feed_plant(tau)
    return outputs, tau, diagnostics


def _arrays(rec, n, l):
    """The record as arrays, the diagnostics split by name (n joints, l coordinates)."""
    out = {k: np.asarray(v) for k, v in rec.items()}
    d = out.pop("diag").reshape(-1, 3 * l + 3 * n + 6 + n)
    out["x"], out["y_pred"] = d[:, :3 * l], d[:, 3 * l:3 * l + 3 * n]
    k = 3 * l + 3 * n
    out["lambda"], out["gamma"], out["gamma_min"], out["prediction_error"] = d[:, k], d[:, k + 1], d[:, k + 2], d[:, k + 3]
    out["tracking_error"], out["predictor_age"] = d[:, k + 4], d[:, k + 5]
    out["tau_recorded"] = d[:, k + 6:]   # at t_k: the torque the controller recorded for [t_k-1, t_k)
    mr = out.pop("mode_rank").reshape(-1, 4)
    out["mode"], out["rank"], out["alarm"], out["change_detected"] = mr[:, 0], mr[:, 1], mr[:, 2], mr[:, 3]
    return out


def write_csv(path, run):
    """One row per communication point: time, q, qdot, qddot, x_ee, reference, torque, diagnostics."""
    cols = ["t"] + [f"q{j}" for j in (1, 2)] + [f"qdot{j}" for j in (1, 2)] + [f"qddot{j}" for j in (1, 2)] \
        + ["x_ee1", "x_ee2", "x_r1", "x_r2", "tau1", "tau2", "mode", "rank", "lambda", "gamma", "gamma_min",
           "prediction_error"]
    data = np.column_stack([run["t"], run["y"], run["x_ee"], run["r"][:, :2], run["tau"], run["mode"], run["rank"],
                            run["lambda"], run["gamma"], run["gamma_min"], run["prediction_error"]])
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
