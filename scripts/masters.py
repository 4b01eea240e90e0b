"""The closed loop of scripts/cosim.py in two other co-simulation masters: libcosim
(libcosimpy 0.0.6, libcosim 0.11.2) and Ecos (ecospy 0.7.2).

Both couple Jacobi-style: every FMU does its step with the inputs it holds, then the outputs
are read and moved along the connections (cosim.cosimulate(coupling="jacobi") does the same in
FMPy). The connections: plant y[1..6], tau_g[1..2], f[1..2] -> the controller's inputs of the
same names, controller tau_opt[1..2] -> plant tau[1..2]. Parameters go in as initial values.
The reference r(t_k) is set before the step from t_k (libcosim: an override manipulator; Ecos:
its set_real), so that the controller holds r(t_k) over that step, as in cosim.py.

Neither master handles FMI 2.0 Enumerations (libcosim logs "Enumeration variable type not
supported", Ecos drops them from its model description): an Enumeration parameter is set
through its Integer twin `<name>_code` when the model has one, and is
refused otherwise rather than silently lost.

run_libcosim and run_ecos return the record of cosim.cosimulate: one row per communication
point t_k (the master's own clock) before its step: t, y, x_ee, f (the plant at t_k),
r = reference(t_k), tau (the torque the plant held over [t_k, t_k+1), read back from the
plant's input), the controller's diagnostics as the master reads them at t_k, plus `failure`
(None, or the time and the master's message when a step failed: libcosim stops there; Ecos
passes no status on, so its runs never fail), plant_failure (the same when the plant failed)
and the messages the master printed. What each master does per step and on errors:
docs/masters.md.
"""
import contextlib
import ctypes
import os
import sys
import tempfile
from pathlib import Path

import fmpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cosim  # noqa: E402
from cosim import CONTROLLER_FMU, PLANT_FMU, Slave, hold_reference  # noqa: E402

PLANT_TO_CONTROLLER = (("y", 6), ("tau_g", 2), ("f", 2))
TORQUE = ("tau_opt", "tau", 2)      # controller output -> plant input, n
DIAG_REAL = [("x", 6), ("y_pred", 6), ("lambda", 0), ("gamma", 0), ("gamma_min", 0), ("prediction_error", 0),
             ("tracking_error", 0), ("tau_recorded", 2)]
DIAG_INT = ("mode", "rank", "alarm")


def vector(name, n):
    """The names of the elements of a vector variable (n = 0: a scalar)."""
    return [f"{name}[{k}]" for k in range(1, n + 1)] if n else [name]


def connections():
    """(source instance, source variable, sink instance, sink variable) of the closed loop."""
    out = [("plant", v, "controller", v) for name, n in PLANT_TO_CONTROLLER for v in vector(name, n)]
    out += [("controller", f"{TORQUE[0]}[{k}]", "plant", f"{TORQUE[1]}[{k}]") for k in range(1, TORQUE[2] + 1)]
    return out


def model_variables(path):
    """{name: (value reference, type)} of an FMU's model description."""
    md = fmpy.read_model_description(str(path))
    return {v.name: (v.valueReference, v.type) for v in md.modelVariables}


def initial_values(variables, params):
    """[(name, value reference, type, value)] of `params` as a master without Enumerations sets
    them: an Enumeration through its Integer twin `<name>_code`.

    Raises ValueError for an unknown name, and for an Enumeration without such a twin (libcosim
    and Ecos would drop it and run with its default)."""
    out = []
    for name, value in params.items():
        if name not in variables:
            raise ValueError(f"{name}: no such variable")
        vr, ty = variables[name]
        if ty == "Enumeration":
            twin = f"{name}_code"
            if variables.get(twin, (None, None))[1] != "Integer":
                raise ValueError(f"{name} is an Enumeration, which libcosim and Ecos ignore, and the model has no "
                                 f"Integer twin {twin}")
            name, (vr, ty) = twin, variables[twin]
        out.append((name, vr, ty, {"Real": float, "Integer": int, "Boolean": bool}[ty](value)))
    return out


def start_position(plant_path, plant_params):
    """The plant's end-effector position at t = 0 (the default reference holds it)."""
    plant = Slave(plant_path, "plant-start", plant_params or {})
    try:
        plant.fmu.enterInitializationMode()
        plant.fmu.exitInitializationMode()
        return np.asarray(plant.fmu.getReal(plant.vrs("x_ee", 2)))
    finally:
        plant.close()


@contextlib.contextmanager
def captured_stdout():
    """Capture what native code writes to file descriptor 1 (libcosim's log, FMU messages
    included, and Ecos's own log); yields a list that holds the lines once the block ends."""
    lines = []
    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield lines
        finally:
            libc.fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


def _setup(dt, controller_params, plant_params, reference, controller_path, plant_path):
    """What both harnesses need: the variables of both FMUs, the initial values per instance
    (r(0) among the controller's) and the reference (default: hold the start position)."""
    cparams = {"sample_time": dt, **(controller_params or {})}
    variables = {"controller": model_variables(controller_path), "plant": model_variables(plant_path)}
    reference = reference or hold_reference(start_position(plant_path, plant_params))
    r0 = dict(zip(vector("r", 6), np.asarray(reference(0.0), float)))
    values = {"controller": initial_values(variables["controller"], {**cparams, **r0}),
              "plant": initial_values(variables["plant"], plant_params or {})}
    return variables, values, reference


def _record(samples, n_rows, reference, torque_read_after_step):
    """Rows 0..n_rows-1 from per-variable samples at communication points 0..n_rows
    (`samples[(instance, name)]`, `samples["t"]`): the plant's state and the controller's
    outputs at t_k; tau = the plant's input read back: in the sample after the step from t_k
    if the master moves the new torque into the plant only at the next step (libcosim), else
    in the sample at t_k (Ecos sets it right after the step)."""
    def col(instance, names, rows):
        return np.column_stack([samples[(instance, v)][rows] for v in names])

    now = slice(0, n_rows)
    held = slice(1, n_rows + 1) if torque_read_after_step else now
    t = np.asarray(samples["t"][:n_rows], float)
    out = dict(t=t, y=col("plant", vector("y", 6), now), x_ee=col("plant", vector("x_ee", 2), now),
               f=col("plant", vector("f", 2), now), tau=col("plant", vector("tau", 2), held),
               r=np.array([np.asarray(reference(tk), float) for tk in t]).reshape(-1, 6))
    for name, n in DIAG_REAL:
        c = col("controller", vector(name, n), now)
        out[name] = c if n else c[:, 0]
    for name in DIAG_INT:
        out[name] = col("controller", [name], now)[:, 0].astype(int)
    return out


def observed():
    """(instance, variable, type) of everything a harness records."""
    out = [("plant", v, "Real") for name, n in (("y", 6), ("x_ee", 2), ("f", 2), ("tau", 2)) for v in vector(name, n)]
    out += [("controller", v, "Real") for name, n in DIAG_REAL for v in vector(name, n)]
    out += [("controller", name, "Integer") for name in DIAG_INT]
    return out


# ---------------------------------------------------------------- libcosim
def libcosim_times(n, dt):
    """libcosim's communication points: integer nanoseconds k * round(dt / 1 ns), converted to
    double seconds (ns / 1e9); the step size it passes is t_k+1 - t_k in double."""
    step = int(round(dt * 1e9))
    return [k * step / 1e9 for k in range(n + 1)]


def _libcosim_samples(observer, slave, vr, ty, count):
    """All samples of one variable from a time-series observer: (values, step numbers, times in ns).
    (libcosimpy's time_series_*_samples drops the last sample when step 0 is among them.)"""
    from libcosimpy._internal import libcosimc, wrap_function
    from libcosimpy.CosimObserver import CosimObserver
    c_type = ctypes.c_double if ty == "Real" else ctypes.c_int
    func = wrap_function(libcosimc(), "cosim_observer_slave_get_real_samples" if ty == "Real"
                         else "cosim_observer_slave_get_integer_samples", restype=ctypes.c_int64,
                         argtypes=[ctypes.POINTER(CosimObserver), ctypes.c_int, ctypes.c_uint32, ctypes.c_int64,
                                   ctypes.c_size_t, c_type * count, ctypes.c_int64 * count, ctypes.c_int64 * count])
    values, steps, times = (c_type * count)(), (ctypes.c_int64 * count)(), (ctypes.c_int64 * count)()
    got = func(observer.ptr(), slave, vr, 0, count, values, steps, times)
    if got < 0:
        raise RuntimeError(f"libcosim: no samples of value reference {vr} of slave {slave}")
    return np.asarray(values[:got]), np.asarray(steps[:got]), np.asarray(times[:got])


def _libcosim_initial(execution, index, name, vr, ty, value):
    """Set one initial value; libcosim refuses an unknown variable here (a value the FMU refuses
    only shows at initialization, where libcosim aborts the process: docs/masters.md)."""
    setter = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
              "Boolean": execution.boolean_initial_value}[ty]
    if not setter(index, vr, value):
        from libcosimpy._internal import get_last_error_message
        raise ValueError(f"libcosim refused the initial value {name} = {value}: {get_last_error_message()}")


def run_libcosim(duration, dt, controller_params=None, plant_params=None, reference=None,
                 controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU):
    """The closed loop in libcosim's fixed-step algorithm at step dt (also the sample time),
    stepped one step at a time with the reference set through an override manipulator.
    Returns the record described in the module docstring.

    libcosim logs to stdout, by default at every level; it instantiates the FMUs with
    loggingOn, which turns on all their debug categories (the controller's window dumps: some
    25 MB of log per 12 s at 10 ms). The harness sets libcosim's output level to warning (for
    the whole process: libcosim has one logger) and captures what it prints; the FMU messages
    among it (warnings and errors) are the record's messages."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    variables, values, reference = _setup(dt, controller_params, plant_params, reference, controller_path, plant_path)
    n = int(round(duration / dt))
    log_output_level(CosimLogLevel.WARNING)
    with captured_stdout() as printed:
        samples, completed, failure = _libcosim_loop(variables, values, reference, n, dt, controller_path, plant_path)
    rec = _record(samples, completed, reference, torque_read_after_step=True)
    rec.update(failure=failure, messages=[ln for ln in printed if "FMI status=" in ln],
               plant_failure=failure if failure and "plant: " in failure[1] else None)
    return rec


def _libcosim_loop(variables, values, reference, n, dt, controller_path, plant_path):
    """Run up to n steps; returns the samples of observed(), the number of completed steps and
    the failure (None, or the time and libcosim's message)."""
    from libcosimpy._internal import get_last_error_message

    execution, index, observer, override = _libcosim_execution(variables, values, n, dt, controller_path, plant_path)
    vr_r = [variables["controller"][v][0] for v in vector("r", 6)]
    failure, completed = None, 0
    for _ in range(n):
        t = execution.status().current_time / 1e9
        override.slave_real_values(index["controller"], vr_r, list(np.asarray(reference(t), float)))
        if not execution.step():
            failure = (t, get_last_error_message())
            break
        completed += 1
    samples = {}
    for inst, var, ty in observed():
        vals, _, times = _libcosim_samples(observer, index[inst], variables[inst][var][0], ty, n + 1)
        samples[(inst, var)], samples["t"] = vals, times / 1e9
    del execution   # terminates and frees the instances while their log is still captured
    return samples, completed, failure


def _libcosim_execution(variables, values, n, dt, controller_path, plant_path):
    """The execution at step dt with both FMUs connected and their initial values, a
    time-series observer of observed() for n steps and an override manipulator; returns them
    and the slave index of each instance."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message

    execution = CosimExecution.from_step_size(int(round(dt * 1e9)))
    index = {name: execution.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name=name))
             for name, path in (("controller", controller_path), ("plant", plant_path))}
    for src, out_name, dst, in_name in connections():
        if execution.connect_real_variables(index[src], variables[src][out_name][0], index[dst],
                                            variables[dst][in_name][0]) != 0:
            raise RuntimeError(f"libcosim: cannot connect {src}.{out_name} -> {dst}.{in_name}: {get_last_error_message()}")
    for name, items in values.items():
        for item in items:
            _libcosim_initial(execution, index[name], *item)
    observer = CosimObserver.create_time_series(buffer_size=n + 1)
    execution.add_observer(observer)
    kinds = {"Real": CosimVariableType.REAL, "Integer": CosimVariableType.INTEGER}
    for inst, var, ty in observed():
        observer.start_time_series(index[inst], variables[inst][var][0], kinds[ty])
    override = CosimManipulator.create_override()
    execution.add_manipulator(override)
    return execution, index, observer, override


# ---------------------------------------------------------------- Ecos
def ecos_times(n, dt):
    """Ecos's communication points: t_k+1 = t_k + dt accumulated in double from 0; every step
    size it passes is dt itself."""
    times = [0.0]
    for _ in range(n):
        times.append(times[-1] + dt)
    return times


def run_ecos(duration, dt, controller_params=None, plant_params=None, reference=None,
             controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU):
    """The closed loop in Ecos's fixed-step algorithm at step dt (also the sample time), stepped
    one step at a time with the reference set through its set_real before each step.
    Returns the record described in the module docstring."""
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    variables, values, reference = _setup(dt, controller_params, plant_params, reference, controller_path, plant_path)
    n = int(round(duration / dt))
    structure = EcosSimulationStructure()
    structure.add_model("controller", str(controller_path))
    structure.add_model("plant", str(plant_path))
    for src, out_name, dst, in_name in connections():
        structure.make_real_connection(f"{src}::{out_name}", f"{dst}::{in_name}")
    structure.add_parameter_set("initialValues", {f"{inst}::{name}": value for inst, items in values.items()
                                                  for name, _, _, value in items})
    sim = EcosSimulation(structure=structure, step_size=dt)
    getters = {"Real": sim.get_real, "Integer": sim.get_integer}
    rows = {(inst, var): [] for inst, var, _ in observed()}
    rows["t"] = []
    failure = None
    with captured_stdout() as printed:
        if not sim.init(parameter_set="initialValues"):
            failure = (0.0, EcosLib.get_last_error())
        for k in range(n + 1):
            if failure:
                break
            t = sim.get_time()
            rows["t"].append(t)
            for inst, var, ty in observed():
                rows[(inst, var)].append(getters[ty](f"{inst}::{var}"))
            if k == n:
                break
            for name, value in zip(vector("r", 6), np.asarray(reference(t), float)):
                sim.set_real(f"controller::{name}", float(value))
            sim.step()
        sim.terminate()
        sim.free()
    completed = max(len(rows["t"]) - 1, 0)
    rec = _record({key: np.asarray(v) for key, v in rows.items()}, completed, reference, torque_read_after_step=False)
    rec.update(failure=failure, messages=printed, plant_failure=None)
    return rec


# ---------------------------------------------------------------- all four
MASTERS = ("fmpy_gauss_seidel", "fmpy_jacobi", "libcosim", "ecos")


def master_clock(master, n, dt):
    """(times, steps) of n steps of `master`, as cosim.cosimulate's explicit clock takes them
    (None, None: FMPy's own, t_k = k dt with steps dt)."""
    if master == "libcosim":
        return libcosim_times(n, dt), None
    if master == "ecos":
        return ecos_times(n, dt), [dt] * n
    return None, None


def run(master, duration, dt, **kwargs):
    """The closed loop in one of MASTERS; keyword arguments as run_libcosim's, and for the
    FMPy loops also cosim.cosimulate's (times, steps: another master's clock)."""
    if master.startswith("fmpy_"):
        return cosim.cosimulate(duration, dt, coupling=master[len("fmpy_"):], **kwargs)
    return {"libcosim": run_libcosim, "ecos": run_ecos}[master](duration, dt, **kwargs)
