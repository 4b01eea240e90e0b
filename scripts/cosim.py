"""Co-simulation harness: the controller FMU MfoscPlanar2R coupled to the plant FMU
Planar2RArm in a fixed-step loop, driven through FMPy's FMI 2.0 API.

At every communication point t_k (step dt = the controller's sample time):
  plant outputs y, tau_g, f  ->  controller inputs;  reference r(t_k) -> controller;
  controller output tau_opt  ->  plant input tau;    then both doStep(t_k, dt).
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

FMI_WARNING = 1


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


class Slave:
    """One FMU instance with variables by name; parameters are set before initialization."""

    def __init__(self, path, name, params=None, logger=None):
        path = str(path)
        if not Path(path).is_file():
            raise FileNotFoundError(f"{path} is missing: build the FMUs with `cargo run -p fmu-build`")
        self.md = fmpy.read_model_description(path)
        self.dir = fmpy.extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.messages = []
        if name in _SINKS:
            raise ValueError(f"an instance named {name!r} exists already (messages are routed by name)")
        _SINKS[name] = logger or self.messages.append
        self.name = name
        self.fmu.instantiate(callbacks=_shared_callbacks())
        self.fmu.setupExperiment(startTime=0.0)
        self.set(params or {})

    def set(self, values):
        for name, value in values.items():
            vr, ty = self.vr[name], self.types[name]
            if ty == "Real":
                self.fmu.setReal([vr], [float(value)])
            elif ty in ("Integer", "Enumeration"):
                self.fmu.setInteger([vr], [int(value)])
            elif ty == "Boolean":
                self.fmu.setBoolean([vr], [bool(value)])
            else:
                raise TypeError(f"{name}: type {ty}")

    def vrs(self, name, n):
        return [self.vr[f"{name}[{k}]"] for k in range(1, n + 1)]

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        _SINKS.pop(self.name, None)
        shutil.rmtree(self.dir, ignore_errors=True)


def hold_reference(x0):
    """The reference that stays at the starting position x0 (2,)."""
    r = np.concatenate([np.asarray(x0, float), np.zeros(4)])
    return lambda t: r


def cosimulate(duration, dt, controller_params=None, plant_params=None, reference=None,
               controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU, before_step=None, reference_lead=0.0):
    """Run the closed loop for `duration` s at step `dt` (also the controller's sample time).

    `reference(t)` returns r = [x_r; xdot_r; xddot_r] (6,); default: hold the start position.
    `before_step(k, controller, plant)`, if given, runs before the k-th pair of doSteps (to
    switch debug logging, say). `reference_lead` (s): the controller is fed reference(t + lead)
    (its `reference_preview = lead` mode); the record keeps r = reference(t).
    Returns a dict of arrays, one row per communication point t_k (before the step), and the
    controller's log messages.
    """
    cparams = {"sample_time": dt, **(controller_params or {})}
    controller = Slave(controller_path, "controller", cparams)
    plant = Slave(plant_path, "plant", plant_params or {})
    try:
        for s in (controller, plant):
            s.fmu.enterInitializationMode()
        vr_y_p, vr_y_c = plant.vrs("y", 6), controller.vrs("y", 6)
        vr_taug_p, vr_taug_c = plant.vrs("tau_g", 2), controller.vrs("tau_g", 2)
        vr_f_p, vr_f_c = plant.vrs("f", 2), controller.vrs("f", 2)
        vr_r = controller.vrs("r", 6)
        vr_tau_c, vr_tau_p = controller.vrs("tau_opt", 2), plant.vrs("tau", 2)
        vr_xee = plant.vrs("x_ee", 2)
        vr_diag = controller.vrs("x", 6) + controller.vrs("y_pred", 6) + [
            controller.vr[n] for n in ("lambda", "gamma", "gamma_min", "prediction_error", "tracking_error")]
        vr_int = [controller.vr["mode"], controller.vr["rank"], controller.vr["alarm"]]

        x0 = plant.fmu.getReal(vr_xee)
        reference = reference or hold_reference(x0)

        def exchange(t):
            y = plant.fmu.getReal(vr_y_p)
            controller.fmu.setReal(vr_y_c, y)
            controller.fmu.setReal(vr_taug_c, plant.fmu.getReal(vr_taug_p))
            controller.fmu.setReal(vr_f_c, plant.fmu.getReal(vr_f_p))
            r = np.asarray(reference(t), float)
            controller.fmu.setReal(vr_r, list(np.asarray(reference(t + reference_lead), float)))
            tau = controller.fmu.getReal(vr_tau_c)
            plant.fmu.setReal(vr_tau_p, tau)
            return y, r, tau

        exchange(0.0)
        for s in (controller, plant):
            s.fmu.exitInitializationMode()

        n = int(round(duration / dt))
        rec = {k: [] for k in ("t", "y", "r", "tau", "x_ee", "f", "diag", "mode_rank", "status")}
        plant_failure = None
        for k in range(n):
            t = k * dt
            y, r, tau = exchange(t)
            rec["t"].append(t)
            rec["y"].append(y)
            rec["r"].append(r)
            rec["tau"].append(tau)
            rec["x_ee"].append(plant.fmu.getReal(vr_xee))
            rec["f"].append(plant.fmu.getReal(vr_f_p))
            rec["diag"].append(controller.fmu.getReal(vr_diag))
            rec["mode_rank"].append(controller.fmu.getInteger(vr_int))
            if before_step is not None:
                before_step(k, controller, plant)
            status = controller.fmu.fmi2DoStep(controller.fmu.component, t, dt, 1)
            if status > FMI_WARNING:
                raise RuntimeError(f"controller doStep at t = {t} returned {status}: {controller.messages[-3:]}")
            rec["status"].append(status)
            try:
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            except FMICallException:
                # The plant refuses to continue (its state became non-finite): the loop diverged.
                plant_failure = (t, list(plant.messages))
                break
        out = {k: np.asarray(v) for k, v in rec.items()}
        d = out.pop("diag")
        out["x"], out["y_pred"] = d[:, :6], d[:, 6:12]
        out["lambda"], out["gamma"], out["gamma_min"], out["prediction_error"] = d[:, 12], d[:, 13], d[:, 14], d[:, 15]
        out["tracking_error"] = d[:, 16]
        mr = out.pop("mode_rank")
        out["mode"], out["rank"], out["alarm"] = mr[:, 0], mr[:, 1], mr[:, 2]
        out["messages"] = list(controller.messages)
        out["plant_failure"] = plant_failure
        return out
    finally:
        controller.close()
        plant.close()


def write_csv(path, run):
    """One row per communication point: time, q, qdot, qddot, x_ee, reference, torque, diagnostics."""
    cols = ["t"] + [f"q{j}" for j in (1, 2)] + [f"qdot{j}" for j in (1, 2)] + [f"qddot{j}" for j in (1, 2)] \
        + ["x_ee1", "x_ee2", "x_r1", "x_r2", "tau1", "tau2", "mode", "rank", "lambda", "gamma", "gamma_min",
           "prediction_error"]
    data = np.column_stack([run["t"], run["y"], run["x_ee"], run["r"][:, :2], run["tau"], run["mode"], run["rank"],
                            run["lambda"], run["gamma"], run["gamma_min"], run["prediction_error"]])
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
