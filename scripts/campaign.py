"""Campaigns: many closed-loop co-simulations of the controller FMU and the plant FMU, described
by one TOML file and run on Dask (docs/campaigns.md).

Usage:
  .venv/bin/python scripts/campaign.py run CAMPAIGN.toml [--out RESULTS.parquet] [--scheduler tcp://HOST:PORT]
                                       [--workers N] [--plain] [--retry-failed] [--max-runs N] [--no-progress]
      runs every run of the campaign not yet in RESULTS (default out/campaigns/NAME.parquet): on a
      distributed.LocalCluster of this machine's cores (N workers), on the Dask cluster of --scheduler,
      or one after another in this process (--plain). --retry-failed runs again the runs recorded as
      timeout, crashed or error. Then writes the report (campaign_report.py) beside RESULTS.
      --write-docs also puts the report into docs/campaigns.md and docs/campaign_NAME.png.
  .venv/bin/python scripts/campaign.py report RESULTS.parquet [--out DIR]
  .venv/bin/python scripts/campaign.py replay CAMPAIGN.toml RUN_ID [--out DIR]
      runs one run alone in this process, prints its metrics, writes DIR/run_ID.csv and .png.
  .venv/bin/python scripts/campaign.py bench CAMPAIGN.toml [--runs N] [--write-docs]
      runs per second in a plain loop and on LocalClusters of 1 and 2 workers, and the overhead per task.

A run is a task: it takes the FMUs from the worker's memory (sent to each worker once and
extracted once per worker process), runs the co-simulation (scripts/cosim.py) and returns one row:
its parameters, its status (ok, diverged, timeout, crashed, error), its metrics.
"""
import argparse
import hashlib
import itertools
import json
import os
import shlex
import signal
import socket
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cosim import FMU_DIR, ROOT  # noqa: E402
from runs import REFERENCES, SECTIONS, FmuFile, RunTimeout, SpecError, check_name, simulate  # noqa: E402

FAILED = ("timeout", "crashed", "error")   # a run that gave no metrics
ALLOWED_FAILURES = 2   # a run on a worker that died this many times more is recorded as crashed
DEFAULT_TIMEOUT = 600.0   # s of wall clock per run
DEFAULT_OUT = ROOT / "out" / "campaigns"


class CampaignError(SpecError):
    """A campaign file that cannot be run, with the reason."""


# ------------------------------------------------------------------------------- the campaign
def load(path):
    """The campaign of the TOML file `path` (a dict), its name defaulting to the file's stem."""
    path = Path(path)
    with open(path, "rb") as f:
        c = tomllib.load(f)
    c.setdefault("name", path.stem)
    c["_file"] = str(path.resolve())
    return c


def _fixed(c):
    """The parameters every run of campaign `c` shares, as flat keys."""
    spec = {"dt": float(c.get("dt", 0.01)), "controller_fmu": c.get("controller_fmu", "MfoscPlanar2R"),
            "plant_fmu": c.get("plant_fmu", "Planar2RArm"), "reference.kind": "circle"}
    for key in ("duration", "series_every", "fault"):
        if key in c:
            spec[key] = c[key]
    ref = c.get("reference", {})
    c = {**c, "reference": {"kind": ref} if isinstance(ref, str) else ref}   # reference = "circle" is [reference] kind
    for section in SECTIONS:
        for k, v in c.get(section, {}).items():
            spec[f"{section}.{k}"] = v
    return spec


def _check_axis(name):
    try:
        check_name(name)
    except SpecError as exc:
        raise CampaignError(f"axis {exc}") from None


def _explicit(c):
    """The campaign's explicit runs (`runs`, default one empty run), each with the named parameter
    sets of its `use` ([sets.NAME] tables of flat keys) merged first."""
    sets = c.get("sets", {})
    out = []
    for k, run in enumerate(c.get("runs", [{}])):
        run = dict(run)
        merged = {}
        for name in run.pop("use", []):
            if name not in sets:
                raise CampaignError(f"run {run.get('key', k)}: no [sets.{name}] (sets: {sorted(sets)})")
            merged.update(sets[name])
        merged.update(run)
        for name in merged:
            _check_axis(name)
        out.append(merged)
    return out


def _draw(rng, name, law):
    """One random value of axis `name` drawn by `law` ({uniform|log_uniform|integers = [a, b]} or {choice = [...]})."""
    if not isinstance(law, dict) or len(law) != 1:
        raise CampaignError(f"random axis {name!r}: one of uniform, log_uniform, integers = [a, b] or choice = [...]")
    (kind, arg), = law.items()
    if kind == "choice":
        return arg[int(rng.integers(len(arg)))]
    a, b = arg
    if kind == "uniform":
        return float(rng.uniform(a, b))
    if kind == "log_uniform":
        return float(np.exp(rng.uniform(np.log(a), np.log(b))))
    if kind == "integers":
        return int(rng.integers(a, b + 1))
    raise CampaignError(f"random axis {name!r}: unknown law {kind!r}")


def axes(c):
    """The names of the swept axes of campaign `c`: `label` if it lists several runs, then its
    grid's, then its random ones'."""
    listed = ["label"] if len(c.get("runs", [])) > 1 else []
    return listed + list(c.get("grid", {})) + [k for k in c.get("random", {}) if k not in ("seed", "samples")]


def expand(c):
    """The runs of campaign `c`: each of its explicit runs (`runs`) crossed with every point of its
    grid (the axes' values crossed, in the file's order) and every random sample (`samples` draws
    with `seed`), over the fixed parameters."""
    grid = c.get("grid", {})
    random = dict(c.get("random", {}))
    for name in axes(c):
        _check_axis(name)
    points = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    samples = [{}]
    if random:
        rng = np.random.default_rng(random.pop("seed", 0))
        n = random.pop("samples", None)
        if n is None:
            raise CampaignError("[random] needs `samples`")
        samples = [{name: _draw(rng, name, law) for name, law in random.items()} for _ in range(int(n))]
    fixed = _fixed(c)
    runs = [{**fixed, **e, **p, **s} for e in _explicit(c) for p in points for s in samples]
    for spec in runs:
        if spec["reference.kind"] not in REFERENCES:
            raise CampaignError(f"reference {spec['reference.kind']!r}: one of {REFERENCES}")
    return runs


def run_id(spec):
    """A run's identity: a digest of its parameters (the same run in another campaign file has the same id)."""
    return hashlib.sha1(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:12]


# ------------------------------------------------------------------------------- in the worker
def fmu_files(c):
    """The controller's and the plant's FmuFile of every run of campaign `c` (by FMU name or path)."""
    out = {}
    for spec in expand(c):
        for key in ("controller_fmu", "plant_fmu"):
            name = spec[key]
            if name not in out:
                path = Path(name) if name.endswith(".fmu") else FMU_DIR / f"{name}.fmu"
                if not path.is_file():
                    raise CampaignError(f"{path} is missing: build the FMUs with `cargo run --release -p fmu-build`")
                data = path.read_bytes()
                out[name] = FmuFile(name, hashlib.sha256(data).hexdigest(), data)
    return out


_DEFAULT_FMUS = {}


def default_fmu_files():
    """The FmuFile of each default FMU (the 2R controller and plant), read once in this process:
    the FMUs of runs made in-process (scenarios.py, family.py, the tests)."""
    if not _DEFAULT_FMUS:
        _DEFAULT_FMUS.update(fmu_files({"name": "default"}))
    return _DEFAULT_FMUS


def execute(spec, fmus, timeout=DEFAULT_TIMEOUT):
    """One run as a row: its id, parameters, status and metrics (the task a worker runs; it never
    raises: an exception in the run is recorded as the run's error)."""
    start = time.perf_counter()
    row = {"run_id": run_id(spec), **spec, "fmus": fmu_digest(spec, fmus)}
    try:
        if spec.get("fault") == "crash":   # the drill of docs/campaigns.md: a run that kills its worker
            os.kill(os.getpid(), signal.SIGKILL)
        m, _ = simulate(spec, fmus, None if timeout is None else time.monotonic() + timeout)
        row.update(m, status="diverged" if m["diverged"] else "ok", error=None)
    except RunTimeout as exc:
        row.update(status="timeout", error=f"timeout after {timeout:g} s: {exc}")
    except Exception as exc:   # noqa: BLE001 -- the run's failure is its result
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    row.update(elapsed=time.perf_counter() - start, host=socket.gethostname(), pid=os.getpid())
    return row


def fmu_digest(spec, fmus):
    """Which FMUs a run ran with (their digests): a row made with others is not this run's."""
    return "+".join(fmus[spec[k]].digest[:16] for k in ("controller_fmu", "plant_fmu"))


def _hold(fmu):
    """The task whose result is an FMU's bytes (see _distributed)."""
    return fmu


def crashed(spec, fmus, reason, status="crashed"):
    """The row of a run whose worker died under it (as often as the scheduler allows), or of
    another run the cluster could not run."""
    return {"run_id": run_id(spec), **spec, "fmus": fmu_digest(spec, fmus), "status": status, "error": reason}


# ------------------------------------------------------------------------------- the results
class Results:
    """The rows of a campaign's results file (Parquet), rewritten atomically as rows arrive (at most
    once a second, and at close), so that an interrupted campaign keeps what it finished."""

    def __init__(self, path, campaign):
        self.path = Path(path)
        self.meta = {"campaign": json.dumps({k: v for k, v in campaign.items()}, default=str)}
        self.rows = {}
        if self.path.exists():
            import pyarrow.parquet as pq
            for row in pq.read_table(self.path).to_pylist():
                self.rows[row["run_id"]] = row
        self._written, self._cost = 0.0, 0.0

    def has(self, rid, fmus):
        """Whether the file holds run `rid` made with the FMUs of digest `fmus`."""
        return rid in self.rows and self.rows[rid].get("fmus") == fmus

    def failed(self, rid):
        return self.rows[rid]["status"] in FAILED

    def add(self, row):
        self.rows[row["run_id"]] = row
        # at most once a second, and spending at most a tenth of the time writing (rows with time series)
        if time.monotonic() - self._written > max(1.0, 10 * self._cost):
            self.flush()

    def flush(self):
        import pyarrow as pa
        import pyarrow.parquet as pq
        rows = list(self.rows.values())
        keys = list(dict.fromkeys(k for row in rows for k in row))
        table = pa.Table.from_pylist([{k: row.get(k) for k in keys} for row in rows])
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **self.meta})
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        start = time.monotonic()
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        self._written = time.monotonic()
        self._cost = self._written - start


def read(path):
    """(rows, campaign) of a results file."""
    import pyarrow.parquet as pq
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    return table.to_pylist(), json.loads(meta.get(b"campaign", b"{}"))


# ------------------------------------------------------------------------------- the runner
def _progress(total, enabled, name):
    from tqdm import tqdm
    return tqdm(total=total, desc=name, unit="run", disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def local_cluster(workers=None):
    """A distributed.LocalCluster of `workers` processes (default: this machine's cores), one thread each."""
    import dask
    import logging
    from distributed import LocalCluster
    n = workers or len(os.sched_getaffinity(0))
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        # the workers' own logs stay quiet (a run's failure is in its row; a worker that dies under a
        # run is counted by the scheduler), down to the heartbeats they miss while the cluster closes
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                            silence_logs=logging.CRITICAL)


def connect(scheduler=None, workers=None, timeout="30s"):
    """A Client of the cluster at `scheduler`, or of a new LocalCluster; its workers must run one
    thread each (a run's FMU instances are named per process, scripts/cosim.py)."""
    from distributed import Client
    if scheduler is None:
        cluster = local_cluster(workers)
        client = Client(cluster)
        client._campaign_cluster = cluster
    else:
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise CampaignError(f"no Dask scheduler answers at {scheduler}: {exc}") from None
        try:
            client.wait_for_workers(1, timeout=60)
        except TimeoutError:
            client.close()
            raise CampaignError(f"no worker joined the scheduler at {scheduler} within 60 s "
                                "(`PYTHONPATH=scripts .venv/bin/dask worker ADDRESS --nthreads 1`)") from None
    threads = client.nthreads()
    if any(n != 1 for n in threads.values()):
        client.close()
        raise CampaignError(f"workers {threads}: each must run one thread (`dask worker ... --nthreads 1`): "
                            "the FMU instances of a run are named per process")
    return client


def close(client):
    cluster = getattr(client, "_campaign_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def run(campaign, out=None, scheduler=None, workers=None, plain=False, retry_failed=False, max_runs=None,
        progress=True, client=None):
    """Run every run of `campaign` not yet in its results file `out`; returns (Results, counts). The
    runs go to `client` if given, else to a LocalCluster (or the cluster at `scheduler`), or one
    after another in this process with `plain`."""
    out = Path(out or DEFAULT_OUT / f"{campaign['name']}.parquet")
    results = Results(out, campaign)
    specs = expand(campaign)
    fmus = fmu_files(campaign)
    todo = [s for s in specs if not results.has(run_id(s), fmu_digest(s, fmus)) or (retry_failed and results.failed(run_id(s)))]
    if len(set(map(run_id, specs))) != len(specs):
        raise CampaignError("two runs of the campaign have the same parameters")
    todo = todo[:max_runs] if max_runs is not None else todo
    timeout = campaign.get("timeout", DEFAULT_TIMEOUT)
    counts = {"done": 0, "failed": 0, "skipped": len(specs) - len(todo)}
    bar = _progress(len(todo), progress, campaign["name"])

    def record(row):
        results.add(row)
        counts["failed" if row["status"] in FAILED else "done"] += 1
        bar.set_postfix(done=counts["done"], failed=counts["failed"], refresh=False)
        bar.update()

    try:
        if todo:
            if plain:
                for spec in todo:
                    record(execute(spec, fmus, timeout))
            else:
                _distributed(todo, fmus, timeout, record, client, scheduler, workers)
    finally:
        bar.close()
        results.flush()
    return results, counts


def _distributed(todo, fmus, timeout, record, client, scheduler, workers):
    from distributed import as_completed
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker
    own = client is None
    client = client or connect(scheduler, workers)
    try:
        # Each FMU is the result of a task that holds its bytes: a worker fetches it from a peer once
        # and keeps it, and if every worker holding it dies the scheduler computes it again (data
        # scattered with Client.scatter would be lost with them).
        held = {name: client.submit(_hold, f, key=f"fmu-{f.digest[:16]}-{time.monotonic_ns()}") for name, f in fmus.items()}
        by_key = {f"run-{run_id(s)}-{os.getpid()}-{time.monotonic_ns()}": s for s in todo}
        futures = client.map(execute, list(by_key.values()), fmus=held, timeout=timeout, key=list(by_key), pure=False)
        for future in as_completed(futures):
            spec = by_key[future.key]
            try:
                record(future.result())
            except KilledWorker as exc:
                record(crashed(spec, fmus, f"its worker died {ALLOWED_FAILURES + 1} times running it (KilledWorker: {exc})"))
            except FutureCancelledError as exc:
                record(crashed(spec, fmus, f"cancelled: {exc}"))
            except Exception as exc:   # noqa: BLE001 -- e.g. a worker that cannot import this module
                record(crashed(spec, fmus, f"{type(exc).__name__}: {exc}", status="error"))
            future.release()
    finally:
        if own:
            close(client)


# ------------------------------------------------------------------------------- the commands
def replay(campaign, rid, out):
    """Run `rid` alone in this process; print its metrics, write out/run_RID.csv and .png."""
    from cosim import write_csv
    from scenarios import plot
    specs = {run_id(s): s for s in expand(campaign)}
    if rid not in specs:
        raise CampaignError(f"no run {rid!r} in {campaign['name']} ({len(specs)} runs)")
    m, r = simulate(specs[rid], fmu_files(campaign))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / f"run_{rid}.csv", r)
    plot(rid, r, out)
    os.replace(out / f"scenario_{rid}.png", out / f"run_{rid}.png")
    print(json.dumps({"run_id": rid, **specs[rid], **m}, indent=1))
    print(f"wrote {out / f'run_{rid}.csv'} and {out / f'run_{rid}.png'}")


def bench(campaign, n):
    """Runs per second: a plain loop, then LocalClusters of 1 and 2 workers, on the first `n` runs;
    returns the Markdown table."""
    from distributed import Client
    specs = expand(campaign)[:n]
    fmus = fmu_files(campaign)
    timeout = campaign.get("timeout", DEFAULT_TIMEOUT)
    execute(specs[0], fmus, timeout)   # extract the FMUs in this process, as a worker does before its first run
    t0 = time.perf_counter()
    rows = [execute(s, fmus, timeout) for s in specs]
    plain = time.perf_counter() - t0
    mean = plain / len(specs)
    lines = [f"{len(specs)} runs of `{campaign['name']}`, {mean:.2f} s each in the plain loop, on {os.cpu_count()} cores:", "",
             "| execution | start [s] | runs/s | runs/s with the start | speed-up | core time per task beyond the plain loop's | rows as the plain loop's |",
             "|---|---|---|---|---|---|---|",
             f"| plain loop | 0 | {len(specs) / plain:.3f} | {len(specs) / plain:.3f} | 1 | 0 | - |"]
    for workers in (1, 2):
        t0 = time.perf_counter()
        cluster = local_cluster(workers)
        client = Client(cluster)
        started = time.perf_counter() - t0
        t1 = time.perf_counter()
        got = []
        _distributed(specs, fmus, timeout, got.append, client, None, None)
        wall = time.perf_counter() - t1
        client.close()
        cluster.close()
        extra = (wall * workers - plain) / len(specs)
        lines.append(f"| LocalCluster, {workers} worker{'s' if workers > 1 else ''} | {started:.1f} | {len(specs) / wall:.3f} "
                     f"| {len(specs) / (wall + started):.3f} | {plain / wall:.2f} | {extra * 1e3:+.0f} ms ({100 * extra / mean:+.1f} %) "
                     f"| {'bit-identical' if same_metrics(rows, got) else 'DIFFERENT'} |")
    return "\n".join(lines) + "\n"


METRIC_SKIP = ("elapsed", "host", "pid")   # per execution, not per run


def _metric_rows(rows):
    """Rows without their per-execution columns, sorted by run id (to compare executions)."""
    return sorted(({k: v for k, v in r.items() if k not in METRIC_SKIP} for r in rows), key=lambda r: r["run_id"])


def same_value(a, b):
    """Equal, or both NaN."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b))


def same_metrics(rows_a, rows_b):
    """Whether two executions of the same runs gave bit-identical rows (NaN equal to NaN), apart from
    the per-execution columns (elapsed, host, pid)."""
    a, b = _metric_rows(rows_a), _metric_rows(rows_b)
    return len(a) == len(b) and all(x.keys() == y.keys() and all(same_value(x[k], y[k]) for k in x) for x, y in zip(a, b))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run")
    p.add_argument("campaign", type=Path)
    p.add_argument("--out", type=Path)
    p.add_argument("--scheduler")
    p.add_argument("--workers", type=int)
    p.add_argument("--plain", action="store_true")
    p.add_argument("--retry-failed", action="store_true")
    p.add_argument("--max-runs", type=int)
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-report", action="store_true")
    p.add_argument("--write-docs", action="store_true", help="also the report into docs/campaigns.md")
    p = sub.add_parser("report")
    p.add_argument("results", type=Path)
    p.add_argument("--out", type=Path)
    p = sub.add_parser("replay")
    p.add_argument("campaign", type=Path)
    p.add_argument("run_id")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT / "replay")
    p = sub.add_parser("bench")
    p.add_argument("campaign", type=Path)
    p.add_argument("--runs", type=int, default=16)
    p.add_argument("--write-docs", action="store_true", help="also the table into docs/campaigns.md")
    args = ap.parse_args(argv)
    try:
        if args.command == "run":
            c = load(args.campaign)
            t0 = time.perf_counter()
            results, counts = run(c, args.out, args.scheduler, args.workers, args.plain, args.retry_failed,
                                  args.max_runs, not args.no_progress)
            print(f"{c['name']}: {counts['done']} runs done, {counts['failed']} failed, {counts['skipped']} already in "
                  f"{results.path} ({time.perf_counter() - t0:.0f} s)")
            if args.write_docs:
                from campaign_report import write_docs
                write_docs(results.path, shlex.join([".venv/bin/python", "scripts/campaign.py", *sys.argv[1:]]))
            elif not args.no_report:
                from campaign_report import report
                report(results.path)
        elif args.command == "report":
            from campaign_report import report
            report(args.results, args.out)
        elif args.command == "replay":
            replay(load(args.campaign), args.run_id, args.out)
        else:
            text = bench(load(args.campaign), args.runs)
            print(text)
            if args.write_docs:
                from docs_tables import splice
                command = shlex.join([".venv/bin/python", "scripts/campaign.py", *sys.argv[1:]])
                splice(ROOT / "docs" / "campaigns.md", "campaign_bench", f"Measured with `{command}`:\n\n{text}")
    except CampaignError as exc:
        sys.exit(f"campaign.py: {exc}")


if __name__ == "__main__":
    main()
