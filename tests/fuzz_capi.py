"""A seeded, stateful fuzzer of the FMI 2.0 Co-Simulation C API of the project's FMUs.

What it does
------------
A *case* is a random sequence of 20 to 200 FMI calls (`Generator`), drawn from the model
descriptions of every FMU under test (value references, types, start, min, max, causality,
enumeration items, log categories), over several instances of every FMU loaded in one process:
all 34 functions, in legal and illegal orders, with arguments from valid and invalid domains
(unknown and wrongly typed value references, NULL arrays, NaN and infinite Reals, values beyond
min and max, huge Integer parameters, steps that do not start at the current time or are no
multiple of the sample time, FMU states of another instance or another FMU, truncated,
corrupted or forged serialized states with their checksum recomputed, ...). The generator keeps
a model of each instance's FMI state so that most calls are legal and the sequences get deep
(initialized, stepped into the control phase, saved, restored, serialized); a case "flavor"
decides whether parameter values stay in their valid domain or not.

Undefined behaviour by the standard is excluded: no call on a freed instance or a freed FMU
state (nor on the states of a freed instance: the FMU frees them with it), no array shorter
than its length argument, no call into an unloaded library.

Every case runs in a child process (forked from a "zygote" server that has parsed the model
descriptions but never loaded an FMU binary) with a time limit (5 s by default) and an
address-space limit (so that a runaway allocation fails at once instead of swapping).
A failure is:

- ``crash:SIG...``   the child died by a signal (SIGABRT: a Rust abort, e.g. a failed allocation);
- ``hang``           the case did not finish within the time limit (the call it was in is named);
- ``bad_status``     a function returned a status outside 0..4;
- ``nonfinite``      a getter (fmi2GetReal, fmi2GetRealStatus, ...) returned a NaN or infinite
                     Real with fmi2OK or fmi2Warning;
- ``silent_error``   a call on a live instance of the same FMU (with a logger) returned
                     fmi2Error or fmi2Fatal without logging a message;
- ``restore_mismatch``  fmi2SetFMUstate returned OK, but the instance does not read back as the
                     state was when it was saved (all Real, Integer, Boolean variables and the
                     last successful time, bit for bit, and the status of each getter);
- ``refusal_changed_instance``  fmi2SetFMUstate refused a state (fmi2Error) but the instance no
                     longer reads as before the call;
- ``unstable_read``  two probes of all variables in a row, with no call in between, differ (e.g. a
                     getter fails with fmi2Error, then returns stale values with fmi2OK);
- ``unreadable_after_restore``  fmi2SetFMUstate returned OK and a getter then fails for another
                     reason than the state machine (a forged state the FMU accepted);
- ``fatal``          a call returned fmi2Fatal: a panic caught at the boundary (the host survives,
                     the instance is lost; a panic is an internal error). FUZZ_ALLOW_FATAL=1
                     accepts them;
- ``harness``        the executor itself raised (a bug of this file).

On a failure the case is shrunk (truncation after the failing call, removal of every other
instance's calls, then delta debugging over the call list) to a minimal reproducer that fails
the same way (same kind, same function, same FMU), printed as a short Python snippet: the exact
lines the child executed (see `render`), runnable from the repository root.

Used by tests/test_fuzz.py (short seeded run, regression tests) and scripts/fuzz.py (long run).
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import random
import resource
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback
import xml.etree.ElementTree as ET
import zipfile
from concurrent.futures import ThreadPoolExecutor
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p, create_string_buffer
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from fmi_ctypes import (  # noqa: E402
    CO_SIMULATION, ERROR, FATAL, LAST_SUCCESSFUL_TIME, OK, WARNING, CallbackFunctions, Instance, Library,
    Logger, LogMessage, fmi2FMUstate, vr_array, bits,
)

# A hang is a call that does not return. The watchdogs must exceed the slowest legitimate call:
# one fmi2DoStep may run MAX_INTERNAL_STEPS = 100 000 RK4 substeps (fmi2/src/instance.rs), 3.5 s
# on the UR5 plant on an idle core of this machine, and the suite runs beside another test worker.
DEFAULT_TIMEOUT = 30.0                    # seconds per case (up to 200 calls)
ALLOW_FATAL = os.environ.get("FUZZ_ALLOW_FATAL") == "1"   # fmi2Fatal (a caught panic) is a failure unless set
DEFAULT_MEMORY_LIMIT = 4 << 30          # bytes of address space per child
SHRINK_TIMEOUT = 12.0                     # a hang reproduces if the call runs past this while shrinking
STATUS_NAMES = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}

# =============================================================================================
# Model descriptions
# =============================================================================================


@dataclass
class Var:
    name: str
    vr: int
    type: str                 # Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    start: object = None
    min: float | int | None = None
    max: float | int | None = None
    items: list = field(default_factory=list)   # enumeration item values


@dataclass
class FmuDesc:
    path: str
    model_identifier: str
    guid: str
    vars: list
    log_categories: list
    step: float               # DefaultExperiment stepSize (or 1e-3)

    def of(self, *types, causality=None):
        return [v for v in self.vars if v.type in types and (causality is None or v.causality in causality)]

    def by_name(self, name):
        for v in self.vars:
            if v.name == name:
                return v
        return None

    @property
    def sample_var(self):
        return self.by_name("sample_time")


def _num(text, kind):
    if text is None:
        return None
    if kind == "Real":
        return float(text)
    if kind == "Boolean":
        return 1 if text in ("true", "1") else 0
    if kind in ("Integer", "Enumeration"):
        return int(text)
    return text


def read_description(fmu_path) -> FmuDesc:
    """The parts of an .fmu's modelDescription.xml the fuzzer needs (read from the zip)."""
    with zipfile.ZipFile(fmu_path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    enum_items = {}
    for st in root.iter("SimpleType"):
        e = st.find("Enumeration")
        if e is not None:
            enum_items[st.get("name")] = [int(i.get("value")) for i in e.findall("Item")]
    vars_ = []
    for sv in root.iter("ScalarVariable"):
        t = next(iter(sv))
        kind = t.tag
        vars_.append(Var(
            name=sv.get("name"), vr=int(sv.get("valueReference")), type=kind,
            causality=sv.get("causality", "local"), variability=sv.get("variability", "continuous"),
            start=_num(t.get("start"), kind), min=_num(t.get("min"), "Real" if kind == "Real" else "Integer"),
            max=_num(t.get("max"), "Real" if kind == "Real" else "Integer"),
            items=enum_items.get(t.get("declaredType"), []),
        ))
    cats = [c.get("name") for c in root.iter("Category")]
    de = root.find("DefaultExperiment")
    step = float(de.get("stepSize")) if de is not None and de.get("stepSize") else 1e-3
    cs = root.find("CoSimulation")
    return FmuDesc(str(fmu_path), cs.get("modelIdentifier"), root.get("guid"), vars_, cats, step)


# =============================================================================================
# Helpers available to the executed lines (and to a reproducer snippet: `from fuzz_capi import *`)
# =============================================================================================

_EXTRACTED = {}   # fmu path -> (unzip dir, fmpy model description), filled by the zygote before forking


def load(fmu_path):
    """Load an FMU's binary with every FMI function prototyped (fmi_ctypes.Library)."""
    key = str(Path(fmu_path).resolve()) if not os.path.isabs(str(fmu_path)) else str(fmu_path)
    if key not in _EXTRACTED:
        import fmpy
        d = fmpy.extract(key)
        _EXTRACTED[key] = (d, fmpy.read_model_description(d))
    d, md = _EXTRACTED[key]
    return Library(d, md)


def unload(lib):
    """dlclose the library (after all its instances are freed: what an importer does)."""
    import _ctypes
    _ctypes.dlclose(lib.dll._handle)


class SafeLogger(Logger):
    """fmi_ctypes.Logger that never raises inside the callback (undecodable text is replaced)."""

    def _log(self, env, instance_name, status, category, fmt, arg):
        text = (arg or b"").decode("utf-8", "replace").replace("##", "#")
        self.messages.append(LogMessage(instance_name, status, (category or b"").decode("utf-8", "replace"), text, fmt, env, arg))


class Inst:
    """An fmi2Component made by `instantiate`, with its callbacks and recorded log."""

    def __init__(self, lib, c, logger, callbacks, has_logger):
        self.lib, self.c, self.logger, self.callbacks, self.has_logger = lib, c, logger, callbacks, has_logger

    @property
    def log(self):
        return self.logger.messages


BAD_GUID = "{00000000-0000-0000-0000-000000000000}"


def instantiate(lib, name, guid=None, fmu_type=CO_SIMULATION, resources="ok", callbacks="logger", visible=0, logging_on=0):
    """fmi2Instantiate with the given variations; returns an Inst (its .c may be None).
    name: str, None or bytes; guid: None (the right one), a string, or "null"; resources: "ok",
    "null" or a string; callbacks: "logger" (recording), "nolog" (every callback NULL), "null"."""
    logger = SafeLogger()
    if callbacks == "null":
        cb, pcb = None, None
    else:
        cb = logger.callbacks() if callbacks == "logger" else CallbackFunctions()
        pcb = byref(cb)
    if isinstance(name, str):
        name = name.encode()
    g = lib.guid if guid is None else guid
    g = None if g == "null" else g.encode()
    if resources == "ok":
        res = ("file://" + os.path.join(lib.dir, "resources")).encode()
    elif resources == "null":
        res = None
    else:
        res = resources.encode()
    c = lib.fmi2Instantiate(name, fmu_type, g, res, pcb, visible, logging_on)
    return Inst(lib, c, logger, cb, callbacks == "logger")


def serialize(lib, c, s):
    """fmi2SerializedFMUstateSize, then fmi2SerializeFMUstate into a buffer of that size:
    (status of the first call that is not OK, or OK; the bytes or None)."""
    size = c_size_t(0)
    st = lib.fmi2SerializedFMUstateSize(c, s, byref(size))
    if st not in (OK, WARNING):
        return st, None
    buf = create_string_buffer(max(size.value, 1))
    st2 = lib.fmi2SerializeFMUstate(c, s, buf, size.value)
    return (st2 if st2 != OK else st), (buf.raw[:size.value] if st2 in (OK, WARNING) else None)


FAKE_MEMORY = create_string_buffer(1 << 16)
FAKE = c_void_p(ctypes.addressof(FAKE_MEMORY))  # zeroed memory: neither an instance nor a state


def reals(*v):
    return (c_double * len(v))(*v)


def ints(*v):
    return (c_int * len(v))(*v)


def strs(*v):
    return (c_char_p * len(v))(*[None if s is None else s.encode() for s in v])


def fnv1a64(data: bytes, h=0xCBF29CE484222325) -> int:
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def fix_checksum(b: bytes) -> bytes:
    """Recompute the trailing 64-bit FNV-1a checksum (little endian) of a serialized state."""
    return b[:-8] + struct.pack("<Q", fnv1a64(b[:-8])) if len(b) >= 8 else b


def varint(n: int) -> bytes:
    out = bytearray()
    n &= (1 << 70) - 1
    while True:
        byte = n & 0x7F
        n >>= 7
        if n:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def varint_len(b: bytes, pos: int) -> int:
    n = 0
    while pos + n < len(b) and n < 10:
        n += 1
        if b[pos + n - 1] < 0x80:
            break
    return max(n, 1)


def forge_varint(b: bytes, pos: int, value: int, fix=True) -> bytes:
    """Replace the (postcard) varint at byte `pos` by `value`; recompute the checksum if `fix`."""
    pos = min(max(pos, 0), max(len(b) - 9, 0))
    out = b[:pos] + varint(value) + b[pos + varint_len(b, pos):]
    return fix_checksum(out) if fix else out


def flip(b: bytes, pos: int, fix=False) -> bytes:
    pos = min(max(pos, 0), len(b) - 1)
    out = b[:pos] + bytes([b[pos] ^ 0xFF]) + b[pos + 1:]
    return fix_checksum(out) if fix else out


def varint_after(b: bytes, anchor: bytes, index: int, nonzero_next=True):
    """Position of the index-th varint after the last occurrence of `anchor` followed by a
    nonzero byte (the anchor's first occurrences are in the value store, followed by doubles)."""
    p, found = -1, -1
    while True:
        p = b.find(anchor, p + 1)
        if p < 0:
            break
        q = p + len(anchor)
        if q < len(b) and (b[q] != 0 or not nonzero_next):
            found = q
    if found < 0:
        return None
    for _ in range(index):
        found += varint_len(b, found)
    return found


def probe(inst):
    """Everything a master can read of an instance: (status, exact bytes) of fmi2GetReal,
    fmi2GetInteger, fmi2GetBoolean over all variables of their type, and of the last successful
    time (fmi2GetRealStatus). Used to compare an instance with a saved state."""
    return probe_full(inst)[0]


def probe_full(inst):
    lib, c = inst.lib, inst.c
    vs = lib.md.modelVariables
    out, nonfinite, messages = [], [], []
    for kind, ctype, fn in (("R", c_double, lib.fmi2GetReal), ("I", c_int, lib.fmi2GetInteger),
                            ("B", c_int, lib.fmi2GetBoolean)):
        vrs = [v.valueReference for v in vs if {"R": ("Real",), "I": ("Integer", "Enumeration"), "B": ("Boolean",)}[kind].__contains__(v.type)]
        if not vrs:
            continue
        n0 = len(inst.log)
        arr = (ctype * len(vrs))()
        s = fn(c, vr_array(vrs), len(vrs), arr)
        messages.append((s, len(inst.log) > n0, [m.message for m in inst.log[n0:]], fn.__name__))
        vals = list(arr)
        if kind == "R" and s in (OK, WARNING):
            names = {v.valueReference: v.name for v in vs}
            nonfinite += [(names[vr], x) for vr, x in zip(vrs, vals) if not math.isfinite(x)]
        out.append((kind, s, (bits(vals) if kind == "R" else bytes(struct.pack(f"<{len(vals)}i", *vals))) if s in (OK, WARNING) else None))
    t = c_double(-1.0)
    n0 = len(inst.log)
    s = lib.fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, byref(t))
    out.append(("T", s, bits([t.value]) if s == OK else None))
    if s in (OK, WARNING) and not math.isfinite(t.value):
        nonfinite.append(("lastSuccessfulTime", t.value))
    messages.append((s, len(inst.log) > n0, [m.message for m in inst.log[n0:]], "fmi2GetRealStatus"))
    return tuple(out), nonfinite, messages


def describe_probe_difference(lib, a, b):
    """Human-readable first differences between two probes."""
    if a is None or b is None:
        return "no probe"
    vs = lib.md.modelVariables
    names = {"R": [v.name for v in vs if v.type == "Real"], "I": [v.name for v in vs if v.type in ("Integer", "Enumeration")],
             "B": [v.name for v in vs if v.type == "Boolean"], "T": ["lastSuccessfulTime"]}
    diffs = []
    for (k, sa, va), (_, sb, vb) in zip(a, b):
        if sa != sb:
            diffs.append(f"{k}: status {sa} -> {sb}")
            continue
        if va == vb or va is None or vb is None:
            continue
        fmt = "d" if k in ("R", "T") else "i"
        xa = struct.unpack(f"<{len(va) // (8 if fmt == 'd' else 4)}{fmt}", va)
        xb = struct.unpack(f"<{len(vb) // (8 if fmt == 'd' else 4)}{fmt}", vb)
        for n, p, q in zip(names[k], xa, xb):
            if struct.pack(f"<{fmt}", p) != struct.pack(f"<{fmt}", q):
                diffs.append(f"{n}: {p!r} -> {q!r}")
    return "; ".join(diffs[:6]) + (f" (+{len(diffs) - 6} more)" if len(diffs) > 6 else "")


# =============================================================================================
# Case generation
# =============================================================================================

HUGE_INTS = [1000, 5000, 65536, 1 << 20, 16777216, 1000000000, 2**31 - 1]
BIG_VARINTS = [1000, 16777216, 10**9, 2**31 - 1, 2**32 + 5, 2**40, 2**62, 2**64 - 1]
BAD_REALS = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 5e-324, -5e-324, 0.0, -0.0, -1.0, 1e-300, 1e300, 1e30, -1e30]


class Generator:
    """Seeded generator of one case: a list of call dicts (JSON-able), see `render` for their
    meaning. It tracks the expected FMI state of every instance to keep most calls legal."""

    def __init__(self, fmus: list[FmuDesc], primary: int, seed: int, min_calls=20, max_calls=200):
        self.fmus = fmus
        self.primary = primary
        self.rng = random.Random(seed)
        self.seed = seed
        self.n_calls = self.rng.randint(min_calls, max_calls)
        # Case flavor: "valid" keeps parameter values in their valid domain (the errors come from
        # orders, references and arguments); "wild" also sets extreme values.
        self.wild = self.rng.random() < 0.4
        self.insts = {}       # id -> dict(fmu, state, alive, logger)
        self.states = {}      # id -> dict(fmu, owner, alive)
        self.bufs = {}        # id -> dict(fmu)
        self.next_id = 0
        self.calls = []

    # -- bookkeeping -------------------------------------------------------------------------
    def new_id(self):
        self.next_id += 1
        return self.next_id - 1

    def alive(self, fmu=None):
        return [i for i, d in self.insts.items() if d["alive"] and (fmu is None or d["fmu"] == fmu)]

    def live_states(self, owner=None, fmu=None):
        return [s for s, d in self.states.items() if d["alive"] and (owner is None or d["owner"] == owner)
                and (fmu is None or d["fmu"] == fmu)]

    def emit(self, call):
        self.calls.append(call)

    # -- values ------------------------------------------------------------------------------
    def real_value(self, v: Var, wild):
        r = self.rng
        if v.causality == "input":
            if wild and r.random() < 0.25:
                return r.choice(BAD_REALS)
            return round(r.uniform(-3, 3), 6) if r.random() < 0.9 else r.choice([0.0, 10.0, -10.0, 1e3])
        if wild and r.random() < 0.5:
            choice = r.random()
            if choice < 0.5:
                return r.choice(BAD_REALS)
            if v.min is not None and choice < 0.7:
                return r.choice([v.min, math.nextafter(v.min, -math.inf), v.min - 1.0])
            if v.max is not None and choice < 0.85:
                return r.choice([v.max, math.nextafter(v.max, math.inf), v.max + 1.0])
            return (v.start or 1.0) * r.choice([1e-9, 1e-3, 1e3, 1e9, -1.0])
        start = v.start if isinstance(v.start, float) else 1.0
        if r.random() < 0.5:
            return start
        x = start * r.choice([0.5, 0.8, 0.9, 1.1, 1.25, 2.0]) if start else r.choice([0.0, 0.1, 1.0])
        if v.min is not None:
            x = max(x, v.min)
        if v.max is not None:
            x = min(x, v.max)
        return x

    def int_value(self, v: Var, wild):
        r = self.rng
        if v.type == "Enumeration" and v.items:
            if wild and r.random() < 0.4:
                return r.choice([0, -1, max(v.items) + 1, 2**31 - 1, -2**31])
            return r.choice(v.items)
        if wild and r.random() < 0.6:
            pool = HUGE_INTS + [0, -1, -2**31, 2**31 - 1]
            if v.min is not None:
                pool += [v.min - 1, v.min]
            if v.max is not None:
                pool += [v.max, v.max + 1]
            return r.choice(pool)
        start = v.start if isinstance(v.start, int) else 1
        lo = v.min if v.min is not None else 0
        # Valid domain: near the start value, kept small (large values are legal but slow).
        cands = [start, start + 1, max(lo, start - 1), max(lo, start // 2), lo, lo + 1, r.randint(lo, max(lo, min(2 * start + 2, lo + 50)))]
        x = r.choice(cands)
        if v.max is not None:
            x = min(x, v.max)
        return x

    def bool_value(self, wild):
        if wild and self.rng.random() < 0.2:
            return self.rng.choice([2, -1, 255])
        return self.rng.choice([0, 1])

    # -- instance references -----------------------------------------------------------------
    def pick_inst(self):
        """(fmu, c-reference, instance id or None) for a call: mostly a live instance with its
        own FMU; sometimes NULL, fake memory, or an instance of another FMU."""
        r = self.rng
        live = self.alive()
        x = r.random()
        if not live or x < 0.02:
            return self.rng.randrange(len(self.fmus)), None, None
        if x < 0.035:
            return self.rng.randrange(len(self.fmus)), "fake", None
        i = r.choice(live)
        f = self.insts[i]["fmu"]
        if x < 0.05 and len(self.fmus) > 1:
            other = r.choice([k for k in range(len(self.fmus)) if k != f])
            return other, {"i": i}, i
        return f, {"i": i}, i

    # -- the case ----------------------------------------------------------------------------
    def generate(self):
        r = self.rng
        # Start with one instance of the primary FMU (most cases exercise it).
        self.op_instantiate(self.primary, normal=True)
        while len(self.calls) < self.n_calls - 3:
            live = self.alive()
            if not live or (len(live) < 4 and r.random() < 0.03):
                f = self.primary if r.random() < 0.75 else r.randrange(len(self.fmus))
                self.op_instantiate(f, normal=r.random() < 0.85)
                continue
            if r.random() < 0.006:
                self.emit({"op": r.choice(["platform", "version"]), "fmu": r.randrange(len(self.fmus))})
                continue
            fmu, cref, i = self.pick_inst()
            st = self.insts[i]["state"] if i is not None else "none"
            self.op_for_state(fmu, cref, i, st)
        # Teardown: free states (sometimes), free instances (mostly), unload (sometimes).
        for i in self.alive():
            if r.random() < 0.5:
                for s in self.live_states(owner=i):
                    self.emit({"op": "free_state", "fmu": self.insts[i]["fmu"], "c": {"i": i}, "s": s})
                    self.states[s]["alive"] = False
            if r.random() < 0.9:
                self.emit({"op": "free", "fmu": self.insts[i]["fmu"], "c": {"i": i}})
                self.mark_freed(i)
        if r.random() < 0.3:
            for f in range(len(self.fmus)):
                if not self.alive(f):
                    self.emit({"op": "unload", "fmu": f})
        return self.calls

    def mark_freed(self, i):
        self.insts[i]["alive"] = False
        for s, d in self.states.items():
            if d["owner"] == i:
                d["alive"] = False

    def op_instantiate(self, f, normal):
        r = self.rng
        i = self.new_id()
        call = {"op": "instantiate", "fmu": f, "id": i, "name": f"c{i}", "logging": r.choice([0, 1])}
        ok = True
        if not normal:
            v = r.random()
            if v < 0.15:
                call["guid"] = BAD_GUID; ok = False
            elif v < 0.25:
                call["guid"] = "null"; ok = False
            elif v < 0.35:
                call["type"] = r.choice([0, 2, -1]); ok = False
            elif v < 0.45:
                call["name"] = r.choice([None, "", "bad_utf8"]); ok = False
            elif v < 0.6:
                call["resources"] = r.choice(["null", "garbage://x", "file:///nonexistent"])
            elif v < 0.75:
                call["callbacks"] = "nolog"
            elif v < 0.8:
                call["callbacks"] = "null"; ok = False
            else:
                call["visible"] = 1
        self.emit(call)
        self.insts[i] = {"fmu": f, "state": "instantiated" if ok else "null", "alive": True}
        if self.insts[i]["state"] == "null":
            self.insts[i]["state"] = "instantiated"  # calls on it pass NULL (the executor knows)

    def op_for_state(self, fmu, cref, i, st):
        r = self.rng
        legal = r.random() < 0.85
        desc = self.fmus[fmu]
        # What to do, by expected state (weights), legal or not.
        menus = {
            "instantiated": [("setup", 4), ("set_param", 6), ("enter", 3), ("preset", 2), ("set_input", 1), ("debug", 1)],
            "init": [("set_param", 3), ("preset", 1), ("set_input", 3), ("get", 3), ("exit", 4), ("get_state", 1), ("reread", 0.7)],
            "step": [("step", 14), ("set_input", 5), ("get", 5), ("get_state", 2), ("set_state", 2), ("serialize", 1.5),
                     ("deserialize", 1.5), ("size", 0.5), ("free_state", 0.7), ("status", 1), ("terminate", 0.3),
                     ("reset", 0.3), ("debug", 0.3), ("set_param", 0.5), ("reread", 0.7)],
            "terminated": [("get", 3), ("reset", 2), ("free", 2), ("get_state", 1), ("status", 1)],
            "error": [("reset", 3), ("get", 2), ("free", 1), ("get_state", 1)],
            "none": [("step", 1), ("get", 1), ("set_input", 1), ("setup", 1), ("free", 1), ("get_state", 1), ("status", 1)],
        }
        everything = ["setup", "enter", "exit", "step", "terminate", "reset", "get", "set_param", "set_input", "get_state",
                      "set_state", "free_state", "size", "serialize", "deserialize", "status", "debug", "dd", "ider", "oder",
                      "cancel", "free", "get_string", "set_string"]
        if legal and st in menus:
            names, weights = zip(*menus[st])
            what = r.choices(names, weights)[0]
        else:
            what = r.choice(everything)
        c = cref
        base = {"fmu": fmu, "c": c}
        if what == "setup":
            call = dict(base, op="setup", tol_def=0, tol=0.0, start=0.0, stop_def=0, stop=0.0)
            if r.random() < 0.3:
                call.update(tol_def=1, tol=r.choice([1e-6, 1e-4]))
            if r.random() < 0.2:
                call.update(stop_def=1, stop=r.choice([1.0, 20.0, 100.0]))
            if r.random() < 0.15:
                call["start"] = r.choice([0.5, 1.0, 1e3])
            if (self.wild or not legal) and r.random() < 0.4:
                k = r.choice(["tol", "start", "stop", "order"])
                if k == "tol":
                    call.update(tol_def=1, tol=r.choice([float("nan"), float("inf"), -1.0, 0.0, -float("inf")]))
                elif k == "start":
                    call["start"] = r.choice([float("nan"), float("inf"), -float("inf"), 1e300, -1.0])
                elif k == "stop":
                    call.update(stop_def=1, stop=r.choice([float("nan"), -1.0, float("inf"), 0.0]))
                else:
                    call.update(start=1.0, stop_def=1, stop=0.5)
            self.emit(call)
        elif what == "enter":
            self.emit(dict(base, op="enter"))
            if i is not None and st == "instantiated":
                self.insts[i]["state"] = "init"
        elif what == "exit":
            self.emit(dict(base, op="exit"))
            if i is not None and st == "init":
                self.insts[i]["state"] = "step"
        elif what == "terminate":
            self.emit(dict(base, op="terminate"))
            if i is not None and st == "step":
                self.insts[i]["state"] = "terminated"
        elif what == "reset":
            self.emit(dict(base, op="reset"))
            if i is not None:
                self.insts[i]["state"] = "instantiated"
        elif what == "free":
            if i is None or cref in (None, "fake"):
                self.emit(dict(base, op="free"))
            else:
                self.emit(dict(base, op="free"))
                if self.insts[i]["fmu"] == fmu:
                    self.mark_freed(i)
        elif what == "step":
            self.emit(dict(base, op="step", **self.step_args(desc, legal)))
        elif what == "preset":
            self.preset(base, desc)
        elif what in ("set_param", "set_input"):
            self.op_set(base, desc, what, legal)
        elif what == "get":
            self.op_get(base, desc, legal)
        elif what in ("get_string", "set_string"):
            vrs = self.vrs_any(desc, r.randint(0, 3))
            call = dict(base, op=what, vrs=vrs)
            if what == "set_string":
                call["values"] = [r.choice(["abc", "", None]) for _ in vrs] if r.random() < 0.9 else None
            self.emit(call)
        elif what == "get_state":
            into = None
            if i is not None and r.random() < 0.25:
                mine = self.live_states(owner=i)
                if mine:
                    into = r.choice(mine)
            if into is None:
                into = self.new_id()
                owner = i if (i is not None and self.insts[i]["fmu"] == fmu and cref not in (None, "fake")) else None
                self.states[into] = {"fmu": fmu, "owner": owner, "alive": owner is not None}
            self.emit(dict(base, op="get_state", s=into, null_ptr=r.random() < 0.03))
        elif what == "set_state":
            self.emit(dict(base, op="set_state", s=self.pick_state(i, fmu)))
        elif what == "free_state":
            s = self.pick_state(i, fmu)
            self.emit(dict(base, op="free_state", s=s))
            # Assume it works when it is the instance's own state.
            if isinstance(s, int) and i is not None and self.states[s]["owner"] == i:
                self.states[s]["alive"] = False
        elif what == "size":
            self.emit(dict(base, op="size", s=self.pick_state(i, fmu), null_out=r.random() < 0.05))
        elif what == "serialize":
            b = self.new_id()
            self.bufs[b] = {"fmu": fmu}
            size = "exact" if r.random() < 0.8 else r.choice(["short", "zero", "null", "long"])
            self.emit(dict(base, op="serialize", s=self.pick_state(i, fmu), buf=b, size=size))
        elif what == "deserialize":
            self.op_deserialize(base, i, fmu)
        elif what == "status":
            which = r.choice(["", "Real", "Real", "Integer", "Boolean", "String"])
            kind = r.choice([0, 1, 2, 3]) if r.random() < 0.85 else r.choice([4, -1, 99])
            if which == "Real" and r.random() < 0.6:
                kind = LAST_SUCCESSFUL_TIME
            if which == "Boolean" and r.random() < 0.6:
                kind = 3
            self.emit(dict(base, op="status", which=which, kind=kind, null_out=r.random() < 0.05))
        elif what == "debug":
            on = r.choice([0, 1])
            x = r.random()
            if x < 0.6:
                cats = r.sample(desc.log_categories, r.randint(0, min(3, len(desc.log_categories))))
            elif x < 0.8:
                cats = ["noSuchCategory"]
            elif x < 0.9:
                cats = [None]
            else:
                cats = "null"  # NULL array with n > 0
            self.emit(dict(base, op="debug", on=on, cats=cats))
        elif what == "dd":
            self.emit(dict(base, op="dd", nu=r.randint(0, 2), nz=r.randint(0, 2), null=r.random() < 0.3))
        elif what in ("ider", "oder"):
            self.emit(dict(base, op=what, vrs=self.vrs_any(desc, r.randint(0, 2))))
        elif what == "cancel":
            self.emit(dict(base, op="cancel"))
        elif what == "reread":
            if cref not in (None, "fake") and i is not None and self.insts[i]["fmu"] == fmu:
                self.emit(dict(base, op="reread"))

    def pick_state(self, i, fmu):
        r = self.rng
        x = r.random()
        if x < 0.04:
            return None
        if x < 0.07:
            return "fake"
        mine = self.live_states(owner=i) if i is not None else []
        others = [s for s in self.live_states() if s not in mine]
        if mine and (x < 0.85 or not others):
            return r.choice(mine)
        if others:
            return r.choice(others)
        return None

    def step_args(self, desc: FmuDesc, legal):
        r = self.rng
        args = {"t": {"now": 0.0}, "h": {"samples": 1}, "nsp": r.choice([0, 0, 0, 1])}
        x = r.random()
        if x < 0.75:
            pass
        elif x < 0.92:
            args["h"] = {"samples": r.choice([2, 3, 5, 10, 20, 50, 100])}
        else:
            args["h"] = {"samples": r.choice([0.5, 1.5, 1.0000001])}
        if not legal or (self.wild and r.random() < 0.2):
            k = r.random()
            if k < 0.4:
                args["h"] = {"abs": r.choice([0.0, -0.01, float("nan"), float("inf"), 1e6, 1e9, 1e-12, 1e300, 5e-324])}
            elif k < 0.8:
                args["t"] = {"now": r.choice([1.0, -0.01, 1e-3, 0.5e-9])} if r.random() < 0.7 else {"abs": r.choice([float("nan"), float("inf"), -1e300])}
            else:
                args["nsp"] = r.choice([2, -1])
        return args

    def preset(self, base, desc: FmuDesc):
        """A block of legal parameter settings that make the controller reach its control phase in
        50 steps (the settings of tests/test_fmi_api.py), with a random law and solver."""
        r = self.rng
        settings = []
        if desc.by_name("excitation_time") is not None:
            settings = [("excitation_time", 0.5), ("settle_time", 0.2), ("taper_time", 0.1), ("horizon", r.choice([2, 3])),
                        ("window", r.choice([10, 20])), ("min_rank", 1)]
            if r.random() < 0.7:
                settings.append(("law", r.randint(1, 6)))
            if r.random() < 0.4:
                settings.append(("predictor_method", r.randint(1, 4)))
            if r.random() < 0.3:
                settings.append(("reference_preview", r.randint(1, 4)))
            if r.random() < 0.3:
                settings.append(("predictor_period", r.choice([1, 2, 5])))
            if r.random() < 0.2:
                settings.append(("sample_time", 0.001))
        else:
            for v in desc.of("Real", causality=("parameter",)):
                if r.random() < 0.15:
                    settings.append((v.name, self.real_value(v, False)))
            b = desc.by_name("wall_enabled")
            if b is not None and r.random() < 0.5:
                settings.append(("wall_enabled", 1))
        for name, x in settings:
            v = desc.by_name(name)
            if v is None:
                continue
            t = {"Real": "R", "Integer": "I", "Enumeration": "I", "Boolean": "B"}[v.type]
            self.emit(dict(base, op="set", t=t, vrs=[v.vr], values=[float(x) if t == "R" else int(x)]))

    def vrs_any(self, desc, n):
        r = self.rng
        top = max(v.vr for v in desc.vars)
        return [r.choice(desc.vars).vr if r.random() < 0.8 else r.choice([top + 1, 2**32 - 1, 10**6]) for _ in range(n)]

    def op_set(self, base, desc: FmuDesc, what, legal):
        r = self.rng
        wild = self.wild or not legal
        if what == "set_param":
            pool = [v for v in desc.vars if v.causality == "parameter"]
        else:
            pool = [v for v in desc.vars if v.causality == "input"]
        if not pool:
            pool = desc.vars
        n = r.choice([1, 1, 1, 2, 3]) if r.random() < 0.9 else r.choice([0, len(pool)])
        chosen = [r.choice(pool) for _ in range(n)]
        types = [{"Real": "R", "Integer": "I", "Enumeration": "I", "Boolean": "B", "String": "S"}[v.type] for v in chosen]
        t = types[0] if types else r.choice("RIB")
        chosen = [v for v, tt in zip(chosen, types) if tt == t]
        vrs = [v.vr for v in chosen]
        if t == "R":
            values = [self.real_value(v, wild) for v in chosen]
        elif t == "I":
            values = [self.int_value(v, wild) for v in chosen]
        else:
            values = [self.bool_value(wild) for _ in chosen]
        call = dict(base, op="set", t=t, vrs=vrs, values=values)
        if not legal and r.random() < 0.5:
            k = r.random()
            if k < 0.25 and vrs:
                call["vrs"][r.randrange(len(vrs))] = r.choice([max(v.vr for v in desc.vars) + 1, 2**32 - 1])
            elif k < 0.5:
                other = [v for v in desc.vars if {"Real": "R", "Integer": "I", "Enumeration": "I", "Boolean": "B"}.get(v.type) != t]
                if other and vrs:
                    call["vrs"][0] = r.choice(other).vr
            elif k < 0.65:
                call["values"] = None  # NULL value array
            elif k < 0.8:
                call["vrs"] = None      # NULL vr array
            else:
                out = [v for v in desc.vars if v.causality in ("output", "local", "calculatedParameter")]
                if out and vrs:
                    call["vrs"][0] = r.choice(out).vr
        self.emit(call)

    def op_get(self, base, desc: FmuDesc, legal):
        r = self.rng
        t = r.choices("RIB", [6, 2, 1])[0]
        tn = {"R": ("Real",), "I": ("Integer", "Enumeration"), "B": ("Boolean",)}[t]
        pool = [v for v in desc.vars if v.type in tn] or desc.vars
        x = r.random()
        if x < 0.15:
            vrs = [v.vr for v in pool]       # all of them
        else:
            outs = [v for v in pool if v.causality == "output"] or pool
            vrs = [r.choice(outs if r.random() < 0.7 else pool).vr for _ in range(r.choice([1, 1, 2, 3, 5]))]
        call = dict(base, op="get", t=t, vrs=vrs)
        if not legal and r.random() < 0.5:
            k = r.random()
            if k < 0.3:
                vrs[0] = r.choice([max(v.vr for v in desc.vars) + 1, 2**32 - 1])
            elif k < 0.55:
                other = [v for v in desc.vars if v.type not in tn]
                if other:
                    vrs[0] = r.choice(other).vr
            elif k < 0.7:
                call["vrs"] = None
            elif k < 0.85:
                call["null_out"] = True
            else:
                call["vrs"] = []
        self.emit(call)

    def op_deserialize(self, base, i, fmu):
        r = self.rng
        src = None
        bufs = list(self.bufs)
        x = r.random()
        if bufs and x < 0.8:
            same = [b for b in bufs if self.bufs[b]["fmu"] == fmu]
            b = r.choice(same) if same and r.random() < 0.85 else r.choice(bufs)
            src = {"buf": b}
            y = r.random()
            if y < 0.45:
                pass
            elif y < 0.55:
                src["mut"] = {"how": "truncate", "frac": r.random()}
            elif y < 0.62:
                src["mut"] = {"how": "flip", "frac": r.random(), "fix": False}
            elif y < 0.72:
                src["mut"] = {"how": "flip", "frac": r.random(), "fix": True}
            elif y < 0.84:
                src["mut"] = {"how": "varint", "frac": r.random(), "value": r.choice(BIG_VARINTS)}
            elif y < 0.9:
                src["mut"] = {"how": "values_len", "value": r.choice(BIG_VARINTS + [0, 1, 96])}
            elif y < 0.97:
                index = r.randrange(6) if r.random() < 0.5 else r.choice([[0, 3], [1, 4], [0, 1, 3, 4]])
                src["mut"] = {"how": "config", "index": index, "value": r.choice(BIG_VARINTS + [0, 100])}
            else:
                src["mut"] = {"how": "extend", "n": r.choice([1, 8, 100])}
        elif x < 0.9:
            src = {"random": r.choice([0, 1, 8, 9, 64, 1000]), "seed": r.randrange(1 << 30)}
        else:
            src = {"null": r.choice([0, 16])}
        into = None
        if i is not None and r.random() < 0.2:
            mine = self.live_states(owner=i)
            if mine:
                into = r.choice(mine)
        if into is None:
            into = self.new_id()
            ok_owner = i if (i is not None and self.insts[i]["fmu"] == fmu and base["c"] not in (None, "fake")) else None
            self.states[into] = {"fmu": fmu, "owner": ok_owner, "alive": ok_owner is not None}
        self.emit(dict(base, op="deserialize", src=src, s=into, null_ptr=r.random() < 0.03))


def generate_case(fmus, primary, seed, min_calls=20, max_calls=200):
    g = Generator(fmus, primary, seed, min_calls, max_calls)
    return {"seed": seed, "primary": primary, "fmus": [f.path for f in fmus], "calls": g.generate()}


# =============================================================================================
# The executor (runs in the child): renders each call as Python source, executes it, checks it
# =============================================================================================

PRELUDE = '''import sys; sys.path.insert(0, "tests")
from fuzz_capi import *   # tests/fmi_ctypes.py names, plus instantiate, probe, forge_varint, ...
'''


class Executor:
    def __init__(self, fmus: list[FmuDesc], out_fd=None):
        self.fmus = fmus
        self.out_fd = out_fd
        self.ns = {}
        exec("from fuzz_capi import *", self.ns)
        self.lines = []                  # every line executed, in order (the reproducer)
        self.insts = {}                  # id -> dict(var, alive, fmu, time, params, logger?)
        self.states = {}                 # id -> dict(alive, owner, fmu, probe, time, params)
        self.bufs = {}                   # id -> dict(fmu, probe, time, params, anchor)
        self.unloaded = set()
        self.loaded = set()
        self.n_fmi_calls = 0
        self.serial = 0

    # -- output ------------------------------------------------------------------------------
    def emit(self, rec):
        if self.out_fd is not None:
            os.write(self.out_fd, (json.dumps(rec) + "\n").encode())

    def add_line(self, code):
        self.lines.append(code)
        self.emit({"l": code})

    def run_line(self, code, calls=1):
        self.add_line(code)
        self.n_fmi_calls += calls
        exec(code, self.ns)

    def lib(self, f):
        name = f"lib{f}"
        if f not in self.loaded:
            self.run_line(f"{name} = load({self.fmus[f].path!r})", calls=0)
            self.loaded.add(f)
        return name

    def all_messages(self):
        n = 0
        for d in self.insts.values():
            inst = self.ns.get(d["var"])
            if inst is not None:
                n += len(inst.log)
        return n

    # -- references ----------------------------------------------------------------------------
    def cref(self, c):
        """(C expression, instance id or None, can it log?)"""
        if c is None:
            return "None", None, False
        if c == "fake":
            return "FAKE", None, False
        d = self.insts.get(c["i"])
        if d is None or not d["alive"]:
            raise Skip()
        return f"{d['var']}.c", c["i"], True

    def sref(self, s):
        if s is None:
            return "None", None
        if s == "fake":
            return "FAKE", None
        d = self.states.get(s)
        if d is None or not d["alive"]:
            raise Skip()
        owner = self.insts.get(d["owner"])
        if owner is None or not owner["alive"]:
            raise Skip()
        return f"s{s}", s

    # -- per-instance tracking ------------------------------------------------------------------
    def sample_time(self, i, f):
        d = self.insts[i] if i is not None else None
        sv = self.fmus[f].sample_var
        if d is not None and sv is not None:
            return d["params"].get(sv.vr, sv.start)
        return self.fmus[f].step

    # -- running a case ---------------------------------------------------------------------------
    def run(self, calls):
        for k, call in enumerate(calls):
            try:
                code, meta = self.render(call)
            except Skip:
                self.emit({"skip": k})
                continue
            pre = meta.get("pre")
            early = pre() if pre else None
            self.emit({"b": k, "op": call["op"], "fn": meta.get("fn"), "model": self.fmus[call["fmu"]].model_identifier})
            if early:
                self.emit({"v": early[0], "k": k, "detail": early[1], "fn": early[2]})
                return
            n0 = self.all_messages()
            self.run_line(code, meta.get("calls", 1))
            violation = self.check(call, meta, n0)
            post = meta.get("post")
            if violation is None and post:
                violation = post()
            rec = {"e": k, "r": _jsonable(self.ns.get("_r"))}
            self.emit(rec)
            if violation:
                kind, detail = violation[:2]
                fn = violation[2] if len(violation) > 2 else meta.get("fn")
                self.emit({"v": kind, "k": k, "detail": detail, "fn": fn})
                return
        self.emit({"done": len(calls), "calls": self.n_fmi_calls})

    def check(self, call, meta, n0):
        fn = meta.get("fn")
        r = self.ns.get("_r")
        status = meta["status"]() if "status" in meta else (r if isinstance(r, int) else None)
        if status is None:
            return None
        if fn not in ("fmi2Instantiate",) and not (0 <= status <= 4):
            return "bad_status", f"{fn} returned {status}"
        if status in (ERROR, FATAL) and meta.get("can_log"):
            if self.all_messages() == n0:
                return "silent_error", f"{fn} returned {STATUS_NAMES.get(status, status)} without logging a message"
        if status == FATAL and ALLOW_FATAL is False:
            inst_msgs = [m.message for d in self.insts.values() for m in (self.ns[d["var"]].log if d["var"] in self.ns else [])
                         if m.status == FATAL]
            return "fatal", f"{fn} returned fmi2Fatal: " + (inst_msgs[-1][:300] if inst_msgs else "(no message)")
        if status in (OK, WARNING) and "values" in meta:
            bad = [(n, x) for n, x in meta["values"]() if not math.isfinite(x)]
            if bad:
                return "nonfinite", f"{fn} returned {STATUS_NAMES[status]} with non-finite values: " + ", ".join(f"{n} = {x}" for n, x in bad[:6])
        return None

    # -- rendering ---------------------------------------------------------------------------------
    def render(self, call):
        """Python source of the call (executed as is, printed as is in a reproducer), and how to
        check it (meta)."""
        op = call["op"]
        f = call["fmu"]
        if f in self.unloaded:
            raise Skip()
        if call["op"] == "unload" and f not in self.loaded:
            raise Skip()
        L = self.lib(f)
        desc = self.fmus[f]
        ns = self.ns
        meta = {}
        if op in ("platform", "version"):
            fn = "fmi2GetTypesPlatform" if op == "platform" else "fmi2GetVersion"
            meta.update(fn=fn, status=lambda: OK if ns["_r"] is not None else 99)
            return f"_r = {L}.{fn}()", meta
        if op == "unload":
            if f not in self.loaded or any(d["alive"] and d["fmu"] == f for d in self.insts.values()):
                raise Skip()
            self.unloaded.add(f)
            meta.update(fn="dlclose", status=lambda: None)
            return f"unload({L})", meta
        if op == "instantiate":
            i = call["id"]
            var = f"c{i}"
            args = [L, repr(call.get("name", var)) if call.get("name", var) != "bad_utf8" else "b'\\xff\\xfe'"]
            if call.get("guid"):
                args.append(f"guid={call['guid']!r}")
            if call.get("type", CO_SIMULATION) != CO_SIMULATION:
                args.append(f"fmu_type={call['type']}")
            if call.get("resources"):
                args.append(f"resources={call['resources']!r}")
            if call.get("callbacks"):
                args.append(f"callbacks={call['callbacks']!r}")
            if call.get("visible"):
                args.append("visible=1")
            if call.get("logging"):
                args.append("logging_on=1")
            code = f"{var} = instantiate({', '.join(args)}); _r = {var}.c"
            d = {"var": var, "alive": True, "fmu": f, "time": 0.0, "params": {}, "start": 0.0}
            self.insts[i] = d

            def post():
                if ns[var].c is None:
                    pass  # calls on it pass NULL
                return None
            meta.update(fn="fmi2Instantiate", post=post,
                        status=lambda: OK if ns[var].c else ERROR,
                        can_log=call.get("callbacks", "logger") == "logger")
            return code, meta
        cexpr, i, can_log = self.cref(call["c"])
        same_fmu = i is not None and self.insts[i]["fmu"] == f
        if i is not None:
            var = self.insts[i]["var"]
            if ns[var].c is None:
                can_log = False   # a failed fmi2Instantiate: NULL
            elif not same_fmu or not ns[var].has_logger:
                can_log = False
        meta["can_log"] = can_log
        d = self.insts.get(i) if same_fmu else None

        if op == "free":
            def post():
                if same_fmu:
                    self.insts[i]["alive"] = False
                    for sd in self.states.values():
                        if sd["owner"] == i:
                            sd["alive"] = False
                return None
            meta.update(fn="fmi2FreeInstance", status=lambda: None, post=post)
            return f"{L}.fmi2FreeInstance({cexpr})", meta
        if op == "setup":
            fn = "fmi2SetupExperiment"

            def post():
                if d is not None and ns["_r"] in (OK, WARNING):
                    d["time"] = call["start"]
                    d["start"] = call["start"]
                return None
            meta.update(fn=fn, post=post)
            return f"_r = {L}.{fn}({cexpr}, {call['tol_def']}, {_f(call['tol'])}, {_f(call['start'])}, {call['stop_def']}, {_f(call['stop'])})", meta
        simple = {"enter": "fmi2EnterInitializationMode", "exit": "fmi2ExitInitializationMode", "terminate": "fmi2Terminate",
                  "reset": "fmi2Reset", "cancel": "fmi2CancelStep"}
        if op in simple:
            fn = simple[op]

            def post():
                if d is not None and op == "reset" and ns["_r"] in (OK, WARNING):
                    d["time"] = 0.0
                    d["params"] = {}
                return None
            meta.update(fn=fn, post=post)
            return f"_r = {L}.{fn}({cexpr})", meta
        if op == "step":
            fn = "fmi2DoStep"
            t = d["time"] + call["t"]["now"] if ("now" in call["t"] and d is not None) else call["t"].get("abs", call["t"].get("now", 0.0))
            if "samples" in call["h"]:
                h = call["h"]["samples"] * self.sample_time(i if same_fmu else None, f)
            else:
                h = call["h"]["abs"]

            def post():
                if d is not None and ns["_r"] in (OK, WARNING):
                    d["time"] = d["time"] + h
                return None
            meta.update(fn=fn, post=post)
            return f"_r = {L}.{fn}({cexpr}, {_f(t)}, {_f(h)}, {call['nsp']})", meta
        if op in ("get", "set"):
            t = call["t"]
            fn = {"R": "fmi2{}Real", "I": "fmi2{}Integer", "B": "fmi2{}Boolean"}[t].format("Get" if op == "get" else "Set")
            ctype = "c_double" if t == "R" else "c_int"
            vrs = call["vrs"]
            n = len(vrs) if vrs is not None else (len(call["values"]) if call.get("values") else 1)
            vexpr = f"vr_array({vrs})" if vrs is not None else "None"
            meta["fn"] = fn
            names = {v.vr: v.name for v in desc.vars}
            comment = ""
            if vrs:
                comment = "  # " + ", ".join(names.get(x, f"unknown vr {x}") for x in vrs[:6])
            if op == "get":
                if call.get("null_out"):
                    return f"_r = {L}.{fn}({cexpr}, {vexpr}, {n}, None){comment}", meta
                if t == "R":
                    meta["values"] = lambda: [(names.get(x, x), y) for x, y in zip(vrs or [], ns["out"])]
                return f"out = ({ctype} * {max(n, 1)})(); _r = {L}.{fn}({cexpr}, {vexpr}, {n}, out){comment}", meta
            values = call.get("values")
            if values is None:
                aexpr = "None"
            else:
                aexpr = ("reals(" if t == "R" else "ints(") + ", ".join(_f(x) if t == "R" else str(int(x)) for x in values) + ")"
                if not values:
                    aexpr = "None"
            if vrs is not None and values is not None and len(values) != len(vrs):
                raise Skip()

            def post():
                if d is not None and ns["_r"] in (OK, WARNING) and vrs and values:
                    for x, y in zip(vrs, values):
                        d["params"][x] = y
                return None
            meta["post"] = post
            return f"_r = {L}.{fn}({cexpr}, {vexpr}, {n}, {aexpr}){comment}", meta
        if op in ("get_string", "set_string"):
            vrs = call["vrs"]
            n = len(vrs)
            vexpr = f"vr_array({vrs})" if vrs else "None"
            if op == "get_string":
                meta["fn"] = "fmi2GetString"
                return f"out = (c_char_p * {max(n, 1)})(); _r = {L}.fmi2GetString({cexpr}, {vexpr}, {n}, out)", meta
            meta["fn"] = "fmi2SetString"
            vals = call.get("values")
            aexpr = "None" if vals is None or not vrs else "strs(" + ", ".join(repr(v) for v in vals) + ")"
            return f"_r = {L}.fmi2SetString({cexpr}, {vexpr}, {n}, {aexpr})", meta
        if op == "debug":
            cats = call["cats"]
            meta["fn"] = "fmi2SetDebugLogging"
            if cats == "null":
                return f"_r = {L}.fmi2SetDebugLogging({cexpr}, {call['on']}, 2, None)", meta
            aexpr = "strs(" + ", ".join(repr(x) for x in cats) + ")" if cats else "None"
            return f"_r = {L}.fmi2SetDebugLogging({cexpr}, {call['on']}, {len(cats)}, {aexpr})", meta
        if op == "status":
            which = call["which"]
            fn = f"fmi2Get{which}Status"
            ctype = {"": "c_int", "Real": "c_double", "Integer": "c_int", "Boolean": "c_int", "String": "c_char_p"}[which]
            meta["fn"] = fn
            if call.get("null_out"):
                return f"_r = {L}.{fn}({cexpr}, {call['kind']}, None)", meta
            if which == "Real":
                meta["values"] = lambda: [("value", ns["sv"].value)]
            return f"sv = {ctype}(); _r = {L}.{fn}({cexpr}, {call['kind']}, byref(sv))", meta
        if op == "dd":
            meta["fn"] = "fmi2GetDirectionalDerivative"
            nu, nz = call["nu"], call["nz"]
            if call.get("null"):
                return f"_r = {L}.fmi2GetDirectionalDerivative({cexpr}, None, {nu}, None, {nz}, None, None)", meta
            u = [v.vr for v in desc.vars if v.causality == "input"][:nu]
            z = [v.vr for v in desc.vars if v.causality == "output"][:nz]
            nu, nz = len(u), len(z)
            meta["values"] = lambda: [(f"dz[{k}]", x) for k, x in enumerate(ns["dz"])][:nz]
            return (f"dz = (c_double * {max(nz, 1)})(); _r = {L}.fmi2GetDirectionalDerivative({cexpr}, vr_array({z}), {nz}, "
                    f"vr_array({u}), {nu}, reals(*[1.0] * {max(nu, 1)}), dz)"), meta
        if op in ("ider", "oder"):
            vrs = call["vrs"]
            n = len(vrs)
            vexpr = f"vr_array({vrs})" if vrs else "None"
            if op == "ider":
                meta["fn"] = "fmi2SetRealInputDerivatives"
                return f"_r = {L}.fmi2SetRealInputDerivatives({cexpr}, {vexpr}, {n}, ints(*[1] * {max(n, 1)}), reals(*[0.5] * {max(n, 1)}))", meta
            meta["fn"] = "fmi2GetRealOutputDerivatives"
            meta["values"] = lambda: [(f"der[{k}]", x) for k, x in enumerate(ns["od"])][:n]
            return f"od = (c_double * {max(n, 1)})(); _r = {L}.fmi2GetRealOutputDerivatives({cexpr}, {vexpr}, {n}, ints(*[1] * {max(n, 1)}), od)", meta
        if op == "reread":
            if d is None:
                raise Skip()
            holder = {}
            meta.update(fn="fmi2GetReal", status=lambda: None, pre=lambda: self.stable_probe(i, holder, "A"))
            return "pass  # (the two probes above)", dict(meta, calls=0)
        if op == "get_state":
            s = call["s"]
            meta["fn"] = "fmi2GetFMUstate"
            sd = self.states.get(s)
            if sd is not None and sd.get("made") and (not sd["alive"] or not self._owner_alive(sd)):
                raise Skip()
            if call.get("null_ptr"):
                return f"_r = {L}.fmi2GetFMUstate({cexpr}, None)", meta
            new = sd is None or not sd.get("made")
            prefix = f"s{s} = fmi2FMUstate(); " if new else ""

            def post():
                if ns["_r"] in (OK, WARNING) and ns[f"s{s}"].value:
                    owner = i if same_fmu else None
                    entry = self.states.setdefault(s, {})
                    entry.update(made=True, alive=owner is not None, owner=owner, fmu=f)
                    if d is not None:
                        entry.update(time=d["time"], params=dict(d["params"]))
                        return self.probe_state(s, i)
                elif new:
                    self.states[s] = {"made": False, "alive": False, "owner": None, "fmu": f}
                return None
            meta["post"] = post
            return f"{prefix}_r = {L}.fmi2GetFMUstate({cexpr}, byref(s{s}))", meta
        if op == "set_state":
            sexpr, s = self.sref(call["s"])
            meta["fn"] = "fmi2SetFMUstate"
            holder = {}

            def pre():
                if d is not None:
                    return self.stable_probe(i, holder, "before")

            def post():
                if d is None:
                    return None
                st = ns["_r"]
                after_probe, nonfinite, msgs = self.run_probe_full(i, "after")
                silent = self.silent_in_probe(i, msgs)
                if silent:
                    return silent
                if nonfinite:
                    return ("nonfinite", "after fmi2SetFMUstate: " + ", ".join(f"{a} = {b}" for a, b in nonfinite[:6]),
                            "fmi2GetReal")
                sd = self.states.get(s) if s is not None else None
                if st in (OK, WARNING):
                    if sd is not None:
                        d["time"] = sd.get("time") if sd.get("time") is not None else d["time"]
                        d["params"] = dict(sd.get("params") or d["params"])
                    exp = sd.get("probe") if sd is not None else None
                    if exp is not None and after_probe != exp:
                        return "restore_mismatch", ("fmi2SetFMUstate returned OK but the instance reads differently from the "
                                                    "saved state: " + describe_probe_difference(ns[L], exp, after_probe))
                    ref = sd.get("probe_ref") if sd is not None and exp is None else None
                    if ref is not None:
                        # A state deserialized from altered bytes: where the original read fine, it must too
                        # (or the FMU should have refused the bytes).
                        for (kind, s_ref, _), (gs, logged, texts, gfn) in zip(ref, msgs):
                            if s_ref in (OK, WARNING) and gs >= ERROR and not any("may not be called in state" in t for t in texts):
                                return ("unreadable_after_restore", "fmi2SetFMUstate accepted a state deserialized from altered "
                                        f"bytes, then {gfn} returned {STATUS_NAMES.get(gs, gs)}: {texts[:1] or 'no message'}")
                elif st == ERROR:
                    before = holder.get("before")
                    if before is not None and before != after_probe:
                        return "refusal_changed_instance", ("fmi2SetFMUstate returned fmi2Error but the instance changed: "
                                                            + describe_probe_difference(ns[L], before, after_probe))
                return None
            meta.update(pre=pre, post=post)
            return f"_r = {L}.fmi2SetFMUstate({cexpr}, {sexpr})", meta
        if op == "free_state":
            meta["fn"] = "fmi2FreeFMUstate"
            if call["s"] is None:
                return f"_r = {L}.fmi2FreeFMUstate({cexpr}, None)", meta
            sexpr, s = self.sref(call["s"])
            if s is None:
                return f"_r = {L}.fmi2FreeFMUstate({cexpr}, byref(fmi2FMUstate()))" if sexpr == "None" else \
                    f"_r = {L}.fmi2FreeFMUstate({cexpr}, byref(c_void_p(FAKE.value)))", meta

            def post():
                if not ns[f"s{s}"].value:
                    self.states[s]["alive"] = False
                return None
            meta["post"] = post
            return f"_r = {L}.fmi2FreeFMUstate({cexpr}, byref(s{s}))", meta
        if op == "size":
            sexpr, s = self.sref(call["s"])
            meta["fn"] = "fmi2SerializedFMUstateSize"
            if call.get("null_out"):
                return f"_r = {L}.fmi2SerializedFMUstateSize({cexpr}, {sexpr}, None)", meta
            return f"sz = c_size_t(); _r = {L}.fmi2SerializedFMUstateSize({cexpr}, {sexpr}, byref(sz))", meta
        if op == "serialize":
            sexpr, s = self.sref(call["s"])
            b = call["buf"]
            size = call["size"]
            meta["fn"] = "fmi2SerializeFMUstate"

            def post():
                if ns["_r"] in (OK, WARNING) and size == "exact" and same_fmu:
                    sd = self.states.get(s, {}) if s is not None else {}
                    self.bufs[b] = {"fmu": f, "probe": sd.get("probe"), "time": sd.get("time"),
                                    "params": sd.get("params") or {}, "data_var": f"b{b}"}
                return None
            meta["post"] = post
            if size == "exact":
                return f"_r, b{b} = serialize({L}, {cexpr}, {sexpr})  # fmi2SerializedFMUstateSize + fmi2SerializeFMUstate", dict(meta, calls=2)
            if size == "null":
                return f"_r = {L}.fmi2SerializeFMUstate({cexpr}, {sexpr}, None, 64)", meta
            n = {"short": 16, "zero": 0, "long": 1 << 16}[size]
            return f"buf = create_string_buffer({max(n, 1)}); _r = {L}.fmi2SerializeFMUstate({cexpr}, {sexpr}, buf, {n})", meta
        if op == "deserialize":
            return self.render_deserialize(call, L, cexpr, i, d, same_fmu, meta)
        raise ValueError(f"unknown op {op}")

    def _owner_alive(self, sd):
        o = self.insts.get(sd.get("owner"))
        return o is not None and o["alive"]

    def render_deserialize(self, call, L, cexpr, i, d, same_fmu, meta):
        ns = self.ns
        s = call["s"]
        src = call["src"]
        meta["fn"] = "fmi2DeSerializeFMUstate"
        sd = self.states.get(s)
        if sd is not None and sd.get("made") and (not sd["alive"] or not self._owner_alive(sd)):
            raise Skip()
        comment = ""
        probe_src = None
        bd_ref = None
        if "buf" in src:
            bd = bd_ref = self.bufs.get(src["buf"])
            if bd is None:
                raise Skip()
            data_var = bd["data_var"]
            data = ns[data_var]
            mut = src.get("mut")
            n = len(data)
            how = mut["how"] if mut else None
            if mut is None:
                expr = data_var
                probe_src = bd
            elif how == "truncate":
                expr = f"{data_var}[:{int(mut['frac'] * n)}]"
            elif how == "flip":
                expr = f"flip({data_var}, {int(mut['frac'] * n)}, fix={mut['fix']})"
            elif how == "varint":
                expr = f"forge_varint({data_var}, {int(mut['frac'] * max(n - 8, 1))}, {mut['value']})"
            elif how == "extend":
                expr = f"fix_checksum({data_var}[:-8] + bytes({mut['n']}) + {data_var}[-8:])"
            elif how == "values_len":
                guid = self.fmus[bd["fmu"]].guid.encode()
                p = data.find(guid)
                if p < 0:
                    raise Skip()
                pos = p + len(guid) + 1 + 8   # state (a 1-byte varint), time (f64), then the length of values.real
                expr = f"forge_varint({data_var}, {pos}, {mut['value']})"
                comment = "  # forged: the length of the value store's Real vector, checksum recomputed"
            elif how == "config":
                # The controller's configuration: joints, dof (varints 2, 2 on the 2R arm),
                # sample_time (f64), then horizon, window, identification {joints, horizon,
                # window, method} as varints.
                desc = self.fmus[bd["fmu"]]
                v = desc.by_name("sample_time")
                if v is None or desc.by_name("link_length[1]") is None:
                    raise Skip()
                anchor = bytes([2, 2]) + struct.pack("<d", float(bd["params"].get(v.vr, v.start)))
                idxs = mut["index"] if isinstance(mut["index"], list) else [mut["index"]]
                expr = data_var
                names = []
                for idx in sorted(idxs, reverse=True):   # the later field first: the earlier positions stay
                    pos = varint_after(data, anchor, idx)
                    if pos is None:
                        raise Skip()
                    names.append(["horizon", "window", "identification.joints", "identification.horizon",
                                  "identification.window", "identification.method"][idx])
                    expr = f"forge_varint({expr}, {pos}, {mut['value']}, fix=False)"
                expr = f"fix_checksum({expr})"
                comment = f"  # forged: the controller configuration's {' and '.join(reversed(names))}, checksum recomputed"
            else:
                raise ValueError(how)
            bexpr = f"bx = {expr}"
        elif "random" in src:
            bexpr = f"bx = random.Random({src['seed']}).randbytes({src['random']})"
        else:
            bexpr = None
        new = sd is None or not sd.get("made")
        prefix = f"s{s} = fmi2FMUstate(); " if new else ""
        target = "None" if call.get("null_ptr") else f"byref(s{s})"
        if bexpr is None:
            code = f"{prefix}_r = {L}.fmi2DeSerializeFMUstate({cexpr}, None, {src['null']}, {target})"
        else:
            code = (f"{bexpr}; {prefix}_r = {L}.fmi2DeSerializeFMUstate({cexpr}, create_string_buffer(bx, len(bx)) if bx else None, "
                    f"len(bx), {target})")
        code += comment

        def post():
            if call.get("null_ptr"):
                return None
            if ns["_r"] in (OK, WARNING) and ns[f"s{s}"].value:
                owner = i if same_fmu else None
                entry = self.states.setdefault(s, {})
                entry.update(made=True, alive=owner is not None, owner=owner, fmu=call["fmu"])
                if probe_src is not None:
                    entry.update(probe=probe_src.get("probe"), time=probe_src.get("time"), params=dict(probe_src.get("params") or {}),
                                 probe_ref=None)
                else:
                    entry.update(probe=None, time=None, params={}, probe_ref=bd_ref.get("probe") if bd_ref else None)
            elif new:
                self.states[s] = {"made": False, "alive": False, "owner": None, "fmu": call["fmu"]}
            return None
        meta["post"] = post
        return code, meta

    def silent_in_probe(self, i, msgs):
        inst = self.ns[self.insts[i]["var"]]
        if inst.c is None or not inst.has_logger:
            return None
        for gs, logged, texts, gfn in msgs:
            if gs in (ERROR, FATAL) and not logged:
                return "silent_error", f"{gfn} (a probe) returned {STATUS_NAMES.get(gs, gs)} without logging a message", gfn
        return None

    def stable_probe(self, i, holder, name):
        """Two probes in a row: they must agree (a getter that fails once and then returns stale
        values with fmi2OK does not)."""
        a, nonfinite, msgs = self.run_probe_full(i, name)
        silent = self.silent_in_probe(i, msgs)
        if silent:
            return silent
        if nonfinite:
            return "nonfinite", "a probe (all variables): " + ", ".join(f"{x} = {y}" for x, y in nonfinite[:6]), "fmi2GetReal"
        b, _, msgs = self.run_probe_full(i, name + "2")
        holder[name] = b
        if a != b:
            return ("unstable_read", "two identical probes in a row differ: "
                    + describe_probe_difference(self.ns[f"lib{self.insts[i]['fmu']}"], a, b), "fmi2GetReal")
        return None

    def probe_state(self, s, i):
        p, nonfinite, msgs = self.run_probe_full(i, f"P{s}")
        self.states[s]["probe"] = p
        silent = self.silent_in_probe(i, msgs)
        if silent:
            return silent
        if nonfinite:
            return "nonfinite", "probe after fmi2GetFMUstate: " + ", ".join(f"{a} = {b}" for a, b in nonfinite[:6]), "fmi2GetReal"
        return None

    def run_probe_full(self, i, name):
        """probe() of instance i, recorded as the line `name = probe(cI)`."""
        var = self.insts[i]["var"]
        self.add_line(f"{name} = probe({var})")
        self.n_fmi_calls += 4
        self.emit({"ps": 1})
        result = probe_full(self.ns[var])
        self.emit({"pe": 1})
        return result


class Skip(Exception):
    """The call refers to something that does not exist (any more) in this (shrunk) case."""


def _f(x):
    """A float literal that reads back exactly."""
    if isinstance(x, float):
        if math.isnan(x):
            return "float('nan')"
        if math.isinf(x):
            return "float('inf')" if x > 0 else "-float('inf')"
        return repr(x)
    return repr(x)


def _jsonable(x):
    if isinstance(x, (int, float, str)) or x is None:
        if isinstance(x, float) and not math.isfinite(x):
            return repr(x)
        return x
    if isinstance(x, tuple):
        return [_jsonable(y) for y in x]
    return repr(x)[:80]


# =============================================================================================
# Child processes: a zygote forks one child per case
# =============================================================================================

def _child(case, fmus, out_fd, mem_limit):
    if mem_limit:
        try:
            resource.setrlimit(resource.RLIMIT_AS, (mem_limit, mem_limit))
        except (ValueError, OSError):
            pass
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    ex = Executor(fmus, out_fd)
    try:
        ex.run(case["calls"])
    except Exception:
        ex.emit({"harness": traceback.format_exc()[-2000:]})


def zygote_main():
    """Server loop: read a JSON request per line on stdin, fork a child per case, answer with a
    JSON line: the child's records, its fate, the tail of its stderr."""
    import fmpy  # noqa: F401  (imported once here, before any fork)
    random.seed()
    descs = {}
    stdin = sys.stdin.buffer
    stdout = sys.stdout.buffer
    for raw in stdin:
        req = json.loads(raw)
        paths = req["case"]["fmus"]
        for p in paths:
            if p not in descs:
                descs[p] = read_description(p)
                load_dir = req.get("dirs", {}).get(p)
                if load_dir:
                    import fmpy
                    _EXTRACTED[p] = (load_dir, fmpy.read_model_description(load_dir))
        fmus = [descs[p] for p in paths]
        rfd, wfd = os.pipe()
        err = tempfile.TemporaryFile()
        t0 = time.monotonic()
        pid = os.fork()
        if pid == 0:
            try:
                os.close(rfd)
                os.dup2(err.fileno(), 2)
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, 1)
                _child(req["case"], fmus, wfd, req.get("mem_limit"))
            finally:
                os._exit(0)
        os.close(wfd)
        buf = b""
        timeout = req.get("timeout", DEFAULT_TIMEOUT)
        timed_out = False
        while True:
            left = timeout - (time.monotonic() - t0)
            if left <= 0:
                timed_out = True
                break
            r, _, _ = select.select([rfd], [], [], left)
            if not r:
                timed_out = True
                break
            chunk = os.read(rfd, 1 << 16)
            if not chunk:
                break
            buf += chunk
        if timed_out:
            os.kill(pid, signal.SIGKILL)
        _, st = os.waitpid(pid, 0)
        elapsed = time.monotonic() - t0
        if not timed_out:
            # drain whatever is left
            pass
        os.close(rfd)
        err.seek(0)
        stderr = err.read()[-3000:].decode("utf-8", "replace")
        err.close()
        sig = os.WTERMSIG(st) if os.WIFSIGNALED(st) else None
        code = os.WEXITSTATUS(st) if os.WIFEXITED(st) else None
        records = []
        for line in buf.decode("utf-8", "replace").splitlines():
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                pass
        resp = {"records": records, "signal": None if timed_out else sig, "code": code, "timed_out": timed_out,
                "elapsed": elapsed, "stderr": stderr}
        stdout.write((json.dumps(resp) + "\n").encode())
        stdout.flush()


class Zygote:
    def __init__(self):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(HERE) + os.pathsep + env.get("PYTHONPATH", "")
        env["RUST_BACKTRACE"] = "0"
        self.p = subprocess.Popen([sys.executable, "-u", str(Path(__file__).resolve()), "--zygote"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, cwd=str(ROOT))
        self.lock = threading.Lock()

    def run(self, req):
        with self.lock:
            self.p.stdin.write((json.dumps(req) + "\n").encode())
            self.p.stdin.flush()
            line = self.p.stdout.readline()
            if not line:
                raise RuntimeError("fuzz zygote died")
            return json.loads(line)

    def close(self):
        try:
            self.p.stdin.close()
            self.p.wait(timeout=10)
        except Exception:
            self.p.kill()


# =============================================================================================
# Results, failures, shrinking, reproducers
# =============================================================================================

@dataclass
class Outcome:
    kind: str | None          # None: passed
    fn: str | None = None     # the function of the failing call
    model: str | None = None
    call_index: int | None = None
    detail: str = ""
    lines: list = field(default_factory=list)
    calls: int = 0            # FMI calls executed
    elapsed: float = 0.0
    stderr: str = ""

    @property
    def signature(self):
        return (self.kind, self.fn, self.model)

    @property
    def failed(self):
        return self.kind is not None


def interpret(resp) -> Outcome:
    recs = resp["records"]
    begun = {}
    ended = set()
    lines = []
    calls = 0
    violation = None
    harness = None
    done = False
    in_probe = False
    for r in recs:
        if "ps" in r:
            in_probe = True
        elif "pe" in r:
            in_probe = False
        elif "b" in r:
            begun[r["b"]] = r
        elif "e" in r:
            ended.add(r["e"])
        elif "v" in r:
            violation = r
        elif "l" in r:
            lines.append(r["l"])
        elif "harness" in r:
            harness = r["harness"]
        elif "done" in r:
            done = True
            calls = r["calls"]
    last = max(begun) if begun else None
    last_rec = begun.get(last) if last is not None else None
    o = Outcome(None, elapsed=resp["elapsed"], stderr=resp.get("stderr", ""))
    o.calls = calls or len(begun)
    if resp["timed_out"]:
        o.kind = "hang"
    elif resp["signal"]:
        o.kind = "crash:" + signal.Signals(resp["signal"]).name
    elif harness:
        o.kind, o.detail = "harness", harness
    elif violation:
        o.kind, o.detail = violation["v"], violation["detail"]
        last = violation["k"]
        last_rec = dict(begun.get(last) or {}, fn=violation.get("fn"))
    elif not done:
        o.kind = "crash:exit" if resp.get("code") else "crash:early-exit"
        o.detail = f"exit code {resp.get('code')}"
    if o.kind is not None and last_rec is not None:
        o.call_index = last
        o.fn = last_rec.get("fn")
        o.model = last_rec.get("model")
        if in_probe and (o.kind == "hang" or o.kind.startswith("crash")):
            o.fn = "fmi2GetReal/Integer/Boolean (probe)"
    if o.kind == "hang":
        o.detail = f"still in {o.fn} after {resp['elapsed']:.1f} s"
    elif o.kind and o.kind.startswith("crash"):
        o.detail = (o.detail + " " if o.detail else "") + key_stderr(resp.get("stderr", ""))
    o.lines = lines
    return o


def key_stderr(text):
    """The informative lines of a dead child's stderr (Rust's abort and panic messages)."""
    lines = [x.strip() for x in text.splitlines() if x.strip()]
    keys = [x for x in lines if any(k in x for k in ("memory allocation of", "panicked at", "fatal runtime error", "stack overflow",
                                                     "Aborted", "Segmentation", "double free", "corrupted", "malloc()"))]
    if keys:
        return " | ".join(dict.fromkeys(keys[:3]))
    lines = [x for x in lines if "note: run with" not in x]
    return " | ".join(lines[-2:])


class Runner:
    """Runs cases in child processes (one zygote per worker)."""

    def __init__(self, fmu_paths, workers=2, timeout=DEFAULT_TIMEOUT, mem_limit=DEFAULT_MEMORY_LIMIT):
        self.paths = [str(Path(p).resolve()) for p in fmu_paths]
        self.descs = [read_description(p) for p in self.paths]
        self.timeout = timeout
        self.mem_limit = mem_limit
        self.tmp = tempfile.mkdtemp(prefix="fuzz_capi_")
        self.dirs = {}
        for p in self.paths:
            d = os.path.join(self.tmp, Path(p).stem)
            with zipfile.ZipFile(p) as z:
                z.extractall(d)
            self.dirs[p] = d
        self.zygotes = [Zygote() for _ in range(max(1, workers))]
        self.free = list(self.zygotes)
        self.cv = threading.Condition()

    def close(self):
        for z in self.zygotes:
            z.close()
        import shutil
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *a):
        self.close()

    def run(self, case, timeout=None) -> Outcome:
        with self.cv:
            while not self.free:
                self.cv.wait()
            z = self.free.pop()
        try:
            resp = z.run({"case": case, "timeout": timeout or self.timeout, "mem_limit": self.mem_limit, "dirs": self.dirs})
        finally:
            with self.cv:
                self.free.append(z)
                self.cv.notify()
        return interpret(resp)

    def case(self, primary, seed, min_calls=20, max_calls=200):
        return generate_case(self.descs, primary, seed, min_calls, max_calls)


def _calls_of_instance_family(calls, keep_ids):
    return [c for c in calls if _touches(c, keep_ids)]


def _touches(call, ids):
    c = call.get("c")
    if call["op"] == "instantiate":
        return call["id"] in ids
    if isinstance(c, dict):
        return c["i"] in ids
    return False


def shrink(runner: Runner, case, outcome: Outcome, budget_s=120.0, max_runs=400):
    """A minimal case failing with the same signature: truncate after the failing call, try to
    drop every other instance, then ddmin over the remaining calls (the failing call kept last)."""
    sig = outcome.signature
    t_end = time.monotonic() + budget_s
    runs = [0]
    timeout = min(runner.timeout, SHRINK_TIMEOUT) if outcome.kind == "hang" else runner.timeout

    def test(calls):
        if time.monotonic() > t_end or runs[0] >= max_runs:
            return None
        runs[0] += 1
        o = runner.run(dict(case, calls=calls), timeout=timeout)
        return o if o.signature == sig else None

    calls = list(case["calls"])
    best = outcome
    if outcome.call_index is not None:
        cut = calls[:outcome.call_index + 1]
        o = test(cut)
        if o:
            calls, best = cut, o
    # Only the instance of the failing call (and what it depends on).
    last = calls[-1]
    if isinstance(last.get("c"), dict):
        fam = {last["c"]["i"]}
        cand = [c for c in calls[:-1] if _touches(c, fam) or c["op"] in ("unload",)] + [last]
        if len(cand) < len(calls):
            o = test(cand)
            if o:
                calls, best = cand, o
    # ddmin over everything but the last call.
    head, tail = calls[:-1], calls[-1:]
    n = 2
    while len(head) >= 1 and time.monotonic() < t_end and runs[0] < max_runs:
        chunk = max(1, math.ceil(len(head) / n))
        reduced = False
        for start in range(0, len(head), chunk):
            cand = head[:start] + head[start + chunk:]
            o = test(cand + tail)
            if o:
                head, best, reduced = cand, o, True
                n = max(n - 1, 2)
                break
        if not reduced:
            if chunk == 1:
                break
            n = min(len(head), n * 2)
    # Shrink the value lists of fmi2Set*/fmi2Get* calls: drop halves, then single elements.
    calls = head + tail
    for j, c in enumerate(calls):
        if c["op"] not in ("set", "get") or not c.get("vrs") or len(c["vrs"]) < 2:
            continue
        keep = list(range(len(c["vrs"])))
        chunk = max(1, len(keep) // 2)
        while chunk >= 1 and len(keep) > 1:
            changed = False
            for start in range(0, len(keep), chunk):
                trial = keep[:start] + keep[start + chunk:]
                if not trial:
                    continue
                c2 = dict(c, vrs=[c["vrs"][k] for k in trial])
                if c.get("values") is not None:
                    c2["values"] = [c["values"][k] for k in trial]
                o = test(calls[:j] + [c2] + calls[j + 1:])
                if o:
                    keep, best, changed = trial, o, True
                    break
            if not changed:
                chunk //= 2
        c2 = dict(c, vrs=[c["vrs"][k] for k in keep])
        if c.get("values") is not None:
            c2["values"] = [c["values"][k] for k in keep]
        calls[j] = c2
    minimal = dict(case, calls=calls)
    # Confirm with the full time limit.
    if outcome.kind == "hang" and timeout < runner.timeout:
        o = runner.run(minimal)
        if o.signature == sig:
            best = o
    return minimal, best, runs[0]


def snippet(case, outcome: Outcome, fmus_rel=None):
    """The reproducer: the lines the child executed, with the prelude, as a Python program."""
    lines = [PRELUDE.rstrip()]
    lines.append("import random, struct")
    for ln in outcome.lines:
        lines.append(_relpath(ln))
    lines.append(f"# fails with {outcome.kind} at {outcome.fn} ({outcome.model}): {outcome.detail}".rstrip())
    return "\n".join(lines)


def _relpath(line):
    root = str(ROOT) + os.sep
    return line.replace(root, "")


# =============================================================================================
# A fuzz run
# =============================================================================================

@dataclass
class Failure:
    signature: tuple
    count: int
    first_case: dict
    outcome: Outcome
    minimal: dict | None = None
    minimal_outcome: Outcome | None = None
    reproducer: str = ""


@dataclass
class Summary:
    cases: int = 0
    calls: int = 0
    wall: float = 0.0
    failures: dict = field(default_factory=dict)   # signature -> Failure
    kinds: dict = field(default_factory=dict)      # kind -> number of cases

    @property
    def failed_cases(self):
        return sum(self.kinds.values())

    def report(self):
        out = [f"{self.cases} cases, {self.calls} FMI calls, {self.failed_cases} failing cases, "
               f"{len(self.failures)} distinct failures, {self.wall:.1f} s"]
        for k, n in sorted(self.kinds.items()):
            out.append(f"  {k}: {n} cases")
        for sig, f in self.failures.items():
            out.append("")
            out.append(f"== {sig[0]} at {sig[1]} ({sig[2]}): {f.count} cases (first: seed {f.first_case['seed']}, "
                       f"primary {f.first_case['primary']}; scripts/fuzz.py --replay {f.first_case['seed']} --primary {f.first_case['primary']})")
            o = f.minimal_outcome or f.outcome
            out.append(f"   {o.detail}")
            if f.reproducer:
                out.append("   minimal reproducer:")
                out += ["     " + ln for ln in f.reproducer.splitlines()]
        return "\n".join(out)


def fuzz(fmu_paths, cases, seed, workers=2, timeout=DEFAULT_TIMEOUT, mem_limit=DEFAULT_MEMORY_LIMIT, shrink_failures=True,
         shrink_budget=120.0, max_shrinks=20, primaries=None, progress=None, min_calls=20, max_calls=200):
    """Run `cases` cases (seeds seed, seed+1, ...; the primary FMU cycles over `primaries`,
    default all), shrink the first case of each distinct failure, return a Summary."""
    t0 = time.monotonic()
    summary = Summary()
    with Runner(fmu_paths, workers=workers, timeout=timeout, mem_limit=mem_limit) as runner:
        prim = list(range(len(runner.paths))) if primaries is None else list(primaries)
        specs = [(prim[k % len(prim)], seed + k) for k in range(cases)]

        def one(spec):
            p, s = spec
            case = runner.case(p, s, min_calls, max_calls)
            return case, runner.run(case)

        with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            for n, (case, o) in enumerate(pool.map(one, specs)):
                summary.cases += 1
                summary.calls += o.calls
                if o.failed:
                    summary.kinds[o.kind] = summary.kinds.get(o.kind, 0) + 1
                    f = summary.failures.get(o.signature)
                    if f is None:
                        summary.failures[o.signature] = Failure(o.signature, 1, case, o)
                    else:
                        f.count += 1
                if progress and (n + 1) % progress == 0:
                    print(f"  {n + 1}/{cases} cases, {summary.failed_cases} failing, {time.monotonic() - t0:.0f} s", flush=True)
        if shrink_failures:
            for k, f in enumerate(summary.failures.values()):
                if k >= max_shrinks:
                    f.reproducer = snippet(f.first_case, f.outcome)
                    continue
                f.minimal, f.minimal_outcome, _ = shrink(runner, f.first_case, f.outcome, budget_s=shrink_budget)
                f.reproducer = snippet(f.minimal, f.minimal_outcome)
        else:
            for f in summary.failures.values():
                f.reproducer = snippet(f.first_case, f.outcome)
    summary.wall = time.monotonic() - t0
    return summary


def run_lines(fmu_paths, code, timeout=DEFAULT_TIMEOUT, mem_limit=DEFAULT_MEMORY_LIMIT):
    """Run a snippet of Python (with the reproducer prelude) in a fresh child process with the
    fuzzer's limits; returns (returncode or -signal, stdout, stderr, timed_out). Used by the
    regression tests: the snippet prints a JSON line of what it observed."""
    src = PRELUDE + "import resource, json, random, struct\n"
    if mem_limit:
        src += f"resource.setrlimit(resource.RLIMIT_AS, ({mem_limit}, {mem_limit}))\n"
    src += code
    env = dict(os.environ)
    env["PYTHONPATH"] = str(HERE) + os.pathsep + env.get("PYTHONPATH", "")
    env["RUST_BACKTRACE"] = "0"
    try:
        p = subprocess.run([sys.executable, "-c", src], capture_output=True, timeout=timeout, cwd=str(ROOT), env=env)
        return p.returncode, p.stdout.decode(), p.stderr.decode(), False
    except subprocess.TimeoutExpired as e:
        return None, (e.stdout or b"").decode(), (e.stderr or b"").decode(), True


if __name__ == "__main__":
    sys.modules.setdefault("fuzz_capi", sys.modules["__main__"])
    if len(sys.argv) > 1 and sys.argv[1] == "--zygote":
        zygote_main()
    else:
        print("use scripts/fuzz.py", file=sys.stderr)
        sys.exit(2)
