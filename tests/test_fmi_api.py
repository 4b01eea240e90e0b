"""The FMI 2.0 Co-Simulation API of both FMUs (MfoscPlanar2R and Planar2RArm), function by
function, including the error paths.

Every call goes through the raw ctypes prototypes of `fmi_ctypes` (the shared library loaded
from `<unzipdir>/binaries/linux64/`), so that each test sees the exact fmi2Status and can pass
NULL pointers; one test drives the same binary through FMPy's `FMU2Slave` as a cross-check.
The logger callback records every message: each error-path test asserts the status, the logged
message (a substring naming the function and the reason) and that the instance stays usable.

Tests marked `fmu_bug` are expected failures (strict xfail) that document a defect of the FMU
found by this suite; the reason names it. When the FMU is fixed they XPASS, which fails the
run until the marker is removed. Calls that crash the process run in a subprocess.
"""
import ctypes
import json
import math
import re
import struct
import subprocess
import sys
import textwrap
from ctypes import byref, c_double, c_int, c_size_t, c_void_p
from pathlib import Path

import pytest

from fmi_ctypes import (
    CO_SIMULATION, DO_STEP_STATUS, ERROR, FATAL, FMI2_FUNCTIONS, LAST_SUCCESSFUL_TIME, MODEL_EXCHANGE,
    OK, PENDING_STATUS, TERMINATED, WARNING, CallbackFunctions, Instance, Library, Logger, bits, fmi2FMUstate,
    vr_array,
)

TESTS = Path(__file__).resolve().parent


def fmu_bug(reason):
    """An FMU defect found by this suite: the test states the correct behaviour and fails today."""
    return pytest.mark.xfail(strict=True, reason="FMU BUG: " + reason)


# ---------------------------------------------------------------------------------------------
# Fixtures
# ---------------------------------------------------------------------------------------------

# What the generic tests need to know about each model.
SPEC = {
    "controller": dict(
        id="MfoscPlanar2R", h=0.01, input="y[1]", output="tau_opt[1]", fixed="link_length[1]",
        int_param="horizon", int_bad=0, int_range="[1, 100]", bool_param="joint_hold", bool_start=1,
        int_output="mode", reset_real=("sample_time", 0.001, 0.01), reset_int=("excitation_seed", 5, 1),
        outputs_init=["tau_opt[1]", "tau_opt[2]", "x[1]", "x[2]"],
    ),
    "plant": dict(
        id="Planar2RArm", h=0.001, input="tau[1]", output="y[1]", fixed="link_length[1]",
        int_param="noise_seed", int_bad=-1, int_range="[0, inf]", bool_param="wall_enabled", bool_start=0,
        int_output=None, reset_real=("q_start[1]", 0.1, 0.7), reset_int=("noise_seed", 9, 1),
        outputs_init=["y[1]", "y[2]", "x_ee[1]", "x_ee[2]"],
    ),
}


@pytest.fixture(scope="module")
def libs(controller_fmu, plant_fmu):
    return {
        "controller": Library(controller_fmu.dir, controller_fmu.md),
        "plant": Library(plant_fmu.dir, plant_fmu.md),
    }


@pytest.fixture(scope="module")
def ctl(libs):
    return libs["controller"]


@pytest.fixture(scope="module")
def plant(libs):
    return libs["plant"]


@pytest.fixture(params=["controller", "plant"])
def model(request, libs):
    """(library, spec) of each FMU in turn."""
    return libs[request.param], SPEC[request.param]


@pytest.fixture
def new():
    """Factory of instances, all freed at teardown: new(lib, name="x", **Instance kwargs)."""
    made = []

    def make(lib, name="inst", **kw):
        inst = Instance(lib, name, **kw)
        made.append(inst)
        return inst

    yield make
    for inst in made:
        inst.free()


def expect_error(inst, thunk, *parts, status=ERROR):
    """Call `thunk`; assert it returns `status` and logs exactly one message of that status
    (category logStatusError/logStatusFatal) containing every string of `parts`."""
    inst.clear_log()
    result = thunk()
    s = result[0] if isinstance(result, tuple) else result
    assert s == status, (s, [m.message for m in inst.log])
    errors = [m for m in inst.log if m.status >= ERROR]
    assert len(errors) == 1, [m.message for m in inst.log]
    m = errors[0]
    assert m.status == status
    assert m.category == {ERROR: "logStatusError", FATAL: "logStatusFatal"}[status]
    assert m.fmt == b"%s"
    assert m.instance_name == inst.name.encode()
    for p in parts:
        assert p in m.message, (p, m.message)
    return m.message


def initialized(new, lib, name="inst", start=0.0, **params):
    inst = new(lib, name)
    assert inst.c
    inst.initialize(start=start, **params)
    return inst


def in_state(new, lib, spec, state, name="inst"):
    """A fresh instance driven into `state`."""
    inst = new(lib, name)
    if state == "instantiated":
        return inst
    assert inst.setup() == OK
    if state == "error":
        # A failed computation moves to the error state: here the first outputs overflow
        # (an impossible parameter is refused and leaves the state as it was).
        assert inst.enter_init() == OK
        inst.set(real=dict.fromkeys(["y[3]", "y[4]"] if spec["id"] == "MfoscPlanar2R" else ["tau[1]", "tau[2]"], 1e308))
        assert inst.exit_init() == ERROR
        return inst
    assert inst.enter_init() == OK
    if state == "initializationMode":
        return inst
    assert inst.exit_init() == OK
    assert inst.do_step(0.0, spec["h"]) == OK
    if state == "stepComplete":
        return inst
    assert inst.terminate() == OK
    assert state == "terminated"
    return inst


def assert_usable(inst, spec, state_after_error="instantiated"):
    """The instance still follows the normal lifecycle from the state it is in."""
    if state_after_error == "instantiated":
        assert inst.setup() == OK, inst.log
        assert inst.enter_init() == OK, inst.log
        state_after_error = "initializationMode"
    if state_after_error == "initializationMode":
        assert inst.exit_init() == OK, inst.log
        state_after_error = "stepComplete"
    s, t = inst.real_status()
    assert s == OK
    assert inst.do_step(t, spec["h"]) == OK, inst.log
    assert inst.real_status() == (OK, t + spec["h"])


# ---------------------------------------------------------------------------------------------
# Deterministic input trajectories
# ---------------------------------------------------------------------------------------------

def y_of(t, q0=(0.7, 1.5), a=(0.1, 0.08), w=(2 * math.pi, 3.0)):
    """[q; qdot; qddot] of q = q0 + a sin(w t)."""
    q = [q0[j] + a[j] * math.sin(w[j] * t) for j in range(2)]
    qd = [a[j] * w[j] * math.cos(w[j] * t) for j in range(2)]
    qdd = [-a[j] * w[j] ** 2 * math.sin(w[j] * t) for j in range(2)]
    return q + qd + qdd


def tau_of(k):
    return [2.0 * math.sin(0.01 * k), 1.0 * math.cos(0.013 * k) - 0.5]


Y = [f"y[{i}]" for i in range(1, 7)]
CTL_REAL_OUT = ["tau_opt[1]", "tau_opt[2]", "lambda", "gamma", "gamma_min", *[f"y_pred[{i}]" for i in range(1, 7)],
                *[f"x[{i}]" for i in range(1, 7)], "prediction_error"]
CTL_INT_OUT = ["mode", "rank"]
PLANT_OUT = [*Y, "x_ee[1]", "x_ee[2]", "tau_g[1]", "tau_g[2]", "f[1]", "f[2]", "energy"]


def controller_steps(inst, k0, k1, h):
    """Steps k0..k1-1 with y = y_of(k h): set the inputs, read the outputs, step. Returns the
    exact bytes of every output read."""
    out = []
    ry, rr, ri = inst.vrs(*Y), inst.vrs(*CTL_REAL_OUT), inst.vrs(*CTL_INT_OUT)
    for k in range(k0, k1):
        assert inst.set_real(ry, y_of(k * h)) == OK
        s, r = inst.get_real(rr)
        assert s == OK
        s2, i = inst.get_integer(ri)
        assert s2 == OK
        out.append(bits(r) + struct.pack("<2i", *i))
        assert inst.do_step(k * h, h) == OK, inst.log
    return out


def plant_steps(inst, k0, k1, h):
    out = []
    rt, ro = inst.vrs("tau[1]", "tau[2]"), inst.vrs(*PLANT_OUT)
    for k in range(k0, k1):
        assert inst.set_real(rt, tau_of(k)) == OK
        assert inst.do_step(k * h, h) == OK, inst.log
        s, r = inst.get_real(ro)
        assert s == OK
        out.append(bits(r))
    return out


RUNS = {
    # model: (parameters, step size, runner)
    "controller": (dict(real={"sample_time": 0.001}), 0.001, controller_steps),
    "plant": (dict(real={"noise_std_q": 1e-3, "noise_std_qdot": 1e-2, "noise_std_qddot": 0.1, "encoder_resolution": 1e-4}),
              0.001, plant_steps),
    # the last y taken is part of the state when the controller differences q
    "controller_differenced": (dict(real={"sample_time": 0.001},
                                    boolean={"differenced_velocity": True, "differenced_acceleration": True}),
                               0.001, controller_steps),
    # ... and the last difference_span y's
    "controller_span": (dict(real={"sample_time": 0.001}, integer={"difference_span": 7},
                             boolean={"differenced_velocity": True, "differenced_acceleration": True}),
                        0.001, controller_steps),
}


# ---------------------------------------------------------------------------------------------
# Platform, version, exports
# ---------------------------------------------------------------------------------------------

def test_types_platform_and_version(model):
    lib, _ = model
    assert lib.fmi2GetTypesPlatform() == b"default"
    assert lib.fmi2GetVersion() == b"2.0"


def test_all_34_functions_are_exported_and_the_description_matches_the_binary(model):
    lib, spec = model
    for name in FMI2_FUNCTIONS:
        assert hasattr(lib.dll, name)
    assert lib.model_identifier == spec["id"]
    xml = (Path(lib.dir) / "modelDescription.xml").read_bytes()
    assert lib.dll.mfosc_model_description() == xml
    assert f'guid="{lib.guid}"'.encode() in xml


# ---------------------------------------------------------------------------------------------
# fmi2Instantiate / fmi2FreeInstance
# ---------------------------------------------------------------------------------------------

def test_instantiate_logs_through_the_callback_with_environment_and_format(model, new):
    lib, spec = model
    env = 0xC0FFEE
    inst = new(lib, "logged", logging_on=True, environment=env)
    assert inst.c
    [m] = inst.log
    assert (m.status, m.category, m.fmt, m.env) == (OK, "logEvents", b"%s", env)
    assert m.instance_name == b"logged"
    assert m.message == f"instantiated {spec['id']}"


def test_instantiate_without_logging_sends_no_ok_messages(model, new):
    lib, spec = model
    inst = new(lib, "quiet", logging_on=False)
    assert inst.c
    inst.initialize()
    assert inst.do_step(0.0, spec["h"]) == OK
    assert inst.terminate() == OK
    assert inst.log == []


def test_instantiate_wrong_guid_returns_null_and_logs(model, new):
    lib, _ = model
    inst = new(lib, "g", guid="{00000000-0000-0000-0000-000000000000}")
    assert inst.c is None
    [m] = inst.log
    assert (m.status, m.category, m.instance_name) == (ERROR, "logStatusError", b"g")
    assert "fmi2Instantiate: GUID" in m.message and "does not match this binary's " + lib.guid in m.message


def test_instantiate_null_guid_returns_null(model):
    lib, _ = model
    logger = Logger()
    cb = logger.callbacks()
    c = lib.fmi2Instantiate(b"g", CO_SIMULATION, None, None, byref(cb), 0, 0)
    assert c is None
    assert [m.status for m in logger.messages] == [ERROR]
    assert "GUID None does not match" in logger.messages[0].message


@pytest.mark.parametrize("fmu_type", [MODEL_EXCHANGE, 2, -1])
def test_instantiate_other_than_cosimulation_returns_null(model, new, fmu_type):
    lib, spec = model
    inst = new(lib, "me", fmu_type=fmu_type)
    assert inst.c is None
    [m] = inst.log
    assert m.status == ERROR
    # fmi2Type is a C enum, read as unsigned by the binary: -1 is reported as 4294967295.
    assert f"{spec['id']} supports Co-Simulation only (fmuType = {fmu_type})" in m.message


def test_instantiate_null_callbacks_returns_null(model):
    lib, _ = model
    assert lib.fmi2Instantiate(b"x", CO_SIMULATION, lib.guid.encode(), None, None, 0, 1) is None


def test_instantiate_with_null_logger_works_silently(model):
    lib, spec = model
    cb = CallbackFunctions()  # every callback NULL
    c = lib.fmi2Instantiate(b"x", CO_SIMULATION, lib.guid.encode(), None, byref(cb), 0, 1)
    assert c
    try:
        assert lib.fmi2DoStep(c, 0.0, spec["h"], 0) == ERROR  # logs into nothing, no crash
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert lib.fmi2EnterInitializationMode(c) == OK
        assert lib.fmi2ExitInitializationMode(c) == OK
        assert lib.fmi2DoStep(c, 0.0, spec["h"], 0) == OK
    finally:
        lib.fmi2FreeInstance(c)


@pytest.mark.parametrize("name, reason", [(None, "instanceName is NULL"), ("", "instanceName is empty")])
def test_instantiate_null_or_empty_name_returns_null(model, new, name, reason):
    lib, _ = model
    inst = new(lib, name)
    assert inst.c is None
    [m] = inst.log
    assert m.status == ERROR and f"fmi2Instantiate: {reason}" in m.message


def test_instantiate_non_utf8_name_returns_null(model):
    lib, _ = model
    logger = Logger()
    cb = logger.callbacks()
    assert lib.fmi2Instantiate(b"\xff\xfe", CO_SIMULATION, lib.guid.encode(), None, byref(cb), 0, 0) is None
    [m] = logger.messages
    assert m.status == ERROR and "fmi2Instantiate: instanceName is NULL or not UTF-8" in m.message


def test_hash_in_messages_is_escaped(model, new):
    """'#' starts a value-reference escape in FMI log messages: the FMU sends it as '##'."""
    lib, _ = model
    inst = new(lib, "hash")
    expect_error(inst, lambda: inst.set_debug_logging(True, ["a#b"]), 'unknown log category "a#b"')
    assert b'unknown log category "a##b"' in inst.log[-1].raw


def test_resource_location_may_be_null(model):
    lib, _ = model
    logger = Logger()
    cb = logger.callbacks()
    c = lib.fmi2Instantiate(b"r", CO_SIMULATION, lib.guid.encode(), None, byref(cb), 1, 0)
    assert c
    lib.fmi2FreeInstance(c)


def test_free_instance_logs_when_enabled(model, new):
    lib, _ = model
    inst = new(lib, "f", logging_on=True)
    inst.clear_log()
    inst.free()
    assert [m.message for m in inst.log] == ["freeing the instance"]


def test_free_instance_null_is_harmless(model):
    lib, _ = model
    assert lib.fmi2FreeInstance(None) is None


# ---------------------------------------------------------------------------------------------
# State machine
# ---------------------------------------------------------------------------------------------

def test_normal_lifecycle(model, new):
    lib, spec = model
    inst = new(lib, "life", logging_on=True)
    assert inst.setup(0.0, 1.0, tolerance=1e-6) == OK
    assert inst.enter_init() == OK
    assert inst.exit_init() == OK
    for k in range(3):
        assert inst.do_step(k * spec["h"], spec["h"]) == OK
    assert inst.terminate() == OK
    s, v = inst.get_real([inst.vr(spec["output"])])
    assert s == OK and math.isfinite(v[0])  # outputs stay readable in terminated
    t = spec["h"] + spec["h"] + spec["h"]
    assert inst.real_status() == (OK, t)
    assert events(inst) == [f"instantiated {spec['id']}", "entered initialization mode at t = 0",
                                 "initialized at t = 0", f"terminated at t = {t!r}"]


def test_do_step_before_initialization(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, lambda: inst.do_step(0.0, spec["h"]),
                 "fmi2DoStep may not be called in state instantiated (allowed in: stepComplete)")
    assert inst.setup() == OK and inst.enter_init() == OK
    expect_error(inst, lambda: inst.do_step(0.0, spec["h"]), "fmi2DoStep may not be called in state initializationMode")
    assert_usable(inst, spec, "initializationMode")


def test_setup_experiment_after_enter_initialization(model, new):
    lib, spec = model
    inst = new(lib)
    assert inst.setup() == OK and inst.enter_init() == OK
    expect_error(inst, lambda: inst.setup(1.0),
                 "fmi2SetupExperiment may not be called in state initializationMode (allowed in: instantiated)")
    assert_usable(inst, spec, "initializationMode")
    assert inst.real_status() == (OK, spec["h"])  # the refused setup did not move the start time


def test_enter_initialization_twice(model, new):
    lib, spec = model
    inst = new(lib)
    assert inst.enter_init() == OK  # setupExperiment is optional
    expect_error(inst, inst.enter_init, "fmi2EnterInitializationMode may not be called in state initializationMode")
    assert_usable(inst, spec, "initializationMode")


def test_exit_initialization_twice(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, inst.exit_init, "fmi2ExitInitializationMode may not be called in state instantiated "
                                       "(allowed in: initializationMode)")
    assert inst.setup() == OK and inst.enter_init() == OK and inst.exit_init() == OK
    expect_error(inst, inst.exit_init, "fmi2ExitInitializationMode may not be called in state stepComplete")
    assert_usable(inst, spec, "stepComplete")


def test_terminate_before_stepping(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, inst.terminate,
                 "fmi2Terminate may not be called in state instantiated (allowed in: stepComplete, stepFailed)")
    assert inst.setup() == OK and inst.enter_init() == OK
    expect_error(inst, inst.terminate, "fmi2Terminate may not be called in state initializationMode")
    assert_usable(inst, spec, "initializationMode")


def test_terminate_twice(model, new):
    lib, spec = model
    inst = in_state(new, lib, spec, "terminated")
    expect_error(inst, inst.terminate, "fmi2Terminate may not be called in state terminated")


@pytest.mark.parametrize("getter", ["get_real", "get_integer", "get_boolean"])
def test_get_in_instantiated_state(model, new, getter):
    lib, spec = model
    inst = new(lib)
    vr = inst.vr({"get_real": spec["output"], "get_integer": spec["int_param"], "get_boolean": spec["bool_param"]}[getter])
    fname = {"get_real": "fmi2GetReal", "get_integer": "fmi2GetInteger", "get_boolean": "fmi2GetBoolean"}[getter]
    expect_error(inst, lambda: getattr(inst, getter)([vr]), f"{fname} may not be called in state instantiated "
                 "(allowed in: initializationMode, stepComplete, stepFailed, terminated, error)")
    assert_usable(inst, spec)


@pytest.mark.parametrize("when", ["stepComplete", "terminated"])
def test_set_fixed_parameter_after_initialization(model, new, when):
    lib, spec = model
    inst = in_state(new, lib, spec, when)
    vr = inst.vr(spec["fixed"])
    if when == "stepComplete":
        expect_error(inst, lambda: inst.set_real([vr], [2.0]), f"fmi2SetReal: {spec['fixed']} (causality parameter, "
                     "variability fixed) cannot be set in state stepComplete")
        assert inst.get_real([vr]) == (OK, [1.0])
        ivr = inst.vr(spec["int_param"])
        expect_error(inst, lambda: inst.set_integer([ivr], [3]), f"fmi2SetInteger: {spec['int_param']} (causality "
                     "parameter, variability fixed) cannot be set in state stepComplete")
        bvr = inst.vr(spec["bool_param"])
        expect_error(inst, lambda: inst.set_boolean([bvr], [1 - spec["bool_start"]]),
                     f"fmi2SetBoolean: {spec['bool_param']} (causality parameter, variability fixed) cannot be set")
        assert inst.get_boolean([bvr]) == (OK, [spec["bool_start"]])
        assert_usable(inst, spec, "stepComplete")
    else:
        expect_error(inst, lambda: inst.set_real([vr], [2.0]), "fmi2SetReal may not be called in state terminated "
                     "(allowed in: instantiated, initializationMode, stepComplete)")
        assert inst.get_real([vr]) == (OK, [1.0])


def test_fixed_parameter_is_settable_before_initialization(model, new):
    lib, spec = model
    inst = new(lib)
    vr = inst.vr(spec["fixed"])
    assert inst.set_real([vr], [1.25]) == OK
    assert inst.setup() == OK and inst.enter_init() == OK
    assert inst.get_real([vr]) == (OK, [1.25])
    assert inst.set_real([vr], [1.5]) == OK
    assert inst.get_real([vr]) == (OK, [1.5])
    assert inst.exit_init() == OK
    assert inst.get_real([vr]) == (OK, [1.5])


@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "stepComplete"])
def test_set_output_is_always_refused(model, new, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    vr = inst.vr(spec["output"])
    expect_error(inst, lambda: inst.set_real([vr], [1.0]),
                 f"fmi2SetReal: {spec['output']} (causality output, variability ", f"cannot be set in state {state}")
    if spec["int_output"]:
        ivr = inst.vr(spec["int_output"])
        expect_error(inst, lambda: inst.set_integer([ivr], [1]),
                     f"fmi2SetInteger: {spec['int_output']} (causality output, variability discrete) cannot be set")
    assert_usable(inst, spec, state)


@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "stepComplete"])
def test_set_input_is_accepted_where_allowed(model, new, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    vr = inst.vr(spec["input"])
    assert inst.set_real([vr], [0.25]) == OK
    assert_usable(inst, spec, state)
    assert inst.get_real([vr]) == (OK, [0.25])


@pytest.mark.parametrize("state", ["terminated", "error"])
def test_set_input_is_refused_after_the_run(model, new, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    vr = inst.vr(spec["input"])
    expect_error(inst, lambda: inst.set_real([vr], [0.25]), f"fmi2SetReal may not be called in state {state}")
    expect_error(inst, lambda: inst.do_step(1.0, spec["h"]), f"fmi2DoStep may not be called in state {state}")
    s, _ = inst.get_real([vr])
    assert s == OK
    assert inst.reset() == OK
    assert_usable(inst, spec)


# ---------------------------------------------------------------------------------------------
# Get / Set
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fn", ["fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean",
                                "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean"])
@pytest.mark.parametrize("bad_vr", [9999, 2**32 - 1, "len"])
def test_unknown_value_reference(model, new, fn, bad_vr):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    vr = len(lib.md.modelVariables) if bad_vr == "len" else bad_vr
    ctype = c_double if "Real" in fn else c_int
    values = (ctype * 2)(1, 1)  # a valid value for the first element
    vrs = vr_array([inst.vr(spec["input"] if "Real" in fn else spec["int_param"] if "Integer" in fn
                            else spec["bool_param"]), vr])
    expect_error(inst, lambda: getattr(lib, fn)(inst.c, vrs, 2, values), f"{fn}: unknown value reference {vr}")
    assert_usable(inst, spec, "initializationMode")


@pytest.mark.parametrize("fn, var", [
    ("fmi2GetReal", "int_param"), ("fmi2GetReal", "bool_param"), ("fmi2GetInteger", "input"),
    ("fmi2GetInteger", "bool_param"), ("fmi2GetBoolean", "input"), ("fmi2GetBoolean", "int_param"),
    ("fmi2SetReal", "int_param"), ("fmi2SetReal", "bool_param"), ("fmi2SetInteger", "input"),
    ("fmi2SetInteger", "bool_param"), ("fmi2SetBoolean", "input"), ("fmi2SetBoolean", "int_param"),
])
def test_value_reference_of_the_wrong_type(model, new, fn, var):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    name = spec[var]
    vr = inst.vr(name)
    ctype = c_double if "Real" in fn else c_int
    values = (ctype * 1)()
    expect_error(inst, lambda: getattr(lib, fn)(inst.c, vr_array([vr]), 1, values),
                 f"{fn}: value reference {vr} ({name}) is not of this type")
    assert_usable(inst, spec, "initializationMode")


def test_enumeration_is_read_and_written_as_integer(ctl, new):
    inst = in_state(new, ctl, SPEC["controller"], "initializationMode")
    law = inst.vr("law")
    assert inst.get_integer([law]) == (OK, [1])
    assert inst.set_integer([law], [6]) == OK
    assert inst.get_integer([law]) == (OK, [6])
    expect_error(inst, lambda: inst.get_real([law]), f"fmi2GetReal: value reference {law} (law) is not of this type")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("which", ["input", "fixed"])
def test_non_finite_real_is_refused_and_the_value_kept(model, new, bad, which):
    lib, spec = model
    name = spec[which]
    inst = new(lib)
    vr = inst.vr(name)
    before = 0.125 if which == "input" else 1.0
    if which == "input":
        assert inst.set_real([vr], [before]) == OK
    msg = expect_error(inst, lambda: inst.set_real([vr], [bad]), f"fmi2SetReal: {name} = ", "is not a finite number")
    assert ("NaN" if math.isnan(bad) else "inf") in msg
    assert inst.setup() == OK and inst.enter_init() == OK
    expect_error(inst, lambda: inst.set_real([vr], [bad]), "is not a finite number")
    assert inst.get_real([vr]) == (OK, [before])
    assert_usable(inst, spec, "initializationMode")


def test_real_below_min_is_refused(model, new):
    lib, spec = model
    inst = new(lib)
    vr = inst.vr("link_length[1]")
    expect_error(inst, lambda: inst.set_real([vr], [-1.0]), "fmi2SetReal: link_length[1] = -1 is outside [0, inf]")
    expect_error(inst, lambda: inst.set_real([vr], [-5e-324]), "link_length[1] = -0.000", "is outside [0, inf]")
    assert inst.set_real([vr], [0.5]) == OK
    assert inst.enter_init() == OK
    assert inst.get_real([vr]) == (OK, [0.5])


def test_integer_below_min_is_refused(model, new):
    lib, spec = model
    inst = new(lib)
    name, bad = spec["int_param"], spec["int_bad"]
    vr = inst.vr(name)
    expect_error(inst, lambda: inst.set_integer([vr], [bad]), f"fmi2SetInteger: {name} = {bad} is outside {spec['int_range']}")
    expect_error(inst, lambda: inst.set_integer([vr], [-2**31]), f"{name} = -2147483648 is outside")
    assert inst.enter_init() == OK
    s, v = inst.get_integer([vr])
    assert s == OK and v[0] != bad


@pytest.mark.parametrize("law", [0, 8, -1, 2**31 - 1])
def test_enumeration_law_outside_its_items_is_refused(ctl, new, law):
    inst = new(ctl)
    vr = inst.vr("law")
    expect_error(inst, lambda: inst.set_integer([vr], [law]), f"fmi2SetInteger: law = {law} is not an item of enumeration "
                 "Law (hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6, parallel=7)")
    assert inst.enter_init() == OK
    assert inst.get_integer([vr]) == (OK, [1])
    assert_usable(inst, SPEC["controller"], "initializationMode")


def test_set_is_all_or_nothing(model, new):
    """A refused element leaves every element of the call unchanged."""
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    vrs = inst.vrs(spec["input"], "link_length[1]")
    assert inst.get_real(vrs) == (OK, [0.0, 1.0])
    expect_error(inst, lambda: inst.set_real(vrs, [0.5, -1.0]), "link_length[1] = -1 is outside")
    expect_error(inst, lambda: inst.set_real(vrs, [0.5, math.nan]), "is not a finite number")
    expect_error(inst, lambda: inst.set_real(vrs + [9999], [0.5, 1.5, 0.0]), "unknown value reference 9999")
    assert inst.get_real(vrs) == (OK, [0.0, 1.0])
    ivrs = inst.vrs(spec["int_param"], spec["int_param"])
    s, before = inst.get_integer(ivrs)
    expect_error(inst, lambda: inst.set_integer(ivrs, [before[0] + 1, spec["int_bad"]]), "is outside")
    assert inst.get_integer(ivrs) == (OK, before)


def test_get_several_and_repeated_value_references(model, new):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    a, b = inst.vr(spec["fixed"]), inst.vr(spec["input"])
    assert inst.set_real([b], [0.5]) == OK
    assert inst.get_real([a, b, a, b]) == (OK, [1.0, 0.5, 1.0, 0.5])


def test_boolean_parameter_round_trip(model, new):
    lib, spec = model
    inst = new(lib)
    vr = inst.vr(spec["bool_param"])
    new_value = 1 - spec["bool_start"]
    assert inst.set_boolean([vr], [new_value]) == OK
    assert inst.enter_init() == OK
    assert inst.get_boolean([vr]) == (OK, [new_value])
    assert inst.set_boolean([vr], [spec["bool_start"]]) == OK
    assert inst.get_boolean([vr]) == (OK, [spec["bool_start"]])


@pytest.mark.parametrize("fn", ["fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
                                "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"])
def test_zero_values_with_null_arrays_is_ok(model, new, fn):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    inst.clear_log()
    assert getattr(lib, fn)(inst.c, None, 0, None) == OK
    assert inst.log == []


@pytest.mark.parametrize("fn", ["fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
                                "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"])
def test_null_arrays_with_nonzero_count_are_refused(model, new, fn):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    var = spec["input"] if "Real" in fn else spec["int_param"] if "Integer" in fn else spec["bool_param"]
    vrs = vr_array([inst.vr(var), inst.vr(var)])
    ctype = c_double if "Real" in fn else ctypes.c_char_p if "String" in fn else c_int
    values = (ctype * 2)()
    expect_error(inst, lambda: getattr(lib, fn)(inst.c, None, 2, values), f"{fn}: vr is NULL with 2 elements")
    expect_error(inst, lambda: getattr(lib, fn)(inst.c, vrs, 2, None), f"{fn}: value is NULL with 2 elements")
    assert_usable(inst, spec, "initializationMode")


@pytest.mark.parametrize("fn", ["fmi2GetString", "fmi2SetString"])
@pytest.mark.parametrize("var", ["input", "int_param", 9999])
def test_string_functions_refuse_every_value_reference(model, new, fn, var):
    lib, spec = model
    inst = in_state(new, lib, spec, "initializationMode")
    vr = var if isinstance(var, int) else inst.vr(spec[var])
    values = (ctypes.c_char_p * 1)(b"text")
    expect_error(inst, lambda: getattr(lib, fn)(inst.c, vr_array([vr]), 1, values),
                 f"{fn}: unknown value reference {vr} (this FMU has no String variables)")
    assert_usable(inst, spec, "initializationMode")


def test_string_functions_follow_the_state_machine(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, lambda: lib.fmi2GetString(inst.c, None, 0, None), "fmi2GetString may not be called in state instantiated")
    assert lib.fmi2SetString(inst.c, None, 0, None) == OK
    inst = in_state(new, lib, spec, "terminated", "t2")
    assert lib.fmi2GetString(inst.c, None, 0, None) == OK
    expect_error(inst, lambda: lib.fmi2SetString(inst.c, None, 0, None), "fmi2SetString may not be called in state terminated")


# ---------------------------------------------------------------------------------------------
# Parameters the model refuses at initialization: refused, not failed, so they can be corrected
# ---------------------------------------------------------------------------------------------

def start_value(lib, name):
    return next(v for v in lib.md.modelVariables if v.name == name).start


def assert_refused_then_corrected(inst, lib, params, call, parts):
    """`call` is refused naming the parameter; the instance stays in initialization mode, and
    with the parameters back at their start values it initializes and steps."""
    expect_error(inst, call, *parts)
    expect_error(inst, lambda: inst.do_step(0.0, 0.01), "fmi2DoStep may not be called in state initializationMode")
    inst.set(real={k: float(start_value(lib, k)) for k in params})
    assert inst.exit_init() == OK, inst.log
    s, t = inst.real_status()
    assert s == OK and inst.do_step(t, SPEC["controller" if lib.model_identifier == "MfoscPlanar2R" else "plant"]["h"]) == OK


@pytest.mark.parametrize("params, parts", [
    ({"gamma_factor": 1.0}, ["parameter gamma_factor = 1 must be > 1"]),
    ({"sample_time": 0.0}, ["parameter sample_time = 0 must be > 0"]),
    ({"tau_max[1]": 5.0}, ["parameter excitation_amplitude[1] = 8 must be <= tau_max of its joint"]),
    ({"settle_time": 20.0}, ["parameter excitation_time = 11 must be >= settle_time"]),
    ({"link_length[2]": 0.0}, ["parameter link_length[2] = 0 must be > 0"]),
])
def test_controller_invalid_configuration_is_refused_at_initialization(ctl, new, params, parts):
    inst = new(ctl)
    inst.set(real=params)  # within the declared min/max: the setter accepts it
    assert inst.enter_init() == OK
    assert_refused_then_corrected(inst, ctl, params, inst.exit_init, parts)


def test_controller_invalid_configuration_is_refused_by_get_in_initialization_mode(ctl, new):
    inst = new(ctl)
    assert inst.enter_init() == OK
    inst.set(real={"gamma_factor": 1.0})
    vr = inst.vrs("tau_opt[1]")
    assert_refused_then_corrected(inst, ctl, {"gamma_factor": 1.0}, lambda: inst.get_real(vr), ["parameter gamma_factor = 1 must be > 1"])


def test_controller_oversized_configuration_is_refused_before_allocating(ctl, new):
    inst = new(ctl)
    assert inst.enter_init() == OK
    # Within each bound, but the explicit-data solver's Hankel matrices at horizon 100 and a
    # window of 1e5 need gigabytes: the memory budget refuses it (no allocation is attempted).
    inst.set(integer={"horizon": 100, "window": 100000, "predictor_method": 1})
    expect_error(inst, inst.exit_init, "parameter horizon, window = 100, 100000", "memory budget of 1024 MB")
    inst.set(integer={"horizon": 10, "window": 200, "predictor_method": 4})
    assert inst.exit_init() == OK, inst.log


@pytest.mark.parametrize("params, parts", [
    ({"link_length[1]": 0.0}, ["link_length[1]"]),
    ({"max_substep": 0.0}, ["parameter max_substep must be > 0, got 0"]),
])
def test_plant_invalid_parameters_are_refused_at_initialization(plant, new, params, parts):
    inst = new(plant)
    inst.set(real=params)
    assert inst.enter_init() == OK
    assert_refused_then_corrected(inst, plant, params, inst.exit_init, parts)


def test_plant_step_needing_too_many_substeps_is_refused(plant, new):
    inst = initialized(new, plant, real={"max_substep": 1e-12})
    expect_error(inst, lambda: inst.do_step(0.0, 0.001), "fmi2DoStep: a step of 0.001 s needs 1e9 substeps "
                 "of max_substep = 0.000000000001 s, more than the 100000 one step may run")


# ---------------------------------------------------------------------------------------------
# fmi2SetDebugLogging
# ---------------------------------------------------------------------------------------------

def events(inst):
    return [m.message for m in inst.log if m.status == OK and m.category == "logEvents"]


def test_debug_logging_all_on_and_off(model, new):
    lib, spec = model
    inst = new(lib, logging_on=False)
    assert inst.set_debug_logging(True) == OK
    assert inst.setup() == OK and inst.enter_init() == OK
    assert events(inst) == ["entered initialization mode at t = 0"]
    assert inst.set_debug_logging(False) == OK
    inst.clear_log()
    assert inst.exit_init() == OK and inst.do_step(0.0, spec["h"]) == OK and inst.terminate() == OK
    assert inst.log == []
    assert inst.set_debug_logging(True) == OK
    assert inst.reset() == OK
    assert events(inst) == ["reset to the instantiated state"]


@pytest.mark.parametrize("category", ["logEvents", "logAll"])
def test_debug_logging_one_category_on(model, new, category):
    lib, spec = model
    inst = new(lib, logging_on=False)
    assert inst.set_debug_logging(True, [category]) == OK
    inst.initialize()
    assert events(inst) == ["entered initialization mode at t = 0", "initialized at t = 0"]
    assert all(m.status == OK and m.fmt == b"%s" and m.instance_name == b"inst" for m in inst.log)


def test_debug_logging_category_off_while_others_on(model, new):
    lib, spec = model
    inst = new(lib, logging_on=True)
    # logAll covers every category, so it is switched off with logEvents.
    assert inst.set_debug_logging(False, ["logEvents", "logAll"]) == OK
    inst.clear_log()
    inst.initialize()
    assert inst.log == []
    assert inst.set_debug_logging(True, ["logEvents"]) == OK
    assert inst.do_step(0.0, spec["h"]) == OK and inst.terminate() == OK
    assert events(inst) == [f"terminated at t = {spec['h']}"]


def test_debug_logging_status_categories_alone_show_no_events(model, new):
    lib, spec = model
    inst = new(lib, logging_on=False)
    assert inst.set_debug_logging(True, ["logStatusError", "logStatusWarning"]) == OK
    inst.initialize()
    assert inst.log == []
    expect_error(inst, lambda: inst.do_step(5.0, spec["h"]), "is not where the last step ended")


def test_controller_log_sample_category(ctl, new):
    inst = new(ctl, logging_on=False)
    assert inst.set_debug_logging(True, ["logSample"]) == OK
    inst.initialize()
    assert inst.log == []  # no lifecycle events: only logSample is on
    assert inst.do_step(0.0, 0.02) == OK  # two samples in one communication step
    msgs = inst.messages(OK)
    assert [m.category for m in inst.log] == ["logSample"] * 3
    assert msgs[0] == "fmi2DoStep runs 2 sample(s) of 0.01 s on inputs held over the step"
    assert msgs[1].startswith("sample 1 tau = [") and msgs[2].startswith("sample 2 tau = [")
    assert "saturated = false" in msgs[1] and "recorded = [" in msgs[1]
    assert inst.set_debug_logging(False, ["logSample"]) == OK
    inst.clear_log()
    assert inst.do_step(0.02, 0.01) == OK
    assert inst.log == []
    assert inst.set_debug_logging(True, ["logAll"]) == OK
    assert inst.do_step(0.03, 0.01) == OK
    assert [m for m in inst.messages(OK) if m.startswith("sample 4 tau = [")]


def test_logging_on_at_instantiation_leaves_the_verbose_categories_off(ctl, new):
    """loggingOn (libcosim always sets it) gives the lifecycle, not a message per sample."""
    inst = new(ctl, logging_on=True)
    inst.initialize()
    assert inst.do_step(0.0, 0.01) == OK
    categories = {m.category for m in inst.log}
    assert "logEvents" in categories and not categories & {"logSample", "logIdentification"}, categories
    inst.clear_log()
    assert inst.set_debug_logging(True, ["logSample"]) == OK
    assert inst.do_step(0.01, 0.01) == OK
    assert "logSample" in {m.category for m in inst.log}


@pytest.mark.parametrize("bad", ["nope", "logsample", "", "logEvents "])
def test_debug_logging_unknown_category(model, new, bad):
    lib, spec = model
    inst = new(lib, logging_on=False)
    msg = expect_error(inst, lambda: inst.set_debug_logging(True, ["logEvents", bad]),
                       f"fmi2SetDebugLogging: unknown log category {json.dumps(bad)} (declared: logEvents, "
                       "logStatusWarning, logStatusDiscard, logStatusError, logStatusFatal, logAll")
    assert msg.endswith("logAll, logSample, logIdentification, logControl)" if spec["id"] == "MfoscPlanar2R" else "logAll, logStep)")
    # Nothing was switched: logEvents stays off.
    inst.clear_log()
    inst.initialize()
    assert inst.log == []


def test_plant_has_no_log_sample_category(plant, new):
    inst = new(plant)
    expect_error(inst, lambda: inst.set_debug_logging(True, ["logSample"]), 'unknown log category "logSample"')


def test_debug_logging_null_categories(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, lambda: lib.fmi2SetDebugLogging(inst.c, 1, 2, None), "fmi2SetDebugLogging: categories is NULL with 2 elements")
    cats = (ctypes.c_char_p * 2)(b"logEvents", None)
    expect_error(inst, lambda: lib.fmi2SetDebugLogging(inst.c, 1, 2, cats), "fmi2SetDebugLogging: a category is NULL")
    assert lib.fmi2SetDebugLogging(inst.c, 1, 0, None) == OK


@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "stepComplete", "terminated", "error"])
def test_debug_logging_is_allowed_in_every_state(model, new, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    assert inst.set_debug_logging(True, ["logEvents"]) == OK
    assert inst.set_debug_logging(False) == OK


def test_errors_and_warnings_are_logged_regardless_of_debug_logging(ctl, new):
    inst = new(ctl, logging_on=False)
    assert inst.set_debug_logging(False) == OK
    assert inst.set_debug_logging(False, ["logStatusError", "logStatusWarning", "logAll"]) == OK
    expect_error(inst, lambda: inst.do_step(0.0, 0.01), "fmi2DoStep may not be called")
    inst.initialize(real={"excitation_time": 0.02, "settle_time": 0.01, "taper_time": 0.0})
    inst.clear_log()
    assert inst.do_step(0.0, 0.01) == OK
    assert inst.do_step(0.01, 0.01) == WARNING
    [m] = inst.log
    assert (m.status, m.category) == (WARNING, "logStatusWarning")


# ---------------------------------------------------------------------------------------------
# fmi2SetupExperiment / fmi2DoStep arguments
# ---------------------------------------------------------------------------------------------

def test_setup_experiment_stop_before_start(model, new):
    lib, spec = model
    inst = new(lib)
    expect_error(inst, lambda: inst.setup(2.0, 1.0), "fmi2SetupExperiment: stopTime 1 must be finite and not before startTime 2")
    expect_error(inst, lambda: inst.setup(0.0, math.nan), "stopTime NaN must be finite")
    expect_error(inst, lambda: inst.setup(0.0, math.inf), "stopTime inf must be finite")
    expect_error(inst, lambda: inst.setup(math.nan), "fmi2SetupExperiment: startTime NaN is not finite")
    expect_error(inst, lambda: inst.setup(math.inf), "startTime inf is not finite")
    assert inst.setup(1.0, 1.0) == OK  # stop == start is allowed
    assert inst.setup(0.0, None) == OK  # and may be repeated in instantiated
    assert_usable(inst, spec, "instantiated")


def test_setup_experiment_start_time_is_the_first_communication_point(model, new):
    lib, spec = model
    h = spec["h"]
    inst = initialized(new, lib, start=5.0)
    expect_error(inst, lambda: inst.do_step(0.0, h), "fmi2DoStep: currentCommunicationPoint 0 is not where the last "
                 "step ended (5); this FMU does not roll back without fmi2SetFMUstate")
    assert inst.do_step(5.0, h) == OK
    assert inst.real_status() == (OK, 5.0 + h)


def test_do_step_at_the_wrong_communication_point(model, new):
    lib, spec = model
    h = spec["h"]
    inst = initialized(new, lib)
    assert inst.do_step(0.0, h) == OK
    for t in [0.0, 2 * h, h + 1e-6, -h, math.nan, math.inf]:
        expect_error(inst, lambda: inst.do_step(t, h), "fmi2DoStep: currentCommunicationPoint ",
                     f"is not where the last step ended ({h}); this FMU does not roll back")
    assert inst.do_step(h * (1 + 1e-12), h) == OK  # within the relative tolerance of 1e-9
    assert_usable(inst, spec, "stepComplete")


@pytest.mark.parametrize("h", [0.0, -0.01, -0.0, math.nan, math.inf, -math.inf])
def test_do_step_non_positive_or_non_finite_step(model, new, h):
    lib, spec = model
    inst = initialized(new, lib)
    expect_error(inst, lambda: inst.do_step(0.0, h), "fmi2DoStep: communicationStepSize", "must be positive and finite")
    assert inst.real_status() == (OK, 0.0)
    assert_usable(inst, spec, "stepComplete")


def test_controller_step_must_be_a_whole_multiple_of_sample_time(ctl, new):
    spec = SPEC["controller"]
    inst = initialized(new, ctl)
    assert inst.do_step(0.0, 0.010000000000000002) == OK  # rounding of 0.01 is accepted
    assert inst.do_step(0.010000000000000002, 0.03) == OK  # three samples
    t = inst.real_status()[1]
    msg = expect_error(inst, lambda: inst.do_step(t, 0.015), "fmi2DoStep: the communication step 0.015 s is not a whole "
                       "multiple of sample_time = 0.01 s")
    assert "use a step of k x 0.01 s" in msg
    # An argument error: refused, nothing changed, the run goes on.
    assert inst.real_status() == (OK, t)
    assert inst.do_step(t, 0.01) == OK
    assert inst.reset() == OK
    assert_usable(inst, spec)


@pytest.mark.parametrize("h", [0.004, 0.005, 0.0101, 0.01 * (1 + 1e-7)])
def test_controller_step_shorter_than_or_off_a_sample_multiple(ctl, new, h):
    inst = initialized(new, ctl)
    expect_error(inst, lambda: inst.do_step(0.0, h), f"the communication step {h} s is not a whole multiple of "
                 "sample_time = 0.01 s")


def test_controller_step_multiple_with_custom_sample_time(ctl, new):
    inst = initialized(new, ctl, real={"sample_time": 0.001})
    assert inst.do_step(0.0, 0.001) == OK
    assert inst.do_step(0.001, 0.01) == OK  # ten samples
    expect_error(inst, lambda: inst.do_step(0.011, 0.0015), "not a whole multiple of sample_time = 0.001 s")


# ---------------------------------------------------------------------------------------------
# fmi2Reset
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "stepComplete", "terminated", "error"])
def test_reset_returns_to_instantiated_with_start_values(model, new, state):
    lib, spec = model
    (rname, rval, rstart), (iname, ival, istart) = spec["reset_real"], spec["reset_int"]
    inst = new(lib, logging_on=True)
    assert inst.set_real([inst.vr(rname)], [rval]) == OK
    assert inst.set_integer([inst.vr(iname)], [ival]) == OK
    assert inst.set_boolean([inst.vr(spec["bool_param"])], [1 - spec["bool_start"]]) == OK
    if state != "instantiated":
        assert inst.setup() == OK and inst.enter_init() == OK
        assert inst.get_real([inst.vr(rname)]) == (OK, [rval])
        if state == "error":
            assert inst.set_real([inst.vr(spec["fixed"])], [0.0]) == OK  # link_length[1] = 0: refused by the model
            expect_error(inst, inst.exit_init, "link_length[1]")
        elif state != "initializationMode":
            assert inst.exit_init() == OK
            assert inst.do_step(0.0, spec["h"]) == OK
            if state == "terminated":
                assert inst.terminate() == OK
    inst.clear_log()
    assert inst.reset() == OK
    assert events(inst) == ["reset to the instantiated state"]
    # Back in instantiated: reading is refused, setupExperiment allowed, time restarts at 0.
    expect_error(inst, lambda: inst.get_real([inst.vr(rname)]), "fmi2GetReal may not be called in state instantiated")
    assert inst.setup() == OK and inst.enter_init() == OK
    assert inst.get_real([inst.vr(rname)]) == (OK, [rstart])
    assert inst.get_integer([inst.vr(iname)]) == (OK, [istart])
    assert inst.get_boolean([inst.vr(spec["bool_param"])]) == (OK, [spec["bool_start"]])
    assert inst.exit_init() == OK
    # The run after reset is bit-identical to a fresh instance's.
    fresh = initialized(new, lib, "fresh")
    steps = controller_steps if spec["id"] == "MfoscPlanar2R" else plant_steps
    assert steps(inst, 0, 20, spec["h"]) == steps(fresh, 0, 20, spec["h"])


# ---------------------------------------------------------------------------------------------
# fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate
# ---------------------------------------------------------------------------------------------

@pytest.fixture(params=list(RUNS))
def run(request, libs):
    """(name, library, parameters, step, runner) of the deterministic runs."""
    params, h, steps = RUNS[request.param]
    return request.param, libs[request.param.split("_")[0]], params, h, steps


def test_get_set_fmu_state_continues_bit_identically(run, new):
    name, lib, params, h, steps = run
    inst = initialized(new, lib, **params)
    steps(inst, 0, 100, h)
    s, state = inst.get_state()
    assert s == OK and state.value
    first = steps(inst, 100, 300, h)
    assert len(set(first)) == len(first)  # the outputs do change from step to step
    assert inst.set_state(state) == OK
    s, t = inst.real_status()
    assert s == OK and t == pytest.approx(0.1, abs=1e-12)
    again = steps(inst, 100, 300, h)
    assert again == first
    # A state can be restored any number of times.
    assert inst.set_state(state) == OK
    assert steps(inst, 100, 150, h) == first[:50]
    assert inst.free_state(state) == OK
    assert state.value is None


def test_state_restores_the_lifecycle_state(model, new):
    lib, spec = model
    inst = new(lib)
    assert inst.setup() == OK and inst.enter_init() == OK
    s, st = inst.get_state()
    assert s == OK
    assert inst.exit_init() == OK and inst.do_step(0.0, spec["h"]) == OK and inst.terminate() == OK
    assert inst.set_state(st) == OK
    # Back in initialization mode: exitInitializationMode is allowed again, doStep is not.
    expect_error(inst, lambda: inst.do_step(0.0, spec["h"]), "may not be called in state initializationMode")
    assert_usable(inst, spec, "initializationMode")
    assert inst.free_state(st) == OK


def test_get_fmu_state_into_an_existing_state_overwrites_it(model, new):
    lib, spec = model
    h = spec["h"]
    inst = initialized(new, lib)
    s, st = inst.get_state()
    assert s == OK
    address = st.value
    for k in range(3):
        assert inst.do_step(k * h, h) == OK
    s, st2 = inst.get_state(st)
    assert s == OK and st2 is st and st.value == address  # same handle, new content
    t3 = inst.real_status()[1]
    assert inst.do_step(t3, h) == OK
    assert inst.set_state(st) == OK
    assert inst.real_status() == (OK, t3)
    assert inst.free_state(st) == OK


def test_free_fmu_state_twice_and_null(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    s, st = inst.get_state()
    assert s == OK and st.value
    assert inst.free_state(st) == OK
    assert st.value is None  # fmi2FreeFMUstate sets the pointer to NULL
    assert inst.free_state(st) == OK  # so a second free is harmless
    assert lib.fmi2FreeFMUstate(inst.c, None) == OK
    assert_usable(inst, spec, "stepComplete")


@pytest.mark.parametrize("state", ["instantiated", "terminated", "error"])
def test_fmu_state_functions_in_other_states(model, new, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    s, st = inst.get_state()
    assert s == OK
    s, data = inst.serialize(st)
    assert s == OK and data
    assert inst.set_state(st) == OK
    assert inst.free_state(st) == OK


def test_fmu_state_null_and_foreign_pointers(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    expect_error(inst, lambda: lib.fmi2GetFMUstate(inst.c, None), "fmi2GetFMUstate: FMUstate pointer is NULL")
    expect_error(inst, lambda: inst.set_state(None), "fmi2SetFMUstate: FMUstate is NULL")
    size = c_size_t(0)
    expect_error(inst, lambda: lib.fmi2SerializedFMUstateSize(inst.c, None, byref(size)),
                 "fmi2SerializedFMUstateSize: FMUstate is NULL")
    expect_error(inst, lambda: lib.fmi2SerializeFMUstate(inst.c, None, None, 0), "fmi2SerializeFMUstate: FMUstate is NULL")
    # A pointer that is not one of this instance's states (zeroed memory): refused unread.
    fake = ctypes.create_string_buffer(4096)
    fake_state = c_void_p(ctypes.addressof(fake))
    expect_error(inst, lambda: inst.set_state(fake_state), "fmi2SetFMUstate: this FMUstate was not made by this instance")
    expect_error(inst, lambda: inst.get_state(c_void_p(ctypes.addressof(fake))), "fmi2GetFMUstate: this FMUstate was not made")
    expect_error(inst, lambda: inst.free_state(c_void_p(ctypes.addressof(fake))), "fmi2FreeFMUstate: this FMUstate was not made")
    expect_error(inst, lambda: lib.fmi2SerializedFMUstateSize(inst.c, fake_state, byref(size)), "was not made by this instance")
    assert fake.raw == bytes(4096)  # nothing was written into it
    s, st = inst.get_state()
    expect_error(inst, lambda: lib.fmi2SerializedFMUstateSize(inst.c, st, None), "fmi2SerializedFMUstateSize: size is NULL")
    assert inst.free_state(st) == OK
    assert_usable(inst, spec, "stepComplete")


# ---------------------------------------------------------------------------------------------
# Serialization
# ---------------------------------------------------------------------------------------------

def test_serialize_round_trip_into_a_new_instance(run, new):
    name, lib, params, h, steps = run
    a = initialized(new, lib, "a", **params)
    steps(a, 0, 100, h)
    s, st = a.get_state()
    assert s == OK
    s, data = a.serialize(st)
    assert s == OK and len(data) > 100
    assert snapshot_layout(data)["identifier"] == lib.model_identifier
    # A second serialization of the same state gives the same bytes.
    assert a.serialize(st) == (OK, data)
    b = new(lib, "b")  # fresh, in instantiated, with default parameters
    s, st_b = b.deserialize(data)
    assert s == OK and st_b.value
    assert b.set_state(st_b) == OK
    assert b.real_status() == a.real_status()
    # The parameters came with the state.
    for n, v in params.get("real", {}).items():
        assert b.real(n) == [v]
    assert steps(b, 100, 250, h) == steps(a, 100, 250, h)
    assert a.free_state(st) == OK and b.free_state(st_b) == OK


def test_deserialize_into_an_existing_state_overwrites_it(model, new):
    lib, spec = model
    h = spec["h"]
    a = initialized(new, lib, "a")
    for k in range(5):
        assert a.do_step(k * h, h) == OK
    s, st = a.get_state()
    s, data = a.serialize(st)
    b = initialized(new, lib, "b")
    s, st_b = b.get_state()  # a state at t = 0
    address = st_b.value
    s, st_b2 = b.deserialize(data, st_b)
    assert s == OK and st_b2.value == address
    assert b.set_state(st_b) == OK
    assert b.real_status() == a.real_status()
    assert a.free_state(st) == OK and b.free_state(st_b) == OK


def test_serialize_buffer_sizes(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    s, st = inst.get_state()
    size = c_size_t(0)
    assert lib.fmi2SerializedFMUstateSize(inst.c, st, byref(size)) == OK
    n = size.value
    small = ctypes.create_string_buffer(n - 1)
    expect_error(inst, lambda: lib.fmi2SerializeFMUstate(inst.c, st, small, n - 1),
                 f"fmi2SerializeFMUstate: buffer of {n - 1} bytes is smaller than the state ({n} bytes)")
    assert small.raw == bytes(n - 1)
    expect_error(inst, lambda: lib.fmi2SerializeFMUstate(inst.c, st, None, 0), "buffer of 0 bytes is smaller")
    expect_error(inst, lambda: lib.fmi2SerializeFMUstate(inst.c, st, None, n), "fmi2SerializeFMUstate: serializedState is NULL")
    exact = ctypes.create_string_buffer(n)
    assert lib.fmi2SerializeFMUstate(inst.c, st, exact, n) == OK
    big = ctypes.create_string_buffer(b"\xaa" * (n + 16), n + 16)
    assert lib.fmi2SerializeFMUstate(inst.c, st, big, n + 16) == OK
    assert big.raw[:n] == exact.raw and big.raw[n:] == b"\xaa" * 16
    assert inst.free_state(st) == OK


def test_serialize_without_asking_the_size_first(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    s, st = inst.get_state()
    s, data = inst.serialize(st)
    s2, st2 = inst.get_state()
    buf = ctypes.create_string_buffer(len(data))
    assert lib.fmi2SerializeFMUstate(inst.c, st2, buf, len(data)) == OK
    assert buf.raw == data
    assert inst.free_state(st) == OK and inst.free_state(st2) == OK


def test_deserialize_null_arguments(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    st = fmi2FMUstate()
    expect_error(inst, lambda: lib.fmi2DeSerializeFMUstate(inst.c, None, 10, byref(st)),
                 "fmi2DeSerializeFMUstate: serializedState is NULL with 10 elements")
    buf = ctypes.create_string_buffer(10)
    expect_error(inst, lambda: lib.fmi2DeSerializeFMUstate(inst.c, buf, 10, None),
                 "fmi2DeSerializeFMUstate: FMUstate pointer is NULL")
    expect_error(inst, lambda: lib.fmi2DeSerializeFMUstate(inst.c, None, 0, byref(st)),
                 "fmi2DeSerializeFMUstate: not a valid state of this FMU")
    assert st.value is None


def serialized_state(new, lib, h, steps=20):
    inst = initialized(new, lib, "src")
    for k in range(steps):
        assert inst.do_step(k * h, h) == OK
    s, st = inst.get_state()
    s, data = inst.serialize(st)
    assert s == OK
    assert inst.free_state(st) == OK
    return inst, data


def sample_positions(n, seed=7, edge=128, inner=150):
    """All positions within `edge` of either end of an n-byte state, and `inner` seeded ones
    between (the controller's state holds its identification window: ~100 kB)."""
    import random
    pos = set(range(min(n, edge))) | set(range(max(0, n - edge), n))
    rng = random.Random(seed)
    pos |= {rng.randrange(n) for _ in range(inner)}
    return sorted(pos)


def test_truncated_state_is_refused(model, new):
    lib, spec = model
    _, data = serialized_state(new, lib, spec["h"])
    inst = new(lib, "dst")
    for n in sample_positions(len(data)):
        inst.clear_log()
        s, st = inst.deserialize(data[:n])
        assert s == ERROR, n
        assert st.value is None
        assert "fmi2DeSerializeFMUstate: not a valid state of this FMU" in inst.last_error()
    assert_usable(inst, spec)


@pytest.mark.parametrize("where", ["magic", "format", "identifier", "guid", "length", "variables"])
def test_corrupted_state_header_is_refused(model, new, where):
    lib, spec = model
    _, data = serialized_state(new, lib, spec["h"])
    lay = snapshot_layout(data)
    bad = bytearray(data)
    if where == "magic":
        bad[0] ^= 0x20
        part = "it does not start with an mfosc state header"
    elif where == "format":
        bad[11] = 1
        part = "format version 1 where this build reads 2"
    elif where == "identifier":
        bad[lay["identifier_at"] + 1] ^= 0x20  # "MfoscPlanar2R" -> "mfoscPlanar2R"
        part = "the state belongs to " + chr(bad[lay["identifier_at"] + 1]) + lib.model_identifier[1:]
    elif where == "guid":
        bad[lay["guid_at"] + 5] ^= 0x01
        part = "not to this FMU"
    elif where == "length":
        bad[lay["identifier_at"]] = 0x7f  # identifier length runs into the GUID (and past it)
        part = "fmi2DeSerializeFMUstate: "  # another FMU's, or not UTF-8: either way refused, named
    else:
        bad[lay["guid_at"] + 1 + len(lay["guid"])] ^= 0x01
        part = "variables where this FMU has"
    inst = new(lib, "dst")
    # Unsealed, the checksum catches the change; resealed, the header check must.
    expect_error(inst, lambda: inst.deserialize(bytes(bad)), "checksum mismatch")
    expect_error(inst, lambda: inst.deserialize(reseal(bad)), part)
    assert_usable(inst, spec)


def reseal(buf):
    """Replace the trailing 64-bit FNV-1a checksum of a serialized state (instance.rs)."""
    payload = bytes(buf[:-8])
    h = 0xcbf29ce484222325
    for b in payload:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return payload + h.to_bytes(8, "little")


def test_state_of_the_other_model_is_refused(libs, new):
    for src, dst in [("controller", "plant"), ("plant", "controller")]:
        _, data = serialized_state(new, libs[src], SPEC[src]["h"])
        inst = new(libs[dst], "dst")
        expect_error(inst, lambda: inst.deserialize(data),
                     f"fmi2DeSerializeFMUstate: the state belongs to {SPEC[src]['id']} {libs[src].guid}, not to this FMU")
        assert_usable(inst, SPEC[dst])


def test_corrupted_state_never_crashes(model, new):
    """Bytes flipped one at a time: refused by the checksum; resealed, refused by the parser or
    the model's validation, or accepted as a state that can be used without a fatal error."""
    lib, spec = model
    _, data = serialized_state(new, lib, spec["h"])
    inst = new(lib, "dst")
    for i in sample_positions(len(data) - 8):
        bad = bytearray(data)
        bad[i] ^= 0xFF
        s, st = inst.deserialize(bytes(bad))
        assert s == ERROR and "checksum mismatch" in inst.last_error(), i
        s, st = inst.deserialize(reseal(bad))
        assert s in (OK, ERROR), i
        if s == OK:
            assert inst.set_state(st) in (OK, ERROR), i
            assert inst.get_real(inst.vrs(spec["output"]))[0] != FATAL, i
            t = inst.real_status()[1]
            assert inst.do_step(t, spec["h"]) != FATAL, i
            assert inst.free_state(st) == OK
            assert inst.reset() == OK
    assert_usable(inst, spec)


def read_varint(b, i):
    x = shift = 0
    while True:
        byte = b[i]
        i += 1
        x |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return x, i


def snapshot_layout(data):
    """Offsets of the fields of the glue's serialized state (instance.rs): the header (magic
    "mfosc-state", format version, model identifier, GUID, number of variables), the values
    {real, integer, boolean}, then the rest (lifecycle state, time, two flags, the model)."""
    lay = {"magic": data[:11]}
    lay["format"], i = read_varint(data, 11)
    for f in ("identifier", "guid"):
        lay[f + "_at"] = i
        n, j = read_varint(data, i)
        lay[f] = data[j:j + n].decode()
        i = j + n
    lay["variables"], i = read_varint(data, i)
    lay["real_at"] = i
    n, i = read_varint(data, i)
    lay["n_real"] = n
    i += 8 * n
    lay["integer_at"] = i
    n, i = read_varint(data, i)
    lay["n_integer"] = n
    for _ in range(n):
        _, i = read_varint(data, i)
    lay["boolean_at"] = i
    n, i = read_varint(data, i)
    lay["n_boolean"] = n
    i += n
    lay["values_end"] = i
    lay["state"], i = read_varint(data, i)
    lay["time"] = struct.unpack_from("<d", data, i)[0]
    i += 8
    lay["flags_at"] = i
    lay["model_at"] = i + 2
    return lay


def test_snapshot_layout_is_understood(model, new):
    """Checks the layout that the crafted-state tests below rely on."""
    lib, spec = model
    src, data = serialized_state(new, lib, spec["h"], steps=3)
    lay = snapshot_layout(data)
    n = len(lib.md.modelVariables)
    assert (lay["magic"], lay["format"]) == (b"mfosc-state", 2)
    assert (lay["identifier"], lay["guid"], lay["state"]) == (lib.model_identifier, lib.guid, 2)  # 2: StepComplete
    assert lay["time"] == src.real_status()[1]
    assert lay["variables"] == lay["n_real"] == lay["n_integer"] == lay["n_boolean"] == n
    assert set(data[lay["flags_at"]:lay["model_at"]]) <= {0, 1}


def test_state_with_a_short_value_vector_is_refused(model, new):
    lib, spec = model
    _, data = serialized_state(new, lib, spec["h"])
    lay = snapshot_layout(data)
    end = lay["values_end"]
    crafted = reseal(data[:lay["boolean_at"]] + b"\x00" + data[end:])  # boolean: Vec<bool> of length 0
    inst = new(lib, "dst")
    s, st = inst.deserialize(crafted)
    follow = []
    if s == OK:
        follow.append(inst.set_state(st))
        follow.append(inst.get_boolean([inst.vr(spec["bool_param"])])[0])
    assert s == ERROR and "wrong number of values" in inst.last_error(), (s, follow, inst.last_error())


def test_controller_state_with_an_invalid_configuration_is_refused(ctl, new):
    _, data = serialized_state(new, ctl, 0.01)
    lay = snapshot_layout(data)
    pair = struct.pack("<2d", 200.0, 200.0)  # tau_max of the controller's configuration
    at = data.index(pair, lay["model_at"])
    crafted = reseal(data[:at] + struct.pack("<d", -200.0) + data[at + 8:])
    inst = new(ctl, "dst")
    s, st = inst.deserialize(crafted)
    follow = []
    if s == OK:
        follow.append(inst.set_state(st))
        follow.append(inst.get_real(inst.vrs("tau_opt[1]"))[0])
        follow.append(inst.do_step(0.2, 0.01))
    assert s == ERROR and "tau_max[1]" in inst.last_error(), (s, follow, inst.last_error())


# ---------------------------------------------------------------------------------------------
# Handles of the other FMU (type confusion between the two libraries): run in a subprocess
# ---------------------------------------------------------------------------------------------

CROSS_SCRIPT = textwrap.dedent("""
    import ctypes, json, sys
    from ctypes import byref, c_double, c_size_t
    sys.path.insert(0, {tests!r})
    from fmi_ctypes import Library, Instance, OK, vr_array
    ctl, plant = Library({ctl_dir!r}), Library({plant_dir!r})
    libs = {{"controller": ctl, "plant": plant}}
    src_name, dst_name, what = sys.argv[1:4]
    src, dst = libs[src_name], libs[dst_name]
    a = Instance(src, "src"); a.initialize()
    b = Instance(dst, "dst"); b.initialize()
    s, st = a.get_state()
    assert s == OK
    if what == "SetFMUstate":
        r = dst.fmi2SetFMUstate(b.c, st)
    elif what == "SerializedFMUstateSize":
        r = dst.fmi2SerializedFMUstateSize(b.c, st, byref(c_size_t()))
    elif what == "GetFMUstate":
        r = dst.fmi2GetFMUstate(b.c, byref(st))
    elif what == "FreeFMUstate":
        r = dst.fmi2FreeFMUstate(b.c, byref(st))
    elif what == "GetReal-component":
        r = dst.fmi2GetReal(a.c, vr_array([0]), 1, (c_double * 1)())
    elif what == "DoStep-component":
        r = dst.fmi2DoStep(a.c, 0.0, 0.01, 0)
    print(json.dumps({{"status": r, "log": [m.message for m in b.log]}}))
""")


def run_cross(libs, src, dst, what):
    script = CROSS_SCRIPT.format(tests=str(TESTS), ctl_dir=libs["controller"].dir, plant_dir=libs["plant"].dir)
    p = subprocess.run([sys.executable, "-c", script, src, dst, what], capture_output=True, text=True, timeout=60)
    reason = [line for line in p.stderr.splitlines() if line and not line.startswith(" ")][:3]
    assert p.returncode == 0, f"the process died (rc {p.returncode}): {reason}"
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("src, dst, what", [
    ("controller", "plant", "SetFMUstate"),
    ("plant", "controller", "SetFMUstate"),
    ("controller", "plant", "SerializedFMUstateSize"),
    ("controller", "plant", "GetFMUstate"),
    ("controller", "plant", "FreeFMUstate"),
])
def test_fmu_state_of_the_other_model_is_refused(libs, src, dst, what):
    r = run_cross(libs, src, dst, what)
    assert r["status"] == ERROR and any("was not made by this instance" in m for m in r["log"]), r


@pytest.mark.parametrize("what", ["GetReal-component", "DoStep-component"])
def test_component_of_the_other_model_is_refused(libs, what):
    r = run_cross(libs, "controller", "plant", what)
    assert r["status"] == ERROR, r


# ---------------------------------------------------------------------------------------------
# Unsupported capabilities and status functions
# ---------------------------------------------------------------------------------------------

UNSUPPORTED = {
    "fmi2GetDirectionalDerivative": (
        lambda lib, c: lib.fmi2GetDirectionalDerivative(c, vr_array([0]), 1, vr_array([1]), 1, (c_double * 1)(1.0), (c_double * 1)()),
        "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative = false)"),
    "fmi2SetRealInputDerivatives": (
        lambda lib, c: lib.fmi2SetRealInputDerivatives(c, vr_array([0]), 1, (c_int * 1)(1), (c_double * 1)(0.5)),
        "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false)"),
    "fmi2GetRealOutputDerivatives": (
        lambda lib, c: lib.fmi2GetRealOutputDerivatives(c, vr_array([0]), 1, (c_int * 1)(1), (c_double * 1)()),
        "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)"),
    "fmi2CancelStep": (lambda lib, c: lib.fmi2CancelStep(c), "fmi2CancelStep: no step is ever in progress"),
    "fmi2GetStatus": (lambda lib, c: lib.fmi2GetStatus(c, DO_STEP_STATUS, byref(c_int(-1))),
                      "fmi2GetStatus: no asynchronous step exists"),
    "fmi2GetIntegerStatus": (lambda lib, c: lib.fmi2GetIntegerStatus(c, DO_STEP_STATUS, byref(c_int(-1))),
                             "fmi2GetIntegerStatus: there is no Integer status (kind 0)"),
    "fmi2GetStringStatus": (lambda lib, c: lib.fmi2GetStringStatus(c, PENDING_STATUS, byref(ctypes.c_char_p(b"x"))),
                            "fmi2GetStringStatus: there is no String status (kind 1"),
}


@pytest.mark.parametrize("fn", list(UNSUPPORTED))
def test_unsupported_functions_return_error(model, new, fn):
    lib, spec = model
    call, message = UNSUPPORTED[fn]
    inst = in_state(new, lib, spec, "stepComplete")
    expect_error(inst, lambda: call(lib, inst.c), message)
    assert_usable(inst, spec, "stepComplete")


def test_get_status_writes_error_and_string_status_null(model, new):
    lib, spec = model
    inst = in_state(new, lib, spec, "stepComplete")
    v = c_int(-1)
    assert lib.fmi2GetStatus(inst.c, DO_STEP_STATUS, byref(v)) == ERROR
    assert v.value == ERROR
    sv = ctypes.c_char_p(b"x")
    assert lib.fmi2GetStringStatus(inst.c, PENDING_STATUS, byref(sv)) == ERROR
    assert sv.value is None
    assert lib.fmi2GetStatus(inst.c, DO_STEP_STATUS, None) == ERROR


def test_real_status_last_successful_time(model, new):
    lib, spec = model
    h = spec["h"]
    inst = initialized(new, lib)
    assert inst.real_status() == (OK, 0.0)
    t = 0.0
    for k in range(7):
        assert inst.do_step(t, h) == OK
        t += h
    assert inst.real_status() == (OK, t)
    assert inst.terminate() == OK
    assert inst.real_status() == (OK, t)
    for kind in [DO_STEP_STATUS, PENDING_STATUS, TERMINATED, 99]:
        expect_error(inst, lambda: inst.real_status(kind), f"fmi2GetRealStatus: only fmi2LastSuccessfulTime is a Real "
                     f"status (kind {kind})")
    expect_error(inst, lambda: lib.fmi2GetRealStatus(inst.c, LAST_SUCCESSFUL_TIME, None), "fmi2GetRealStatus: value is NULL")


def test_boolean_status_terminated_is_false(model, new):
    lib, spec = model
    inst = initialized(new, lib)
    assert inst.do_step(0.0, spec["h"]) == OK
    assert inst.boolean_status() == (OK, 0)
    assert inst.terminate() == OK
    assert inst.boolean_status() == (OK, 0)
    for kind in [DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME]:
        expect_error(inst, lambda: inst.boolean_status(kind), f"fmi2GetBooleanStatus: only fmi2Terminated is a Boolean "
                     f"status (kind {kind})")
    expect_error(inst, lambda: lib.fmi2GetBooleanStatus(inst.c, TERMINATED, None), "fmi2GetBooleanStatus: value is NULL")


@pytest.mark.parametrize("fn", ["real_status", "boolean_status"])
@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "error"])
def test_status_functions_outside_the_stepping_states(model, new, fn, state):
    lib, spec = model
    inst = in_state(new, lib, spec, state)
    name = {"real_status": "fmi2GetRealStatus", "boolean_status": "fmi2GetBooleanStatus"}[fn]
    expect_error(inst, lambda: getattr(inst, fn)(), f"{name} may not be called in state {state} "
                 "(allowed in: stepComplete, stepFailed, terminated)")


@pytest.mark.parametrize("fn", ["fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"])
def test_derivative_functions_follow_the_state_machine(model, new, fn):
    lib, spec = model
    call, message = UNSUPPORTED[fn]
    inst = new(lib)
    expect_error(inst, lambda: call(lib, inst.c), f"{fn} may not be called in state instantiated")
    assert inst.enter_init() == OK
    expect_error(inst, lambda: call(lib, inst.c), message)


# ---------------------------------------------------------------------------------------------
# Several instances, NULL component
# ---------------------------------------------------------------------------------------------

def tau_sequence(inst, k0, k1, h):
    out = []
    for k in range(k0, k1):
        assert inst.set_real(inst.vrs(*Y), y_of(k * h)) == OK
        out.append(tuple(inst.real("tau_opt[1]", "tau_opt[2]")))
        assert inst.do_step(k * h, h) == OK
    return out


def test_instances_are_independent(ctl, new):
    h = 0.01
    alone = {}
    for seed in (1, 2):
        inst = initialized(new, ctl, f"alone{seed}", integer={"excitation_seed": seed})
        alone[seed] = tau_sequence(inst, 0, 100, h)
    assert alone[1] != alone[2]
    a = initialized(new, ctl, "a", integer={"excitation_seed": 1})
    b = initialized(new, ctl, "b", integer={"excitation_seed": 2})
    inter = {1: [], 2: []}
    for k in range(100):
        inter[1] += tau_sequence(a, k, k + 1, h)
        inter[2] += tau_sequence(b, k, k + 1, h)
    assert inter == alone
    # Messages go to each instance's own logger, with its own name.
    a.clear_log()
    b.clear_log()
    expect_error(a, lambda: a.do_step(0.0, h), "is not where the last step ended (1")
    assert b.log == []


def test_both_models_and_many_instances_in_one_process(libs, new):
    insts = [initialized(new, libs[m], f"{m}{i}") for i in range(10) for m in ("controller", "plant")]
    for inst in insts:
        h = SPEC["controller"]["h"] if inst.lib is libs["controller"] else SPEC["plant"]["h"]
        assert inst.do_step(0.0, h) == OK
    plants = [i for i in insts if i.lib is libs["plant"]]
    assert len({tuple(p.real(*PLANT_OUT)) for p in plants}) == 1
    for inst in insts[::2]:
        inst.free()
    for inst in insts[1::2]:
        h = SPEC["controller"]["h"] if inst.lib is libs["controller"] else SPEC["plant"]["h"]
        assert inst.do_step(h, h) == OK


NULL_CALLS = {
    "fmi2SetDebugLogging": lambda l, c: l.fmi2SetDebugLogging(c, 1, 0, None),
    "fmi2SetupExperiment": lambda l, c: l.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
    "fmi2EnterInitializationMode": lambda l, c: l.fmi2EnterInitializationMode(c),
    "fmi2ExitInitializationMode": lambda l, c: l.fmi2ExitInitializationMode(c),
    "fmi2Terminate": lambda l, c: l.fmi2Terminate(c),
    "fmi2Reset": lambda l, c: l.fmi2Reset(c),
    "fmi2GetReal": lambda l, c: l.fmi2GetReal(c, vr_array([0]), 1, (c_double * 1)()),
    "fmi2GetInteger": lambda l, c: l.fmi2GetInteger(c, vr_array([0]), 1, (c_int * 1)()),
    "fmi2GetBoolean": lambda l, c: l.fmi2GetBoolean(c, vr_array([0]), 1, (c_int * 1)()),
    "fmi2GetString": lambda l, c: l.fmi2GetString(c, None, 0, None),
    "fmi2SetReal": lambda l, c: l.fmi2SetReal(c, vr_array([0]), 1, (c_double * 1)()),
    "fmi2SetInteger": lambda l, c: l.fmi2SetInteger(c, vr_array([0]), 1, (c_int * 1)()),
    "fmi2SetBoolean": lambda l, c: l.fmi2SetBoolean(c, vr_array([0]), 1, (c_int * 1)()),
    "fmi2SetString": lambda l, c: l.fmi2SetString(c, None, 0, None),
    "fmi2GetFMUstate": lambda l, c: l.fmi2GetFMUstate(c, byref(fmi2FMUstate())),
    "fmi2SetFMUstate": lambda l, c: l.fmi2SetFMUstate(c, None),
    "fmi2FreeFMUstate": lambda l, c: l.fmi2FreeFMUstate(c, byref(fmi2FMUstate())),
    "fmi2SerializedFMUstateSize": lambda l, c: l.fmi2SerializedFMUstateSize(c, None, byref(c_size_t())),
    "fmi2SerializeFMUstate": lambda l, c: l.fmi2SerializeFMUstate(c, None, None, 0),
    "fmi2DeSerializeFMUstate": lambda l, c: l.fmi2DeSerializeFMUstate(c, None, 0, byref(fmi2FMUstate())),
    "fmi2GetDirectionalDerivative": lambda l, c: l.fmi2GetDirectionalDerivative(c, None, 0, None, 0, None, None),
    "fmi2SetRealInputDerivatives": lambda l, c: l.fmi2SetRealInputDerivatives(c, None, 0, None, None),
    "fmi2GetRealOutputDerivatives": lambda l, c: l.fmi2GetRealOutputDerivatives(c, None, 0, None, None),
    "fmi2DoStep": lambda l, c: l.fmi2DoStep(c, 0.0, 0.01, 0),
    "fmi2CancelStep": lambda l, c: l.fmi2CancelStep(c),
    "fmi2GetStatus": lambda l, c: l.fmi2GetStatus(c, 0, byref(c_int())),
    "fmi2GetRealStatus": lambda l, c: l.fmi2GetRealStatus(c, 2, byref(c_double())),
    "fmi2GetIntegerStatus": lambda l, c: l.fmi2GetIntegerStatus(c, 0, byref(c_int())),
    "fmi2GetBooleanStatus": lambda l, c: l.fmi2GetBooleanStatus(c, 3, byref(c_int())),
    "fmi2GetStringStatus": lambda l, c: l.fmi2GetStringStatus(c, 0, byref(ctypes.c_char_p())),
}


def test_null_component_is_an_error_for_every_function(model):
    lib, _ = model
    # Every function but fmi2GetTypesPlatform, fmi2GetVersion, fmi2Instantiate and fmi2FreeInstance.
    assert set(NULL_CALLS) | {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate", "fmi2FreeInstance"} == set(FMI2_FUNCTIONS)
    for name, call in NULL_CALLS.items():
        assert call(lib, None) == ERROR, name
    assert lib.fmi2FreeInstance(None) is None


def test_foreign_component_pointer_is_an_error(model):
    """Zeroed memory is not an instance of ours: refused by the magic check, nothing written."""
    lib, _ = model
    fake = ctypes.create_string_buffer(1 << 16)
    c = c_void_p(ctypes.addressof(fake))
    for name, call in NULL_CALLS.items():
        assert call(lib, c) == ERROR, name
    lib.fmi2FreeInstance(c)  # not ours: ignored
    assert fake.raw == bytes(1 << 16)


# ---------------------------------------------------------------------------------------------
# Outputs in initialization mode; controller behaviour
# ---------------------------------------------------------------------------------------------

def test_controller_outputs_in_initialization_mode(ctl, new):
    inst = new(ctl)
    assert inst.setup() == OK and inst.enter_init() == OK
    q = [0.7, 1.5]
    assert inst.set_real(inst.vrs(*Y), q + [0.0] * 4) == OK
    x = inst.real(*[f"x[{i}]" for i in range(1, 7)])
    assert x[0] == pytest.approx(math.cos(q[0]) + math.cos(q[0] + q[1]), abs=1e-12)
    assert x[1] == pytest.approx(math.sin(q[0]) + math.sin(q[0] + q[1]), abs=1e-12)
    assert x[2:] == pytest.approx([0.0] * 4, abs=1e-12)
    tau = inst.real("tau_opt[1]", "tau_opt[2]")
    # At the first sample q0 = q, so the hold adds nothing: tau = +-excitation_amplitude.
    assert [abs(t) for t in tau] == [8.0, 3.0]
    assert inst.integer("mode", "rank") == [0, 0]
    assert inst.real("lambda", "gamma", "gamma_min", "prediction_error") == [5.0, 0.0, 0.0, 0.0]
    # Direct feedthrough in initialization mode: a new y gives a new x.
    assert inst.set_real(inst.vrs("y[1]"), [0.0]) == OK
    assert inst.real("x[1]")[0] == pytest.approx(1.0 + math.cos(1.5), abs=1e-12)
    assert inst.exit_init() == OK
    assert inst.real("x[1]")[0] == pytest.approx(1.0 + math.cos(1.5), abs=1e-12)


def test_controller_outputs_follow_inputs_between_steps_with_direct_feedthrough(ctl, new):
    inst = initialized(new, ctl, integer={"sampling": 1})
    assert inst.do_step(0.0, 0.01) == OK
    assert inst.set_real(inst.vrs(*Y), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) == OK
    assert inst.real("x[1]", "x[2]") == [2.0, 0.0]
    assert inst.set_real(inst.vrs("y[2]"), [math.pi / 2]) == OK
    assert inst.real("x[1]", "x[2]") == pytest.approx([1.0, 1.0], abs=1e-12)


def test_controller_outputs_change_only_in_do_step_with_one_sample_delay(ctl, new):
    """The default: no output depends on an input set at the same communication point."""
    inst = initialized(new, ctl)
    assert inst.do_step(0.0, 0.01) == OK
    outputs = [v.name for v in ctl.md.modelVariables if v.causality == "output" and v.type == "Real"]
    before = inst.real(*outputs)
    assert inst.set_real(inst.vrs(*Y), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]) == OK
    assert inst.set_real(inst.vrs("r[1]", "tau_g[1]", "f[1]"), [0.5, 1.0, 2.0]) == OK
    assert inst.real(*outputs) == before
    assert inst.do_step(0.01, 0.01) == OK
    assert inst.real("x[1]", "x[2]") == pytest.approx([math.cos(0.1) + math.cos(0.3), math.sin(0.1) + math.sin(0.3)], abs=1e-12)


def test_plant_outputs_in_initialization_mode(plant, new):
    inst = new(plant)
    assert inst.setup() == OK and inst.enter_init() == OK
    y = inst.real(*Y)
    assert y == [0.7, 1.5, 0.0, 0.0, 0.0, 0.0]
    ee = inst.real("x_ee[1]", "x_ee[2]")
    assert ee == pytest.approx([math.cos(0.7) + math.cos(2.2), math.sin(0.7) + math.sin(2.2)], abs=1e-12)
    assert inst.real("energy", "f[1]", "f[2]") == [0.0, 0.0, 0.0]
    # Parameters set in initialization mode are reflected at once.
    assert inst.set_real(inst.vrs("q_start[1]", "q_start[2]"), [0.0, 0.0]) == OK
    assert inst.real("y[1]", "y[2]", "x_ee[1]", "x_ee[2]") == [0.0, 0.0, 2.0, 0.0]
    # So is the input: qddot and tau_g are evaluated under it in initialization mode.
    assert inst.set_real(inst.vrs("tau[1]"), [1.0]) == OK
    qdd = inst.real("y[5]", "y[6]")
    assert qdd[0] > 0.0
    assert inst.real("tau_g[1]") == pytest.approx([1.0], abs=1e-12)
    assert inst.exit_init() == OK


def test_plant_input_set_between_steps_does_not_restart_or_change_outputs(plant, new):
    """No direct feedthrough: the outputs stay those of the last doStep until the next one,
    and setting tau at a communication point does not re-initialize the arm."""
    a = initialized(new, plant, "a")
    b = initialized(new, plant, "b")
    h = 0.001
    tv = a.vrs("tau[1]", "tau[2]")
    assert a.set_real(tv, [1.0, 0.5]) == OK and b.set_real(tv, [1.0, 0.5]) == OK
    for k in range(50):
        assert a.do_step(k * h, h) == OK and b.do_step(k * h, h) == OK
        before = a.real(*PLANT_OUT)
        assert a.set_real(tv, [1.0, 0.5]) == OK  # a re-sets the same torque each step, b does not
        assert a.real(*PLANT_OUT) == before
        assert bits(before) == bits(b.real(*PLANT_OUT))
    assert a.set_real(tv, [-3.0, 2.0]) == OK
    assert a.real(*PLANT_OUT) == b.real(*PLANT_OUT)
    q = a.real("y[1]", "y[2]")
    assert q != [0.7, 1.5]


def test_controller_excitation_respects_tau_max(ctl, new):
    h = 0.001
    inst = initialized(new, ctl, real={"sample_time": h, "tau_max[1]": 5.0, "tau_max[2]": 5.0,
                                       "excitation_amplitude[1]": 3.0, "excitation_amplitude[2]": 2.0})
    ry, rt = inst.vrs(*Y), inst.vrs("tau_opt[1]", "tau_opt[2]")
    peak = [0.0, 0.0]
    for k in range(3000):
        y = y_of(k * h, a=(0.2, 0.15), w=(2 * math.pi, 5.0))
        assert inst.set_real(ry, y) == OK
        s, tau = inst.get_real(rt)
        assert s == OK
        assert all(abs(t) <= 5.0 for t in tau), (k, tau)
        peak = [max(p, abs(t)) for p, t in zip(peak, tau)]
        assert inst.do_step(k * h, h) == OK
    assert peak == [5.0, 5.0]  # the hold term does saturate: the limit was exercised
    assert inst.integer("mode") == [0]


def r_at(y):
    """The reference at the end-effector position of y (unit links): no tracking error."""
    q1, q12 = y[0], y[0] + y[1]
    return [math.cos(q1) + math.cos(q12), math.sin(q1) + math.sin(q12), 0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("law", [1, 2, 3, 4, 5, 6])
def test_controller_law_takes_over_after_the_excitation(ctl, new, law):
    # change detection off: on this made-up motion (a 10-sample window) it finds changes, which
    # it logs under logControl too
    inst = initialized(new, ctl, real={"excitation_time": 0.5, "settle_time": 0.2, "taper_time": 0.1, "change_threshold": 0.0},
                       integer={"law": law, "horizon": 2, "window": 10, "min_rank": 1})
    assert inst.set_debug_logging(True, ["logControl"]) == OK
    h = 0.01
    statuses, modes = [], []
    for k in range(100):
        y = y_of(k * h)
        assert inst.set_real(inst.vrs(*Y), y) == OK
        assert inst.set_real(inst.vrs(*[f"r[{i}]" for i in range(1, 7)]), r_at(y)) == OK
        inst.clear_log()
        statuses.append(inst.do_step(k * h, h))
        modes.append(inst.integer("mode")[0])
        s, tau = inst.get_real(inst.vrs("tau_opt[1]", "tau_opt[2]"))
        assert s == OK and all(math.isfinite(t) and abs(t) <= 200.0 for t in tau)
        if k == 50:  # the predictor in use has the rank of the last accepted window, not the current one
            [m] = inst.log
            assert re.fullmatch(r"t = 0\.500000 s: control law '%s' takes over \(predictor rank \d+\)"
                                % ("hinf", "h2", "robust", "hybrid", "impedance", "bias_removal")[law - 1], m.message), m.message
        else:
            assert inst.log == []
    # After a doStep to t_k+1 the outputs are the sample at t_k+1 (on the held inputs): the first
    # control sample is at t = 0.5 s, seen after the step from 0.49 s, and committed by the next.
    assert modes == [0] * 49 + [1] * 51
    assert statuses == [OK] * 100
    assert inst.integer("alarm") == [0]


@pytest.mark.parametrize("law", [4, 5])
def test_controller_force_loop_moves_the_reference_and_is_part_of_the_state(ctl, new, law):
    """hybrid (4) and impedance (5) with the end-effector pushing 30 N along x (the input f is
    the environment's force on it, -30 N): the published reference_offset follows the force
    loop of src/interaction.rs from the first control sample, and an FMU state taken in contact
    continues bit-identically (the offset is part of it)."""
    h, damping, stiffness, f_d = 0.01, 500.0, 300.0, 10.0
    inst = initialized(new, ctl, real={"excitation_time": 0.5, "settle_time": 0.2, "taper_time": 0.1, "f_desired[1]": f_d},
                       integer={"law": law, "horizon": 2, "window": 10, "min_rank": 1})
    assert inst.set_real(inst.vrs("f[1]", "f[2]"), [-30.0, 0.0]) == OK

    def step(k):
        y = y_of(k * h)
        assert inst.set_real(inst.vrs(*Y), y) == OK
        assert inst.set_real(inst.vrs(*[f"r[{i}]" for i in range(1, 7)]), r_at(y)) == OK
        assert inst.do_step(k * h, h) == OK
        return inst.real("reference_offset[1]", "reference_offset[2]")

    offsets = [step(k) for k in range(56)]
    assert offsets[:49] == [[0.0, 0.0]] * 49       # excitation: no loop
    p = 0.0
    for o in offsets[49:]:                          # control samples from t = 0.5 s, f held
        p = p - h * (30.0 - f_d) / damping if law == 4 else (p - h * 30.0 / damping) / (1.0 + h * stiffness / damping)
        assert o[0] == pytest.approx(p, rel=1e-12) and o[1] == 0.0, (o, p)
    s, state = inst.get_state()
    assert s == OK
    first = [step(k) for k in range(56, 66)]
    assert first[-1][0] < first[0][0] < 0.0         # still retreating
    assert inst.set_state(state) == OK
    assert [step(k) for k in range(56, 66)] == first
    assert inst.free_state(state) == OK


def test_controller_warning_within_a_multi_sample_step(ctl, new):
    inst = initialized(new, ctl, real={"excitation_time": 0.5, "settle_time": 0.2, "taper_time": 0.1})
    assert [inst.do_step(k * 0.1, 0.1) for k in range(10)] == [OK] * 4 + [WARNING] + [OK] * 5


def test_controller_warns_when_no_predictor_passed_the_rank_gate(ctl, new):
    """The default window (2i + j - 1 = 519 samples) cannot fill in 0.3 s of PRBS at 10 ms."""
    inst = initialized(new, ctl, real={"excitation_time": 0.5, "settle_time": 0.2, "taper_time": 0.1})
    h = 0.01
    for k in range(60):
        assert inst.set_real(inst.vrs(*Y), y_of(k * h)) == OK
        inst.clear_log()
        status = inst.do_step(k * h, h)
        if k == 49:
            assert status == WARNING
            [m] = inst.log
            assert "no predictor passed the rank gate (last rank 0 < min_rank 44)" in m.message
            assert "the controller stays in excitation mode" in m.message
        else:
            assert status == OK
    assert inst.integer("mode", "rank") == [0, 0]


# ---------------------------------------------------------------------------------------------
# FMPy's high-level wrapper on the same binaries
# ---------------------------------------------------------------------------------------------

def test_fmpy_fmu2slave_drives_both_fmus(libs):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    for m, lib in libs.items():
        h = SPEC[m]["h"]
        fmu = FMU2Slave(guid=lib.guid, unzipDirectory=lib.dir, modelIdentifier=lib.model_identifier, instanceName=m)
        fmu.instantiate()
        try:
            assert fmu.getTypesPlatform() == "default" and fmu.getVersion() == "2.0"
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
            [v] = fmu.getReal([lib.vr(SPEC[m]["output"])])
            assert math.isfinite(v)
            with pytest.raises(FMICallException) as e:
                fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=h)
            assert e.value.status == ERROR
            state = fmu.getFMUstate()
            data = fmu.serializeFMUstate(state)
            state2 = fmu.deSerializeFMUstate(data)
            fmu.setFMUstate(state2)
            fmu.freeFMUstate(state)
            fmu.freeFMUstate(state2)
            fmu.terminate()
        finally:
            fmu.fmi2FreeInstance(fmu.component)  # keep the library loaded (freeInstance would unload it)


# ---------------------------------------------------------------------------------------------
# A failure shows in the outputs, for masters that drop statuses (Ecos: docs/masters.md)
# ---------------------------------------------------------------------------------------------

def failure_outputs(inst):
    s, mode_alarm = inst.get_integer(inst.vrs("mode", "alarm"))
    assert s == OK
    s, tau = inst.get_real(inst.vrs("tau_opt[1]", "tau_opt[2]"))
    assert s == OK
    return mode_alarm, tau


def test_a_refused_step_shows_in_the_outputs_until_the_next_step(ctl, new):
    """A refused step did not happen: mode and alarm say so, the torque stays the one published
    (what the plant keeps applying, and what the next step commits)."""
    inst = initialized(new, ctl)
    assert inst.do_step(0.0, 0.01) == OK
    _, before = failure_outputs(inst)
    expect_error(inst, lambda: inst.do_step(5.0, 0.01), "is not where the last step ended")
    (mode, alarm), tau = failure_outputs(inst)
    assert mode == 3 and alarm & 4 and tau == before != [0.0, 0.0], (mode, alarm, tau, before)
    assert inst.do_step(0.01, 0.01) == OK
    (mode, alarm), tau = failure_outputs(inst)
    assert mode == 0 and not alarm & 4 and tau != [0.0, 0.0], (mode, alarm, tau)
    s, recorded = inst.get_real(inst.vrs("tau_recorded[1]", "tau_recorded[2]"))
    assert s == OK and recorded == before, "the step after the refused one commits the torque published before it"


def test_a_refused_initialization_shows_in_the_outputs(ctl, new):
    """fmi2ExitInitializationMode refused (an impossible parameter): the instance stays in
    initialization mode and mode/alarm show the refusal."""
    inst = new(ctl)
    assert inst.setup() == OK and inst.enter_init() == OK
    # each within its own range, together impossible (the PRBS would run for a negative time)
    assert inst.set_real(inst.vrs("settle_time", "excitation_time"), [5.0, 1.0]) == OK
    expect_error(inst, inst.exit_init, "excitation_time")
    # The getter still refuses to compute outputs from these parameters (fmi2Error), and
    # delivers the values held: the refusal.
    s, (mode, alarm) = inst.get_integer(inst.vrs("mode", "alarm"))
    assert s == ERROR and mode == 3 and alarm & 4, (s, mode, alarm)


def test_the_error_state_shows_in_the_outputs(ctl, new):
    inst = initialized(new, ctl)
    assert inst.do_step(0.0, 0.01) == OK
    # Inputs that overflow the operational state: the step fails, the instance is in error.
    assert inst.set_real(inst.vrs("y[3]", "y[4]"), [1e308, 1e308]) == OK
    expect_error(inst, lambda: inst.do_step(0.01, 0.01), "is not finite")
    (mode, alarm), tau = failure_outputs(inst)
    assert mode == 3 and alarm & 4 and tau == [0.0, 0.0], (mode, alarm, tau)
    expect_error(inst, lambda: inst.do_step(0.01, 0.01), "fmi2DoStep may not be called in state error")
