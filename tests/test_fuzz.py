"""The seeded, stateful fuzzer of the FMI 2.0 C API (tests/fuzz_capi.py) as tests.

- `test_short_fuzz_run`: 150 cases per FMU (both FMUs, and every other FMU in target/fmu/, loaded
  in every case; each case in a child process with a 5 s limit). A failing case is shrunk and
  its minimal reproducer printed in the assertion message. FUZZ_SEED and FUZZ_CASES change the
  run; the long run is `scripts/fuzz.py --cases 4000`.
- One regression test per defect the fuzzer found, each run in a child process (a
  crash or a hang fails the test instead of killing the suite). Each asserts the documented
  refusal: fmi2Error with a logged message that names the reason, the process alive, and the
  instance still usable (after fmi2Reset where the call put it in the error state).

Environment: FUZZ_FMU_DIR tests the FMUs of another directory (default target/fmu/),
FUZZ_SCAN_STRIDE=1 forges every byte of the serialized states (default every 4th after the
first 512), FUZZ_ALLOW_FATAL=1 accepts fmi2Fatal (a caught panic) in the fuzz runs.
"""
import json
import os
import signal
import textwrap
from pathlib import Path

import pytest

import fuzz_capi as fz
from cosim import CONTROLLER_FMU, PLANT_FMU

ROOT = Path(__file__).resolve().parents[1]
# FUZZ_FMU_DIR: test the FMUs of another build directory (default target/fmu/).
FMU_DIR = Path(os.environ.get("FUZZ_FMU_DIR", str(Path(CONTROLLER_FMU).parent)))
CTL, PLANT = str(FMU_DIR / Path(CONTROLLER_FMU).name), str(FMU_DIR / Path(PLANT_FMU).name)
# the FMUs of the default build (not whatever else a test built there, such as the Panda pair)
ALL_FMUS = sorted(str(FMU_DIR / f"{name}.fmu") for name in ("MfoscPlanar2R", "Planar2RArm", "MfoscUR5", "MfoscUR5Pose", "UR5Arm"))
SEED = int(os.environ.get("FUZZ_SEED", "20240601"))
STRIDE = int(os.environ.get("FUZZ_SCAN_STRIDE", "4"))   # 1: forge every byte of the serialized states
CASES = int(os.environ.get("FUZZ_CASES", "150"))


@pytest.fixture(scope="module")
def fmus(controller_fmu, plant_fmu):   # the conftest fixtures fail the test when an FMU is missing
    return ALL_FMUS


# ---------------------------------------------------------------------------------------------
# The short seeded run
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("primary", [Path(p).stem for p in ALL_FMUS])
def test_short_fuzz_run(fmus, primary):
    index = [Path(p).stem for p in fmus].index(primary)
    summary = fz.fuzz(fmus, CASES, SEED + 100000 * index, workers=2, primaries=[index], shrink_budget=25.0, max_shrinks=6)
    assert summary.cases == CASES
    assert summary.calls > 20 * CASES
    assert not summary.failures, "\n" + summary.report()


# ---------------------------------------------------------------------------------------------
# Regression tests: the reproducers of the defects the fuzzer found
# ---------------------------------------------------------------------------------------------

HELPERS = '''
def vr(lib, name):
    return lib.vr(name)

def errors(inst, since=0):
    return [m.message for m in inst.log[since:] if m.status >= ERROR]

def lifecycle_ok(lib, c, h):
    """Can the instance still be used? fmi2Reset if needed, then a whole short lifecycle."""
    out = []
    out.append(lib.fmi2Reset(c.c))
    out.append(lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0))
    out.append(lib.fmi2EnterInitializationMode(c.c))
    out.append(lib.fmi2ExitInitializationMode(c.c))
    out.append(lib.fmi2DoStep(c.c, 0.0, h, 0))
    return out
'''


def describe_death(rc):
    if rc is None:
        return "hung"
    if rc < 0:
        return f"killed by {signal.Signals(-rc).name}"
    return f"exit status {rc}"


def in_child(code, timeout=10.0, mem_limit=fz.DEFAULT_MEMORY_LIMIT, extra=""):
    """Run `code` (with the fuzzer's prelude and HELPERS) in a fresh process with an address-space
    limit; it prints one JSON line last. Fails on a crash or a hang."""
    src = HELPERS + extra + f"CTL, PLANT = {CTL!r}, {PLANT!r}\n" + textwrap.dedent(code)
    rc, out, err, timed_out = fz.run_lines(ALL_FMUS, src, timeout=timeout, mem_limit=mem_limit)
    tail = fz.key_stderr(err)
    last = out.strip().splitlines()[-1:] if out.strip() else []
    assert not timed_out, f"did not finish within {timeout} s (a hang); last output: {last}; stderr:\n{tail}"
    assert rc == 0, f"the process died ({describe_death(rc)}); stderr:\n{tail}"
    return json.loads(out.strip().splitlines()[-1])


def assert_refused(r, *names, calls=("set", "call")):
    """One of `calls` (in order) returned fmi2Error, with a logged error message naming one of
    `names`, and nothing before it crashed."""
    refused = [k for k in calls if r.get(k) == fz.ERROR]
    assert refused, f"nothing was refused: {r}"
    msgs = r["errors"]
    assert msgs, f"refused without a logged message: {r}"
    assert any(any(n in m for n in names) for m in msgs), f"no error message names {names}: {msgs}"


def test_huge_horizon_is_refused_not_an_allocation_abort(fmus):
    """fmi2SetInteger(horizon = 1e9) in initialization mode, then fmi2ExitInitializationMode:
    was `memory allocation of 56000000000 bytes failed` and SIGABRT."""
    r = in_child("""
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c)
        r = {"set": lib.fmi2SetInteger(c.c, vr_array([vr(lib, "horizon")]), 1, ints(1000000000))}
        r["call"] = lib.fmi2ExitInitializationMode(c.c)
        r["errors"] = errors(c)
        r["usable"] = lifecycle_ok(lib, c, 0.01)
        print(json.dumps(r))
    """)
    assert_refused(r, "horizon")
    assert r["usable"] == [fz.OK] * 5, r


def test_huge_window_is_refused_not_an_abort_in_a_getter(fmus):
    """fmi2SetInteger(window = 1e9), then fmi2GetReal(w2[1]) in initialization mode: was SIGABRT."""
    r = in_child("""
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c)
        r = {"set": lib.fmi2SetInteger(c.c, vr_array([vr(lib, "window")]), 1, ints(1000000000))}
        out = reals(0.0); r["call"] = lib.fmi2GetReal(c.c, vr_array([vr(lib, "w2[1]")]), 1, out)
        r["errors"] = errors(c)
        r["usable"] = lifecycle_ok(lib, c, 0.01)
        print(json.dumps(r))
    """)
    assert_refused(r, "window")
    assert r["usable"] == [fz.OK] * 5, r


def test_horizon_2_pow_24_with_predictor_period_1_is_refused_not_a_hang(fmus):
    """horizon = 16777216 with predictor_period = 1, then fmi2ExitInitializationMode: was a hang."""
    r = in_child("""
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c)
        r = {"set": lib.fmi2SetInteger(c.c, vr_array([vr(lib, "horizon"), vr(lib, "predictor_period")]), 2, ints(16777216, 1))}
        r["call"] = lib.fmi2ExitInitializationMode(c.c)
        r["errors"] = errors(c)
        r["usable"] = lifecycle_ok(lib, c, 0.01)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT)
    assert_refused(r, "horizon")
    assert r["usable"] == [fz.OK] * 5, r


def test_horizon_1000_initializes_fast_or_is_refused(fmus):
    """horizon = 1000 (window at its default): took 84 s and 11.6 GB at
    fmi2ExitInitializationMode. Within 5 s and 4 GiB of address space, or refused with a
    message (a byte budget, a max in the model description)."""
    r = in_child("""
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c)
        r = {"set": lib.fmi2SetInteger(c.c, vr_array([vr(lib, "horizon")]), 1, ints(1000))}
        r["call"] = lib.fmi2ExitInitializationMode(c.c)
        r["errors"] = errors(c)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT)
    if r["set"] == fz.OK and r["call"] == fz.OK:
        return  # initialized within the limits
    assert_refused(r, "horizon", "memory", "bytes")


def test_integer_sizes_have_a_max_in_the_model_description(fmus):
    """horizon, window, predictor_period and gram_rebuild_period are bounded in the model
    description, a value above max is refused with a message, and the largest values allowed
    together initialize within 5 s and 4 GiB or are refused with a message (byte budget)."""
    desc = fz.read_description(CTL)
    names = ["horizon", "window", "predictor_period", "gram_rebuild_period"]
    maxima = {n: desc.by_name(n).max for n in names}
    assert all(m is not None for m in maxima.values()), f"no max in the model description: {maxima}"
    r = in_child(f"""
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c)
        maxima = {maxima!r}
        r = {{"above": {{}}, "errors_above": {{}}}}
        for n, m in maxima.items():
            k = len(c.log)
            r["above"][n] = lib.fmi2SetInteger(c.c, vr_array([vr(lib, n)]), 1, ints(m + 1))
            r["errors_above"][n] = errors(c, k)
        k = len(c.log)
        r["set"] = lib.fmi2SetInteger(c.c, vr_array([vr(lib, n) for n in maxima]), len(maxima), ints(*maxima.values()))
        r["call"] = lib.fmi2ExitInitializationMode(c.c)
        r["errors"] = errors(c, k)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT)
    for n in names:
        assert r["above"][n] == fz.ERROR and any(n in m for m in r["errors_above"][n]), (n, r)
    if not (r["set"] == fz.OK and r["call"] == fz.OK):
        assert_refused(r, "memory", "bytes", "budget", *names)


@pytest.mark.parametrize("model", ["controller", "plant"])
def test_step_of_1e6_s_is_refused_not_a_hang(fmus, model):
    """fmi2DoStep with a communication step of 1e6 s: was a hang (1e8 controller samples, 1e10
    RK4 substeps). Refused at once with a message; the instance is still usable."""
    path, h = (CTL, 0.01) if model == "controller" else (PLANT, 0.001)
    r = in_child(f"""
        lib = load({path!r}); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c); lib.fmi2ExitInitializationMode(c.c)
        r = {{"call": lib.fmi2DoStep(c.c, 0.0, 1e6, 0)}}
        r["errors"] = errors(c)
        r["next"] = lib.fmi2DoStep(c.c, 0.0, {h!r}, 0)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT)
    assert_refused(r, "step", "samples", "substeps", calls=("call",))
    assert r["next"] == fz.OK, f"the instance is not usable after the refused step: {r}"


FORGE = '''
def small_state(lib, c, params):
    lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0)
    for name, x in params.items():
        v = lib.vars[name]
        if v.type == "Real":
            assert lib.fmi2SetReal(c.c, vr_array([v.valueReference]), 1, reals(x)) == OK
        else:
            assert lib.fmi2SetInteger(c.c, vr_array([v.valueReference]), 1, ints(x)) == OK
    assert lib.fmi2EnterInitializationMode(c.c) == OK and lib.fmi2ExitInitializationMode(c.c) == OK
    h = params.get("sample_time", 0.01 if "horizon" in lib.vars else 0.001)
    for k in range(3):
        assert lib.fmi2DoStep(c.c, k * h, h, 0) == OK
    s = fmi2FMUstate()
    assert lib.fmi2GetFMUstate(c.c, byref(s)) == OK
    st, b = serialize(lib, c.c, s)
    assert st == OK
    return s, b, 3 * h
'''


@pytest.mark.parametrize("value", [2**31 - 1, 16777216, 1000])
def test_forged_state_with_a_huge_horizon_is_refused(fmus, value):
    """A serialized controller state with the horizon forged (in the configuration and in the
    identification's configuration, so that the two agree) to 2^31 - 1 and its FNV-1a checksum
    recomputed: aborted inside fmi2DeSerializeFMUstate (`memory allocation of 120259084232
    bytes failed`); 16777216 and 1000: a hang there. Refused within 5 s, with a message."""
    r = in_child(f"""
        lib = load(CTL); c = instantiate(lib, "c")
        s, b, t = small_state(lib, c, {{"horizon": 2, "window": 10, "min_rank": 1}})
        anchor = bytes([2, 2]) + struct.pack("<d", 0.01)   # joints, dof, sample_time, then horizon, window, ...
        p0, p3 = varint_after(b, anchor, 0), varint_after(b, anchor, 3)
        r = {{"found": p0 is not None and p3 is not None}}
        bad = fix_checksum(forge_varint(forge_varint(b, p3, {value}, fix=False), p0, {value}, fix=False))
        s2 = fmi2FMUstate()
        r["call"] = lib.fmi2DeSerializeFMUstate(c.c, create_string_buffer(bad, len(bad)), len(bad), byref(s2))
        r["errors"] = errors(c)
        if r["call"] == OK:
            r["set_state"] = lib.fmi2SetFMUstate(c.c, s2)
        r["next"] = lib.fmi2DoStep(c.c, t, 0.01, 0)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT, extra=FORGE)
    assert r["found"], "the forge did not find the configuration in the serialized state"
    assert_refused(r, "fmi2DeSerializeFMUstate", calls=("call",))
    assert r["next"] == fz.OK, r


@pytest.mark.parametrize("value", [2**59, 2**40, 3, 0])
def test_forged_state_with_other_joint_counts_is_refused(fmus, value):
    """A serialized controller state with the identifier's joint count forged and its checksum
    recomputed: 2^59 wrapped the identifier's sizes to 0 and aborted the host in the solver's
    workspace. Refused with a message, the instance still usable."""
    r = in_child(f"""
        lib = load(CTL); c = instantiate(lib, "c")
        s, b, t = small_state(lib, c, {{"horizon": 2, "window": 10, "min_rank": 1}})
        anchor = bytes([2, 2]) + struct.pack("<d", 0.01)   # joints, dof, sample_time, then horizon, window, joints
        p2 = varint_after(b, anchor, 2)
        r = {{"found": p2 is not None}}
        bad = fix_checksum(forge_varint(b, p2, {value}, fix=False))
        s2 = fmi2FMUstate()
        r["call"] = lib.fmi2DeSerializeFMUstate(c.c, create_string_buffer(bad, len(bad)), len(bad), byref(s2))
        r["errors"] = errors(c)
        if r["call"] == OK:
            r["set_state"] = lib.fmi2SetFMUstate(c.c, s2)
        r["next"] = lib.fmi2DoStep(c.c, t, 0.01, 0)
        print(json.dumps(r))
    """, timeout=fz.DEFAULT_TIMEOUT, extra=FORGE)
    assert r["found"], "the forge did not find the configuration in the serialized state"
    assert_refused(r, "fmi2DeSerializeFMUstate", calls=("call",))
    assert r["next"] == fz.OK, r


@pytest.mark.parametrize("model", ["controller", "plant"])
def test_forged_serialized_states_are_refused_or_usable(fmus, model):
    """The varints of a small serialized state forged to huge values (a length field, a size, an
    enum tag; 2^31 - 1, 2^40, 2^64 - 1) and its bytes flipped, each with its checksum recomputed,
    at every byte of the first 512 and every FUZZ_SCAN_STRIDE-th after (4; 1 for all, ~80 s):
    fmi2DeSerializeFMUstate returns within the time limit (was a hang on a forged length field),
    refuses with a message, or gives a state that fmi2SetFMUstate either refuses with a message
    (the instance unchanged) or restores to an instance that reads finite values and steps
    without a panic (was: unreadable, non-finite values, fmi2Error without a message)."""
    path, params, h = ((CTL, {"horizon": 1, "window": 3, "min_rank": 1}, 0.01) if model == "controller"
                       else (PLANT, {}, 0.001))
    r = in_child(f"""
        import math, sys, time
        lib = load({path!r}); c = instantiate(lib, "c")
        s, b, t = small_state(lib, c, {params!r})
        good = probe(c)
        bad = []
        # Every byte of the first 512 (header, value store), then every {STRIDE}th (FUZZ_SCAN_STRIDE).
        positions = [p for p in range(len(b) - 8) if p < 512 or p % {STRIDE} == 0]
        variants = [(p, "varint", v) for p in positions for v in (2**31 - 1, 2**40, 2**64 - 1)]
        variants += [(p, "flip", 0) for p in positions]
        t0 = time.monotonic()
        for p, how, v in variants:
            x = forge_varint(b, p, v) if how == "varint" else flip(b, p, fix=True)
            if p % 64 == 0:
                print(json.dumps({{"progress": [p, how, v]}}), flush=True)
            k = k0 = len(c.log)
            s2 = fmi2FMUstate()
            st = lib.fmi2DeSerializeFMUstate(c.c, create_string_buffer(x, len(x)), len(x), byref(s2))
            if st != OK:
                if not errors(c, k):
                    bad.append([p, how, v, "fmi2DeSerializeFMUstate", st, "no message"])
                if st != FATAL:
                    continue
            k = len(c.log)
            st = lib.fmi2SetFMUstate(c.c, s2) if st == OK else FATAL
            if st == FATAL:
                pass
            elif st != OK:
                if not errors(c, k):
                    bad.append([p, how, v, "fmi2SetFMUstate", st, "no message"])
                elif probe(c) != good:
                    bad.append([p, how, v, "fmi2SetFMUstate", st, "refused but the instance changed"])
            else:
                pr, nonfinite, msgs = probe_full(c)
                failing = [(fn, gs, texts[:1]) for gs, logged, texts, fn in msgs
                           if gs >= ERROR and not any("may not be called in state" in m for m in texts)]
                if nonfinite or failing:
                    bad.append([p, how, v, "after fmi2SetFMUstate", 0, f"non-finite {{nonfinite[:3]}} failing {{failing[:2]}}"])
                sv = c_double()
                lib.fmi2GetRealStatus(c.c, LAST_SUCCESSFUL_TIME, byref(sv))
                st2 = lib.fmi2DoStep(c.c, sv.value, {h!r}, 0)
                if st2 > WARNING and not errors(c, k):
                    bad.append([p, how, v, "fmi2DoStep after the restore", st2, "no message"])
            lib.fmi2FreeFMUstate(c.c, byref(s2))
            fatal = [m.message for m in c.log[k0:] if m.status == FATAL]
            if fatal:
                bad.append([p, how, v, "fmi2Fatal", FATAL, fatal[0][:300]])
            lib.fmi2Reset(c.c)
            if lib.fmi2SetFMUstate(c.c, s) != OK:   # the instance is dead (fatal): a new one
                lib.fmi2FreeInstance(c.c)
                c = instantiate(lib, "c")
                s, _, t = small_state(lib, c, {params!r})
        print(json.dumps({{"variants": len(variants), "bad": bad[:40], "n_bad": len(bad), "size": len(b),
                           "seconds": time.monotonic() - t0}}))
    """, timeout=120.0, extra=FORGE)
    assert not r["bad"], (f"{r['n_bad']} of {r['variants']} forged variants of a {r['size']}-byte state misbehave "
                          f"([position, how, value, call, status, what]):\n" + "\n".join(map(str, r["bad"])))


def test_setup_experiment_refuses_non_finite_tolerance(fmus):
    """fmi2SetupExperiment accepted a NaN tolerance (toleranceDefined = true)."""
    for path in (CTL, PLANT):
        r = in_child(f"""
            lib = load({path!r}); c = instantiate(lib, "c")
            r = {{}}
            for name, x in (("nan", float("nan")), ("inf", float("inf")), ("-inf", -float("inf"))):
                k = len(c.log)
                r[name] = [lib.fmi2SetupExperiment(c.c, 1, x, 0.0, 0, 0.0), errors(c, k)]
            r["valid"] = lib.fmi2SetupExperiment(c.c, 1, 1e-6, 0.0, 0, 0.0)
            r["init"] = [lib.fmi2EnterInitializationMode(c.c), lib.fmi2ExitInitializationMode(c.c)]
            print(json.dumps(r))
        """)
        for name in ("nan", "inf", "-inf"):
            st, msgs = r[name]
            assert st == fz.ERROR and any("tolerance" in m for m in msgs), (path, name, r)
        assert r["valid"] == fz.OK and r["init"] == [fz.OK, fz.OK], (path, r)


@pytest.mark.parametrize("model", ["controller", "plant"])
def test_state_of_another_instance_is_refused_with_a_message(fmus, model):
    """fmi2SetFMUstate with a state made by another instance (of other parameters) could leave
    the instance unreadable and returned fmi2Error without a message: refused with a message
    naming the reason, the instance unchanged and usable. Moving a state goes through
    serialization, which must work."""
    path, params, h = ((CTL, {"horizon": 2, "window": 10, "min_rank": 1}, 0.01) if model == "controller"
                       else (PLANT, {"link_mass[1]": 2.0, "q_start[1]": 0.1}, 0.001))
    r = in_child(f"""
        lib = load({path!r}); a = instantiate(lib, "a"); b = instantiate(lib, "b")
        sa, data, t = small_state(lib, a, {params!r})
        sb, _, _ = small_state(lib, b, {{}})
        before = probe(b)
        k = len(b.log)
        r = {{"call": lib.fmi2SetFMUstate(b.c, sa)}}
        r["errors"] = errors(b, k)
        r["unchanged"] = probe(b) == before
        k = len(b.log)
        r["next"] = lib.fmi2DoStep(b.c, t, {h!r}, 0)
        r["next_errors"] = errors(b, k)
        # The legal way: serialize in a, deserialize in a new instance (the fixed parameters of an
        # initialized one may not change), restore there.
        n = instantiate(lib, "n")
        s2 = fmi2FMUstate()
        r["deserialize"] = lib.fmi2DeSerializeFMUstate(n.c, create_string_buffer(data, len(data)), len(data), byref(s2))
        r["restore"] = lib.fmi2SetFMUstate(n.c, s2)
        r["moved_errors"] = errors(n)
        r["same_as_a"] = probe(n) == probe(a)
        r["moved_steps"] = lib.fmi2DoStep(n.c, t, {h!r}, 0)
        print(json.dumps(r))
    """, extra=FORGE)
    assert_refused(r, "state", calls=("call",))
    assert r["unchanged"], f"the refused fmi2SetFMUstate changed the instance: {r}"
    assert r["next"] == fz.OK, r
    assert r["deserialize"] == fz.OK and r["restore"] == fz.OK, f"moving a state by serialization fails: {r}"
    assert r["same_as_a"], f"the deserialized state of a, restored in a new instance, does not read as a: {r}"
    assert r["moved_steps"] == fz.OK, r


def test_controller_outputs_never_non_finite_with_ok(fmus):
    """An extreme (finite) input drove outputs to infinity and fmi2GetReal returned fmi2OK with
    them (found by the fuzzer: y[4] = 1e308 gives x[5] = -inf). A getter returns finite values or
    fmi2Error with a message."""
    r = in_child("""
        import math
        lib = load(CTL); c = instantiate(lib, "c")
        lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0); lib.fmi2EnterInitializationMode(c.c); lib.fmi2ExitInitializationMode(c.c)
        bad = []
        outs = [v.valueReference for v in lib.md.modelVariables if v.type == "Real" and v.causality == "output"]
        names = {v.valueReference: v.name for v in lib.md.modelVariables}
        for name in ("y[1]", "y[4]", "y[6]", "r[1]", "r[4]", "f[1]", "tau_g[1]"):
            for x in (1e308, -1e308, 1e200):
                lib.fmi2Reset(c.c); lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0)
                lib.fmi2EnterInitializationMode(c.c); lib.fmi2ExitInitializationMode(c.c)
                k = len(c.log)
                st = lib.fmi2SetReal(c.c, vr_array([vr(lib, name)]), 1, reals(x))
                for phase in ("before the step", "after the step"):
                    if phase == "after the step":
                        lib.fmi2DoStep(c.c, 0.0, 0.01, 0)
                    out = (c_double * len(outs))()
                    g = lib.fmi2GetReal(c.c, vr_array(outs), len(outs), out)
                    if g <= WARNING and not all(math.isfinite(y) for y in out):
                        bad.append([name, x, phase, [names[v] for v, y in zip(outs, out) if not math.isfinite(y)][:4]])
                    if g > WARNING and not errors(c, k):
                        bad.append([name, x, phase, "fmi2Error without a message"])
        print(json.dumps({"bad": bad}))
    """)
    assert not r["bad"], "fmi2GetReal returned OK with non-finite outputs ([input, value, when, outputs]):\n" + \
        "\n".join(map(str, r["bad"]))


def test_plant_outputs_never_non_finite_with_ok(fmus):
    """Extreme (finite) parameters and inputs of the plant: fmi2GetReal never returns fmi2OK
    with a NaN or an infinity (found by the fuzzer: a torque of 1e308, tiny inertias)."""
    r = in_child("""
        import math
        lib = load(PLANT); c = instantiate(lib, "c")
        bad = []
        outs = [v.valueReference for v in lib.md.modelVariables if v.type == "Real" and v.causality == "output"]
        names = {v.valueReference: v.name for v in lib.md.modelVariables}
        cases = [("tau[1]", 1e308), ("tau[1]", 1e200), ("link_inertia[1]", 1e-300), ("link_mass[2]", 1e300),
                 ("qdot_start[1]", 1e300), ("gravity", 1e308), ("wall_stiffness", 1e308), ("payload_mass", 1e308)]
        for name, x in cases:
            lib.fmi2Reset(c.c); lib.fmi2SetupExperiment(c.c, 0, 0.0, 0.0, 0, 0.0)
            k = len(c.log)
            st = lib.fmi2SetReal(c.c, vr_array([vr(lib, name)]), 1, reals(x))
            lib.fmi2EnterInitializationMode(c.c); lib.fmi2ExitInitializationMode(c.c)
            for step in range(3):
                lib.fmi2DoStep(c.c, step * 0.001, 0.001, 0)
                out = (c_double * len(outs))()
                g = lib.fmi2GetReal(c.c, vr_array(outs), len(outs), out)
                if g <= WARNING and not all(math.isfinite(y) for y in out):
                    bad.append([name, x, step, [names[v] for v, y in zip(outs, out) if not math.isfinite(y)][:4]])
                    break
                if g > WARNING and not errors(c, k):
                    bad.append([name, x, step, "fmi2Error without a message"])
                    break
        print(json.dumps({"bad": bad}))
    """)
    assert not r["bad"], "fmi2GetReal returned OK with non-finite outputs ([parameter, value, step, outputs]):\n" + \
        "\n".join(map(str, r["bad"]))
