"""Memory and lifecycle hygiene of both FMUs under valgrind memcheck, driven from C
(tests/memcheck_driver.c, compiled here with cc) so that only the FMU binaries are measured:

- 1000 lifecycles of each FMU (instantiate, initialize, step, get/set/serialize/deserialize
  FMU state, terminate, reset, an initialization that fails, free; errors provoked in between:
  wrong GUID, wrong state, unknown value reference, NaN, a step from the wrong time, a too
  small serialization buffer, garbage and truncated serialized states, NULL state) show no
  invalid access and no leak that grows with the number of lifecycles (100 against 1000);
- FMU states still allocated at fmi2FreeInstance are freed with their instance;
- loading and unloading a library (dlopen, one lifecycle, dlclose) leaks nothing per load, and
  the library really unloads;
- no thread is left running after the last fmi2FreeInstance (/proc/self/task), with the
  controller's default, full-size configuration.

Run times on the 2-core CI machine: about 2.5 min in all, most of it the 1000-cycle valgrind
run (the 100- and 1000-cycle runs go in parallel). MEMCHECK_CYCLES=N changes the long run
(e.g. MEMCHECK_CYCLES=300 for a quicker look); MEMCHECK_KEEP=DIR keeps the driver, its
inputs and the valgrind logs in DIR:

    MEMCHECK_KEEP=/tmp/memcheck .venv/bin/python -m pytest -q tests/test_memory.py
"""
import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
DRIVER_SRC = TESTS / "memcheck_driver.c"
LONG_CYCLES = int(os.environ.get("MEMCHECK_CYCLES", "1000"))
SHORT_CYCLES = max(1, LONG_CYCLES // 10)

VALGRIND_ARGS = [
    "--leak-check=full", "--show-leak-kinds=definite,indirect,possible", "--errors-for-leak-kinds=none",
    "--keep-debuginfo=yes", "--num-callers=30", "--error-limit=no",
]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    keep = os.environ.get("MEMCHECK_KEEP")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        return Path(keep)
    return tmp_path_factory.mktemp("memcheck")


@pytest.fixture(scope="module")
def valgrind():
    vg = shutil.which("valgrind")
    if vg is None:
        pytest.fail("valgrind is not installed (apt-get install valgrind; scripts/setup.sh does it)", pytrace=False)
    return vg


@pytest.fixture(scope="module")
def driver(workdir):
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.fail("no C compiler (cc) to build tests/memcheck_driver.c", pytrace=False)
    exe = workdir / "memcheck_driver"
    subprocess.run([cc, "-O1", "-g", "-Wall", "-o", str(exe), str(DRIVER_SRC), "-ldl", "-lm"], check=True)
    return exe


def _spec(workdir, unz, name, params, steps, step, input_name, output_name, bad):
    lines = [
        f"so {Path(unz.dir) / 'binaries' / 'linux64' / (unz.md.coSimulation.modelIdentifier + '.so')}",
        f"guid {unz.md.guid}",
        f"resources file://{Path(unz.dir) / 'resources'}",
        f"step {step!r}",
        f"steps {steps}",
        f"input {unz.vr(input_name)}",
        f"output {unz.vr(output_name)}",
    ]
    for pname, x in params.items():
        v = unz.vars[pname]
        kind = {"Real": "real", "Integer": "integer", "Enumeration": "integer", "Boolean": "boolean"}[v.type]
        lines.append(f"{kind} {v.valueReference} {x!r}")
    if bad:
        lines.append(f"bad_real {unz.vr(bad[0])} {bad[1]!r}")
    path = workdir / f"{name}.spec"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def fmus(controller_fmu, plant_fmu, tmp_path_factory):
    """The two extracted FMUs (MEMCHECK_FMU_DIR: those of another build directory)."""
    other = os.environ.get("MEMCHECK_FMU_DIR")
    if not other:
        return controller_fmu, plant_fmu
    from conftest import Unzipped
    return (Unzipped(Path(other) / Path(controller_fmu.path).name), Unzipped(Path(other) / Path(plant_fmu.path).name))


@pytest.fixture(scope="module")
def specs(workdir, fmus):
    """Small, fast configurations for the lifecycle runs (valgrind is ~50x slower than native)."""
    controller_fmu, plant_fmu = fmus
    return {
        "controller": _spec(workdir, controller_fmu, "controller", {"horizon": 2, "window": 10, "min_rank": 1}, 5, 0.01,
                            "y[1]", "tau_opt[1]", ("gamma_factor", 1.0)),
        "plant": _spec(workdir, plant_fmu, "plant", {}, 5, 0.001, "tau[1]", "y[1]", ("link_mass[1]", 0.0)),
    }


@pytest.fixture(scope="module")
def full_size_specs(workdir, fmus):
    """The default configuration (horizon 10, window 200), stepped past the first predictor
    refreshes (2i + j - 1 = 219 samples), where a linear-algebra thread pool would start."""
    controller_fmu, plant_fmu = fmus
    return {
        "controller": _spec(workdir, controller_fmu, "controller_full", {}, 300, 0.01, "y[1]", "tau_opt[1]", None),
        "plant": _spec(workdir, plant_fmu, "plant_full", {}, 300, 0.001, "tau[1]", "y[1]", None),
    }


def parse_driver(stdout):
    out = {}
    for line in stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2:
            try:
                out[parts[0]] = int(parts[1])
            except ValueError:
                pass
    return out


class Memcheck:
    def __init__(self, log_text, stdout):
        self.log = log_text
        self.out = parse_driver(stdout)

        def total(kind):
            m = re.search(rf"{kind} lost: ([\d,]+) bytes in ([\d,]+) blocks", log_text)
            return int(m.group(1).replace(",", "")) if m else 0
        self.definite = total("definitely")
        self.indirect = total("indirectly")
        self.possible = total("possibly")
        m = re.search(r"ERROR SUMMARY: ([\d,]+) errors", log_text)
        self.errors = int(m.group(1).replace(",", "")) if m else None

    @property
    def lost(self):
        return self.definite + self.indirect

    def error_reports(self, limit=3):
        """The first invalid-access reports (memcheck's error blocks), trimmed."""
        blocks = re.split(r"\n==\d+== \n", self.log)
        errs = [b for b in blocks if re.search(r"Invalid (read|write|free)|uninitialised|Mismatched|overlap", b)]
        return "\n\n".join(re.sub(r"==\d+== ", "", b)[:1500] for b in errs[:limit])

    def leak_reports(self, limit=4):
        blocks = re.split(r"\n==\d+== \n", self.log)
        leaks = [b for b in blocks if "definitely lost in loss record" in b or "possibly lost in loss record" in b]
        leaks.sort(key=lambda b: -int(re.search(r"([\d,]+) (?:\([\d,]+ direct, [\d,]+ indirect\) )?bytes", b).group(1).replace(",", "")))
        out, seen = [], set()
        for b in leaks:
            text = _frames(b)
            key = "\n".join(re.sub(r"0x[0-9A-F]+", "", x) for x in text.splitlines()[1:])
            if key not in seen:
                seen.add(key)
                out.append(text)
        return "\n\n".join(out[:limit])


def _frames(block, n=8):
    """The loss record's first line and its first frames in the project's code (or any frames)."""
    lines = [re.sub(r"^==\d+== ", "", x).strip() for x in block.strip().splitlines()]
    head = [x for x in lines if "lost in loss record" in x][:1]
    frames = [x for x in lines if x.startswith(("at ", "by "))]
    ours = [x for x in frames if re.search(r"\((?:export|instance|fmu|controller|variables|description|logger|dynamics|lib|mod|[a-z_]+)\.rs:\d+\)", x)
            and "library/" not in x]
    pick = ours[:n] or frames[:n]
    return "\n".join(head + ["   " + re.sub(r"\s+", " ", x)[:170] for x in pick])


def run_memcheck(valgrind, driver, workdir, mode, n, spec_paths, tag):
    log = workdir / f"vg_{tag}_{mode}_{n}.log"
    p = subprocess.run([valgrind, *VALGRIND_ARGS, f"--log-file={log}", str(driver), mode, str(n), *map(str, spec_paths)],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, f"driver failed under valgrind ({mode} {n}): {p.stderr[-2000:]}\n{log.read_text()[-3000:]}"
    return Memcheck(log.read_text(), p.stdout)


def run_native(driver, mode, n, spec_paths):
    p = subprocess.run([str(driver), mode, str(n), *map(str, spec_paths)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"driver failed ({mode} {n}): {p.stderr[-2000:]}"
    return parse_driver(p.stdout)


def test_lifecycles_with_errors_no_invalid_access_and_no_growing_leak(valgrind, driver, workdir, specs):
    """SHORT_CYCLES and LONG_CYCLES (100 and 1000) lifecycles of both FMUs: no memcheck error,
    and the same bytes lost (at unload) after both: nothing is lost per lifecycle."""
    both = [specs["controller"], specs["plant"]]
    with ThreadPoolExecutor(2) as pool:
        short, long_ = pool.map(lambda n: run_memcheck(valgrind, driver, workdir, "cycles", n, both, "both"),
                                [SHORT_CYCLES, LONG_CYCLES])
    for r, n in ((short, SHORT_CYCLES), (long_, LONG_CYCLES)):
        assert r.out.get("cycles") == n
        assert r.errors == 0, f"memcheck found invalid accesses in {n} lifecycles:\n{r.error_reports()}"
    # Every provoked error was logged (11 per controller lifecycle and 11 per plant lifecycle).
    assert long_.out["errors_logged"] >= 20 * LONG_CYCLES
    growth = long_.lost - short.lost
    per_cycle = growth / (LONG_CYCLES - SHORT_CYCLES) if LONG_CYCLES > SHORT_CYCLES else 0
    assert growth <= 0 and long_.possible <= short.possible, (
        f"memory lost grows with the number of lifecycles: {short.lost} bytes after {SHORT_CYCLES}, {long_.lost} after "
        f"{LONG_CYCLES} ({per_cycle:.1f} bytes per lifecycle of both FMUs; possibly lost {short.possible} -> {long_.possible}); "
        f"largest leaks after {LONG_CYCLES}:\n{long_.leak_reports()}")


def test_fmu_states_are_freed_with_their_instance(valgrind, driver, workdir, specs):
    """Every lifecycle leaves two FMU states allocated at fmi2FreeInstance (one saved, one
    deserialized): the FMU must free them with the instance (nothing lost per lifecycle)."""
    failures = []
    for name in ("controller", "plant"):
        with ThreadPoolExecutor(2) as pool:
            a, b = pool.map(lambda n: run_memcheck(valgrind, driver, workdir, "states", n, [specs[name]], name), [5, 25])
        if a.errors or b.errors:
            failures.append(f"{name}: invalid accesses:\n{a.error_reports() or b.error_reports()}")
        growth = b.lost - a.lost
        if growth > 0:
            failures.append(
                f"{name}: FMU states left at fmi2FreeInstance are lost: {a.lost} bytes lost after 5 lifecycles, {b.lost} after 25 "
                f"({growth / 20:.0f} bytes per lifecycle with 2 states left); largest leaks:\n{b.leak_reports(2)}")
    assert not failures, "\n\n".join(failures)


def test_no_leak_per_load_and_unload_of_the_library(valgrind, driver, workdir, specs):
    """dlopen, one lifecycle, dlclose, 1 and 3 times per library: the library unloads each time
    and nothing is lost per load (a static table allocated at first use and never freed is)."""
    failures = []
    for name in ("controller", "plant"):
        with ThreadPoolExecutor(2) as pool:
            a, b = pool.map(lambda n: run_memcheck(valgrind, driver, workdir, "load", n, [specs[name]], name), [1, 3])
        if a.errors or b.errors:
            failures.append(f"{name}: invalid accesses:\n{a.error_reports() or b.error_reports()}")
        if b.out.get("unloaded") != 3:
            failures.append(f"{name}: dlclose did not unload the library ({b.out.get('unloaded')} of 3 unloads; "
                            f"{b.out.get('threads_after_unload', 0) - b.out.get('threads_before_load', 0)} threads still running)")
        per_load = (b.lost - a.lost) / 2
        if per_load > 0:
            failures.append(f"{name}: {per_load:.0f} bytes lost per load and unload of the library "
                            f"({a.lost} after 1, {b.lost} after 3); largest leaks:\n{b.leak_reports()}")
    assert not failures, "\n\n".join(failures)


def test_no_thread_left_after_the_last_free_instance(driver, full_size_specs):
    """Natively, with the default (full-size) configurations and 300 steps of both FMUs: the
    process has as many threads after the last fmi2FreeInstance (and after dlclose) as before
    loading the libraries."""
    out = run_native(driver, "cycles", 1, [full_size_specs["controller"], full_size_specs["plant"]])
    before = out["threads_before_load"]
    assert out["threads_after_last_free"] == before, (
        f"{out['threads_after_last_free'] - before} thread(s) still running after the last fmi2FreeInstance "
        f"(peak {out['threads_peak']}, before loading {before})")
    assert out["threads_after_unload"] == before


def test_heap_does_not_grow_over_4000_native_lifecycles(driver, specs):
    """The same lifecycles natively (fast), two FMU states left at each fmi2FreeInstance: the heap
    in use (mallinfo2) after 4000 lifecycles is within allocator noise (16 KiB) of the heap after
    2000: a leak of 16 bytes (the smallest allocation) per lifecycle would show. The allocator warms up over the first
    thousand or so (the controller alone: 253, 269, 287 and 292 KB in use after 500, 1000, 2000
    and 4000 lifecycles, and 296 KB after 8000), so the comparison starts after it."""
    out = run_native(driver, "states", 4000, [specs["controller"], specs["plant"]])
    grow = out["heap_in_use_at_end"] - out["heap_in_use_at_half"]
    assert grow <= 16 << 10, (f"heap grew by {grow} bytes between lifecycle 2000 and 4000 "
                              f"({grow / 2000:.0f} bytes per lifecycle of both FMUs, two FMU states left at each free)")
