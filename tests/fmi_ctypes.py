"""Raw ctypes access to the FMI 2.0 Co-Simulation functions of an extracted FMU.

FMPy's `FMU2Slave` raises on every status above fmi2Warning and cannot pass NULL pointers, so
the API tests load `<unzipdir>/binaries/linux64/<modelIdentifier>.so` themselves, declare the 34
functions with their exact C signatures (`fmi2FunctionTypes.h`), and see every raw status.

`Library` is one loaded shared library; `Instance` is one fmi2Component with a logger that
records every message as a `LogMessage`. Every `Instance` method returns the raw fmi2Status
(with the values read, where there are any).

The logger is variadic in C (`fmt, ...`). These FMUs always call it with the format "%s" and
exactly one `char*` argument, so it is declared here with that one extra argument; on x86-64
System V (and AArch64 Linux) a variadic argument is passed in the same register as a fixed
one. The format string is recorded so that the tests can check it is "%s".
"""
from __future__ import annotations

import ctypes
import os
import struct
from ctypes import (
    CFUNCTYPE, POINTER, Structure, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p,
)
from dataclasses import dataclass

import fmpy

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
MODEL_EXCHANGE, CO_SIMULATION = 0, 1
# fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = range(4)

fmi2Component = c_void_p
fmi2FMUstate = c_void_p
fmi2ValueReference = c_uint
fmi2Real = c_double
fmi2Integer = c_int
fmi2Boolean = c_int
fmi2Status = c_int
fmi2String = c_char_p

LoggerType = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)
AllocateType = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FreeType = CFUNCTYPE(None, c_void_p)
StepFinishedType = CFUNCTYPE(None, c_void_p, c_int)


class CallbackFunctions(Structure):
    _fields_ = [
        ("logger", LoggerType),
        ("allocateMemory", AllocateType),
        ("freeMemory", FreeType),
        ("stepFinished", StepFinishedType),
        ("componentEnvironment", c_void_p),
    ]


P = POINTER
# name: (restype, argtypes)
SIGNATURES = {
    "fmi2GetTypesPlatform": (c_char_p, []),
    "fmi2GetVersion": (c_char_p, []),
    "fmi2SetDebugLogging": (fmi2Status, [fmi2Component, fmi2Boolean, c_size_t, P(fmi2String)]),
    "fmi2Instantiate": (fmi2Component, [fmi2String, c_int, fmi2String, fmi2String, P(CallbackFunctions), fmi2Boolean, fmi2Boolean]),
    "fmi2FreeInstance": (None, [fmi2Component]),
    "fmi2SetupExperiment": (fmi2Status, [fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real]),
    "fmi2EnterInitializationMode": (fmi2Status, [fmi2Component]),
    "fmi2ExitInitializationMode": (fmi2Status, [fmi2Component]),
    "fmi2Terminate": (fmi2Status, [fmi2Component]),
    "fmi2Reset": (fmi2Status, [fmi2Component]),
    "fmi2GetReal": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Real)]),
    "fmi2GetInteger": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Integer)]),
    "fmi2GetBoolean": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Boolean)]),
    "fmi2GetString": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2String)]),
    "fmi2SetReal": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Real)]),
    "fmi2SetInteger": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Integer)]),
    "fmi2SetBoolean": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Boolean)]),
    "fmi2SetString": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2String)]),
    "fmi2GetFMUstate": (fmi2Status, [fmi2Component, P(fmi2FMUstate)]),
    "fmi2SetFMUstate": (fmi2Status, [fmi2Component, fmi2FMUstate]),
    "fmi2FreeFMUstate": (fmi2Status, [fmi2Component, P(fmi2FMUstate)]),
    "fmi2SerializedFMUstateSize": (fmi2Status, [fmi2Component, fmi2FMUstate, P(c_size_t)]),
    "fmi2SerializeFMUstate": (fmi2Status, [fmi2Component, fmi2FMUstate, c_void_p, c_size_t]),
    "fmi2DeSerializeFMUstate": (fmi2Status, [fmi2Component, c_void_p, c_size_t, P(fmi2FMUstate)]),
    "fmi2GetDirectionalDerivative": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2ValueReference), c_size_t, P(fmi2Real), P(fmi2Real)]),
    "fmi2SetRealInputDerivatives": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Integer), P(fmi2Real)]),
    "fmi2GetRealOutputDerivatives": (fmi2Status, [fmi2Component, P(fmi2ValueReference), c_size_t, P(fmi2Integer), P(fmi2Real)]),
    "fmi2DoStep": (fmi2Status, [fmi2Component, fmi2Real, fmi2Real, fmi2Boolean]),
    "fmi2CancelStep": (fmi2Status, [fmi2Component]),
    "fmi2GetStatus": (fmi2Status, [fmi2Component, c_int, P(fmi2Status)]),
    "fmi2GetRealStatus": (fmi2Status, [fmi2Component, c_int, P(fmi2Real)]),
    "fmi2GetIntegerStatus": (fmi2Status, [fmi2Component, c_int, P(fmi2Integer)]),
    "fmi2GetBooleanStatus": (fmi2Status, [fmi2Component, c_int, P(fmi2Boolean)]),
    "fmi2GetStringStatus": (fmi2Status, [fmi2Component, c_int, P(fmi2String)]),
}
FMI2_FUNCTIONS = tuple(SIGNATURES)
assert len(FMI2_FUNCTIONS) == 34


class Library:
    """The shared library of one extracted FMU, with every FMI function prototyped."""

    def __init__(self, unzipdir, md=None):
        self.dir = str(unzipdir)
        self.md = md if md is not None else fmpy.read_model_description(self.dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.model_identifier = self.md.coSimulation.modelIdentifier
        self.guid = self.md.guid
        self.path = os.path.join(self.dir, "binaries", fmpy.platform, self.model_identifier + fmpy.sharedLibraryExtension)
        self.dll = ctypes.CDLL(self.path)
        for name, (restype, argtypes) in SIGNATURES.items():
            f = getattr(self.dll, name)
            f.restype = restype
            f.argtypes = argtypes
            setattr(self, name, f)
        self.dll.mfosc_model_description.restype = c_char_p
        self.dll.mfosc_model_description.argtypes = []

    def vr(self, name):
        return self.vars[name].valueReference

    def vrs_of_type(self, *types):
        """Value references of the variables of the given FMPy types ("Real", "Enumeration", ...)."""
        return [v.valueReference for v in self.md.modelVariables if v.type in types]

    def instantiate(self, name="inst", **kw):
        return Instance(self, name, **kw)


@dataclass
class LogMessage:
    instance_name: bytes | None
    status: int
    category: str
    message: str
    fmt: bytes | None
    env: int | None
    raw: bytes | None  # the argument as sent, before undoing the "##" escape


class Logger:
    """A logger callback recording every message it receives."""

    def __init__(self):
        self.messages: list[LogMessage] = []
        self.cfunc = LoggerType(self._log)

    def _log(self, env, instance_name, status, category, fmt, arg):
        # The FMU always sends fmt = "%s" with one argument; decode FMI's "##" escape.
        text = (arg or b"").decode("utf-8").replace("##", "#")
        self.messages.append(LogMessage(instance_name, status, (category or b"").decode(), text, fmt, env, arg))

    def callbacks(self, environment=None):
        cb = CallbackFunctions()
        cb.logger = self.cfunc
        cb.allocateMemory = AllocateType()  # NULL: canNotUseMemoryManagementFunctions
        cb.freeMemory = FreeType()
        cb.stepFinished = StepFinishedType()
        cb.componentEnvironment = environment
        return cb


def vr_array(vrs):
    return (fmi2ValueReference * len(vrs))(*vrs)


class Instance:
    """One fmi2Component; every method returns the raw status (and values, for getters)."""

    def __init__(self, lib: Library, name="inst", guid=None, fmu_type=CO_SIMULATION, logging_on=False,
                 environment=None, logger=None):
        self.lib = lib
        self.name = name
        self.logger = logger or Logger()
        self.callbacks = self.logger.callbacks(environment)
        resources = ("file://" + os.path.join(lib.dir, "resources")).encode()
        self.c = lib.fmi2Instantiate(
            None if name is None else name.encode(), fmu_type, (lib.guid if guid is None else guid).encode(),
            resources, byref(self.callbacks), 0, 1 if logging_on else 0)

    # -- bookkeeping ---------------------------------------------------------------------
    @property
    def log(self):
        return self.logger.messages

    def clear_log(self):
        self.logger.messages.clear()

    def messages(self, status=None):
        return [m.message for m in self.log if status is None or m.status == status]

    def last_error(self):
        errors = [m.message for m in self.log if m.status >= ERROR]
        return errors[-1] if errors else None

    def free(self):
        if self.c:
            self.lib.fmi2FreeInstance(self.c)
            self.c = None

    def vr(self, name):
        return self.lib.vr(name)

    def vrs(self, *names):
        return [self.vr(n) for n in names]

    # -- lifecycle -----------------------------------------------------------------------
    def setup(self, start=0.0, stop=None, tolerance=None):
        return self.lib.fmi2SetupExperiment(self.c, tolerance is not None, tolerance or 0.0, start,
                                            stop is not None, 0.0 if stop is None else stop)

    def enter_init(self):
        return self.lib.fmi2EnterInitializationMode(self.c)

    def exit_init(self):
        return self.lib.fmi2ExitInitializationMode(self.c)

    def terminate(self):
        return self.lib.fmi2Terminate(self.c)

    def reset(self):
        return self.lib.fmi2Reset(self.c)

    def do_step(self, t, h, no_set_prior=False):
        return self.lib.fmi2DoStep(self.c, t, h, 1 if no_set_prior else 0)

    def set_debug_logging(self, on, categories=()):
        arr = (fmi2String * len(categories))(*[c.encode() for c in categories]) if categories else None
        return self.lib.fmi2SetDebugLogging(self.c, 1 if on else 0, len(categories), arr)

    def initialize(self, real=None, integer=None, boolean=None, start=0.0):
        """setupExperiment, set parameters by name, enter and exit initialization; asserts OK."""
        assert self.setup(start) == OK, self.log
        self.set(real=real, integer=integer, boolean=boolean)
        assert self.enter_init() == OK, self.log
        assert self.exit_init() == OK, self.log

    def set(self, real=None, integer=None, boolean=None):
        for name, x in (real or {}).items():
            assert self.set_real([self.vr(name)], [x]) == OK, (name, self.log)
        for name, x in (integer or {}).items():
            assert self.set_integer([self.vr(name)], [x]) == OK, (name, self.log)
        for name, x in (boolean or {}).items():
            assert self.set_boolean([self.vr(name)], [x]) == OK, (name, self.log)

    # -- values --------------------------------------------------------------------------
    def get_real(self, vrs):
        out = (fmi2Real * len(vrs))(*([-12345.0] * len(vrs)))
        s = self.lib.fmi2GetReal(self.c, vr_array(vrs), len(vrs), out)
        return s, list(out)

    def get_integer(self, vrs):
        out = (fmi2Integer * len(vrs))(*([-12345] * len(vrs)))
        s = self.lib.fmi2GetInteger(self.c, vr_array(vrs), len(vrs), out)
        return s, list(out)

    def get_boolean(self, vrs):
        out = (fmi2Boolean * len(vrs))(*([-7] * len(vrs)))
        s = self.lib.fmi2GetBoolean(self.c, vr_array(vrs), len(vrs), out)
        return s, list(out)

    def set_real(self, vrs, values):
        return self.lib.fmi2SetReal(self.c, vr_array(vrs), len(vrs), (fmi2Real * len(values))(*values))

    def set_integer(self, vrs, values):
        return self.lib.fmi2SetInteger(self.c, vr_array(vrs), len(vrs), (fmi2Integer * len(values))(*values))

    def set_boolean(self, vrs, values):
        return self.lib.fmi2SetBoolean(self.c, vr_array(vrs), len(vrs), (fmi2Boolean * len(values))(*[int(v) for v in values]))

    def real(self, *names):
        """Values of Real variables by name; asserts the call returns OK."""
        s, v = self.get_real(self.vrs(*names))
        assert s == OK, (names, self.log)
        return v

    def integer(self, *names):
        s, v = self.get_integer(self.vrs(*names))
        assert s == OK, (names, self.log)
        return v

    def boolean(self, *names):
        s, v = self.get_boolean(self.vrs(*names))
        assert s == OK, (names, self.log)
        return v

    # -- FMU state -----------------------------------------------------------------------
    def get_state(self, state=None):
        """fmi2GetFMUstate into `state` (a c_void_p, new if None); returns (status, state)."""
        state = fmi2FMUstate() if state is None else state
        return self.lib.fmi2GetFMUstate(self.c, byref(state)), state

    def set_state(self, state):
        return self.lib.fmi2SetFMUstate(self.c, state)

    def free_state(self, state):
        return self.lib.fmi2FreeFMUstate(self.c, byref(state))

    def serialize(self, state):
        """(status, bytes) of fmi2SerializedFMUstateSize + fmi2SerializeFMUstate."""
        size = c_size_t(0)
        s = self.lib.fmi2SerializedFMUstateSize(self.c, state, byref(size))
        if s != OK:
            return s, None
        buf = ctypes.create_string_buffer(size.value)
        s = self.lib.fmi2SerializeFMUstate(self.c, state, buf, size.value)
        return s, buf.raw

    def deserialize(self, data: bytes, state=None):
        state = fmi2FMUstate() if state is None else state
        buf = ctypes.create_string_buffer(data, len(data)) if data else None
        s = self.lib.fmi2DeSerializeFMUstate(self.c, buf, len(data), byref(state))
        return s, state

    # -- status --------------------------------------------------------------------------
    def real_status(self, kind=LAST_SUCCESSFUL_TIME):
        v = fmi2Real(-1.0)
        return self.lib.fmi2GetRealStatus(self.c, kind, byref(v)), v.value

    def boolean_status(self, kind=TERMINATED):
        v = fmi2Boolean(-7)
        return self.lib.fmi2GetBooleanStatus(self.c, kind, byref(v)), v.value


def bits(values):
    """The exact bit patterns of a list of floats (for bit-identical comparisons, NaN-safe)."""
    return struct.pack(f"<{len(values)}d", *values)
