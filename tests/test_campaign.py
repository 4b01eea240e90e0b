"""The campaign runner (scripts/campaign.py, docs/campaigns.md) on Dask.

The 16 runs of scripts/campaigns/smoke.toml give bit-identical rows (every parameter, status and
metric; NaN equal to NaN) in a plain loop, on a LocalCluster of two workers and on a cluster of a
scheduler and two workers started here on the loopback address; the runner's co-simulation is the
harness's (a payload run equals scripts/family.py's figure to the bit); an interrupted campaign
resumes where it stopped; a run that times out, fails or kills its worker is recorded as such, and
a worker killed in the middle of a campaign loses no run.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import campaign  # noqa: E402
import family  # noqa: E402
from campaign_report import report  # noqa: E402

SMOKE = ROOT / "scripts" / "campaigns" / "smoke.toml"
DASK = Path(sys.executable).with_name("dask")


@pytest.fixture(scope="module")
def smoke(controller_fmu, plant_fmu):
    return campaign.load(SMOKE)


@pytest.fixture(scope="module")
def plain(smoke, tmp_path_factory):
    """The smoke campaign run one after another in this process."""
    results, counts = campaign.run(smoke, tmp_path_factory.mktemp("plain") / "smoke.parquet", plain=True, progress=False)
    return list(results.rows.values()), counts, results.path


class LoopbackCluster:
    """A `dask scheduler` and `workers` `dask worker`s (one thread each) on 127.0.0.1, as a user starts them."""

    def __init__(self, tmp, workers=2):
        env = {**os.environ, "PYTHONPATH": str(ROOT / "scripts"),
               "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": str(campaign.ALLOWED_FAILURES)}
        self.file = tmp / "scheduler.json"
        self.logs = [open(tmp / f"{name}.log", "w") for name in ["scheduler"] + [f"worker{k}" for k in range(workers)]]
        self.procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                        "--scheduler-file", self.file], env=env, stdout=self.logs[0],
                                       stderr=subprocess.STDOUT, start_new_session=True)]
        deadline = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert self.file.exists(), (tmp / "scheduler.log").read_text()
        time.sleep(0.2)   # the file is complete once the scheduler listens
        self.address = json.loads(self.file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:"), self.address
        self.procs += [subprocess.Popen([DASK, "worker", self.address, "--nthreads", "1", "--no-dashboard",
                                         "--host", "127.0.0.1", "--death-timeout", "60"], env=env, stdout=log,
                                        stderr=subprocess.STDOUT, start_new_session=True)
                       for log in self.logs[1:]]

    def kill_worker(self, k):
        """SIGKILL worker k with its nanny (its process group): it is gone for good."""
        os.killpg(self.procs[1 + k].pid, signal.SIGKILL)

    def close(self):
        for p in reversed(self.procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        for log in self.logs:
            log.close()


@pytest.fixture
def loopback(tmp_path):
    cluster = LoopbackCluster(tmp_path)
    yield cluster
    cluster.close()


def _connect(address, workers=2):
    from distributed import Client
    client = Client(address, timeout="30s")
    client.wait_for_workers(workers, timeout=60)
    return client


# ------------------------------------------------------------------------------- the campaign file
def test_a_campaign_expands_to_its_grid_crossed_with_its_random_samples():
    c = {"name": "t", "controller": {"law": 1}, "grid": {"arm.m2": [1.0, 2.0], "reference.kind": ["circle", "bang"]},
         "random": {"seed": 3, "samples": 5, "plant.load_factor": {"uniform": [1.0, 4.0]},
                    "controller.excitation_seed": {"integers": [1, 9]}}}
    runs = campaign.expand(c)
    assert len(runs) == 2 * 2 * 5
    assert all(r["controller.law"] == 1 and r["dt"] == 0.01 for r in runs)
    assert {(r["arm.m2"], r["reference.kind"]) for r in runs} == {(1.0, "circle"), (1.0, "bang"), (2.0, "circle"), (2.0, "bang")}
    draws = [r["plant.load_factor"] for r in runs[:5]]
    assert len(set(draws)) == 5 and all(1.0 <= v <= 4.0 for v in draws)
    assert all(isinstance(r["controller.excitation_seed"], int) and 1 <= r["controller.excitation_seed"] <= 9 for r in runs)
    # the same samples for every grid point, and again for the same seed; other ones for another seed
    assert [r["plant.load_factor"] for r in runs[5:10]] == draws
    assert [r["plant.load_factor"] for r in campaign.expand(c)[:5]] == draws
    assert [r["plant.load_factor"] for r in campaign.expand({**c, "random": {**c["random"], "seed": 4}})[:5]] != draws
    ids = [campaign.run_id(r) for r in runs]
    assert len(set(ids)) == len(ids)
    assert campaign.axes(c) == ["arm.m2", "reference.kind", "plant.load_factor", "controller.excitation_seed"]
    # runs listed one by one are crossed with the grid and the samples, and their label is an axis
    listed = {**c, "runs": [{"label": "a"}, {"label": "b", "controller.law": 2}]}
    assert len(campaign.expand(listed)) == 2 * len(runs)
    assert campaign.axes(listed)[0] == "label"
    assert {r["controller.law"] for r in campaign.expand(listed) if r["label"] == "b"} == {2}


@pytest.mark.parametrize("bad, message", [
    ({"grid": {"law": [1, 2]}}, "axis 'law'"),
    ({"grid": {"controler.law": [1]}}, "axis 'controler.law'"),
    ({"reference": "spiral"}, "reference 'spiral'"),
    ({"random": {"arm.m1": {"uniform": [1, 2]}}}, "needs `samples`"),
    ({"random": {"samples": 2, "arm.m1": {"normal": [1, 2]}}}, "unknown law 'normal'"),
    ({"runs": [{"key": "x", "use": ["walls"]}], "sets": {"wall": {"wall.gap": 0.02}}}, r"run x: no \[sets.walls\]"),
    ({"runs": [{"controller_law": 2}]}, "axis 'controller_law'"),
])
def test_a_campaign_that_cannot_run_says_why(bad, message):
    with pytest.raises(campaign.CampaignError, match=message):
        campaign.expand({"name": "bad", **bad})


def test_a_campaign_run_is_the_harness_co_simulation(controller_fmu, plant_fmu):
    """light_long's payload figure (scripts/family.py) from a campaign row, to the bit."""
    params = family.ARMS["light_long"]
    spec = {"dt": 0.01, "controller_fmu": "MfoscPlanar2R", "plant_fmu": "Planar2RArm", "reference.kind": "circle",
            "duration": family.T_LOAD + 8.0, "plant.load_time": family.T_LOAD, "plant.load_factor": 2.0,
            "arm.l1": params["link_length[1]"], "arm.l2": params["link_length[2]"],
            "arm.m1": params["link_mass[1]"], "arm.m2": params["link_mass[2]"]}
    row = campaign.execute(spec, campaign.fmu_files({"name": "one"}))
    expected, _ = family.payload("light_long", 0.01)
    assert row["status"] == "ok", row
    assert (row["max_after"], row["rms_before"], row["rms_late"]) == (expected["max_after"], expected["before"], expected["late"])


# ------------------------------------------------------------------------------- executions
def test_the_smoke_campaign_runs_and_reports(plain, tmp_path):
    rows, counts, path = plain
    assert counts == {"done": 16, "failed": 0, "skipped": 0}
    assert len(rows) == 16 and all(r["status"] == "ok" for r in rows), [(r["run_id"], r["error"]) for r in rows]
    # every run switched to control and tracks the circle (within 10 mm, the campaign's held_below)
    assert all(r["control_fraction"] == 1.0 and r["max"] < 0.01 for r in rows), [(r["arm.m2"], r["max"]) for r in rows]
    text = report(path, tmp_path)
    assert "16 runs: ok 16, diverged 0, timeout 0, crashed 0, error 0." in text
    assert "Held: **16 of 16** (100.0 %)" in text
    assert "## `max` against `arm.m2`" in text and "## The 10 worst runs by `max`" in text
    assert "scripts/campaign.py replay scripts/campaigns/smoke.toml RUN_ID" in text
    assert (tmp_path / "smoke.png").stat().st_size > 10_000


def test_a_run_replayed_alone_gives_its_row_and_writes_its_csv_and_plot(smoke, plain, tmp_path, capsys):
    row = plain[0][5]
    campaign.replay(smoke, row["run_id"], tmp_path)
    printed = json.loads(capsys.readouterr().out.split("\nwrote ")[0])
    assert all(campaign.same_value(printed[k], v) for k, v in row.items() if k in printed and k != "fmus"), printed
    assert printed["max"] == row["max"] and printed["run_id"] == row["run_id"]
    csv = (tmp_path / f"run_{row['run_id']}.csv").read_text().splitlines()
    assert csv[0].startswith("t,q1,q2") and len(csv) == 1 + row["steps"]
    assert (tmp_path / f"run_{row['run_id']}.png").stat().st_size > 10_000
    with pytest.raises(campaign.CampaignError, match="no run 'nope'"):
        campaign.replay(smoke, "nope", tmp_path)


def test_a_local_cluster_gives_the_plain_loop_s_rows(smoke, plain, tmp_path):
    results, counts = campaign.run(smoke, tmp_path / "local.parquet", workers=2, progress=False)
    rows = list(results.rows.values())
    assert counts["done"] == 16
    assert campaign.same_metrics(rows, plain[0])
    assert len({r["pid"] for r in rows}) == 2 and os.getpid() not in {r["pid"] for r in rows}
    # and the file holds what the runner returned
    assert campaign.same_metrics(campaign.read(results.path)[0], rows)


def test_a_loopback_cluster_gives_the_plain_loop_s_rows(smoke, plain, loopback, tmp_path):
    results, counts = campaign.run(smoke, tmp_path / "loopback.parquet", scheduler=loopback.address, progress=False)
    rows = list(results.rows.values())
    assert counts["done"] == 16
    assert campaign.same_metrics(rows, plain[0])
    assert len({r["pid"] for r in rows}) >= 2   # both workers ran (one may start late: >= 2 is the claim)


def test_an_interrupted_campaign_resumes_where_it_stopped(smoke, plain, tmp_path):
    path = tmp_path / "resumed.parquet"
    _, first = campaign.run(smoke, path, plain=True, max_runs=5, progress=False)
    assert first == {"done": 5, "failed": 0, "skipped": 11}
    assert len(campaign.read(path)[0]) == 5
    results, second = campaign.run(smoke, path, plain=True, progress=False)
    assert second == {"done": 11, "failed": 0, "skipped": 5}
    assert campaign.same_metrics(list(results.rows.values()), plain[0])
    _, third = campaign.run(smoke, path, plain=True, progress=False)
    assert third == {"done": 0, "failed": 0, "skipped": 16}
    # a row made with other FMUs (another build) is not the run's: it is run again and replaced
    results = campaign.Results(path, smoke)
    stale = sorted(results.rows)[3]
    results.rows[stale] = {**results.rows[stale], "fmus": "0" * 16 + "+" + "0" * 16}
    results.flush()
    results, fourth = campaign.run(smoke, path, plain=True, progress=False)
    assert fourth == {"done": 1, "failed": 0, "skipped": 15}
    assert campaign.same_metrics(list(results.rows.values()), plain[0])


def test_the_scenario_table_is_the_scenario_campaign_s(controller_fmu, plant_fmu, tmp_path):
    """scripts/scenarios.py writes its tables from the campaign runner's rows: the same table as
    the runs made in this process (a wall set, a centre at rest under gravity, a baseline)."""
    import argparse
    import scenarios
    keys = {"hinf_circle", "wall_hybrid", "gravity_bias_circle", "osc_circle"}
    args = argparse.Namespace(sampling=None, only=keys, no_plots=True, out=tmp_path, resume=False, scheduler=None,
                              plain=False)
    rows = scenarios.run_campaign(args)
    direct, _ = scenarios.run_all(keys)
    assert [r["key"] for r in rows] == [m["key"] for m in direct] and len(rows) == 4
    assert scenarios.table(rows) == scenarios.table(direct)
    for row, m in zip(rows, direct):
        assert all(campaign.same_value(row[k], v) for k, v in m.items()), (row, m)
    by = {r["key"]: r for r in rows}
    assert by["wall_hybrid"]["force_max"] > 10.0   # the wall of the set is there (at 10 ms the default sampling loses it)
    assert by["osc_circle"]["source"] == "baseline" and by["osc_circle"].get("control_fraction") is None


# ------------------------------------------------------------------------------- faults
def test_a_run_that_times_out_or_fails_is_recorded_with_its_error(controller_fmu, plant_fmu, tmp_path):
    c = {"name": "faults", "timeout": 1.0, "grid": {"duration": [2.0, 60.0], "controller.law": [1, 99]}}
    results, counts = campaign.run(c, tmp_path / "faults.parquet", plain=True, progress=False)
    by = {(r["duration"], r["controller.law"]): r for r in results.rows.values()}
    assert by[(2.0, 1)]["status"] == "ok"
    assert by[(60.0, 1)]["status"] == "timeout" and "timeout after 1 s" in by[(60.0, 1)]["error"]
    assert 0.9 < by[(60.0, 1)]["elapsed"] < 30
    for duration in (2.0, 60.0):
        assert by[(duration, 99)]["status"] == "error" and "law" in by[(duration, 99)]["error"], by[(duration, 99)]
    assert counts == {"done": 1, "failed": 3, "skipped": 0}
    text = report(results.path, tmp_path)
    assert "## The 3 failed runs" in text and "timeout after 1 s" in text
    # a second pass skips them; --retry-failed runs them again
    assert campaign.run(c, results.path, plain=True, progress=False)[1]["skipped"] == 4
    assert campaign.run(c, results.path, plain=True, retry_failed=True, progress=False)[1] == {"done": 0, "failed": 3, "skipped": 1}


def test_a_scheduler_that_does_not_answer_is_named(tmp_path):
    import socket
    with socket.socket() as s:   # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(campaign.CampaignError, match=f"no Dask scheduler answers at tcp://127.0.0.1:{port}"):
        campaign.connect(f"tcp://127.0.0.1:{port}", timeout="2s")


def test_a_run_that_kills_its_worker_is_recorded_as_crashed(controller_fmu, plant_fmu, tmp_path):
    c = {"name": "crash", "duration": 2.0, "grid": {"fault": ["none", "crash"]}}
    results, counts = campaign.run(c, tmp_path / "crash.parquet", workers=2, progress=False)
    by = {r["fault"]: r for r in results.rows.values()}
    assert by["none"]["status"] == "ok"
    assert by["crash"]["status"] == "crashed" and "worker died" in by["crash"]["error"], by["crash"]
    assert counts == {"done": 1, "failed": 1, "skipped": 0}


def test_a_worker_killed_in_the_middle_of_a_campaign_loses_no_run(smoke, plain, loopback, tmp_path):
    client = _connect(loopback.address)
    try:
        got = []
        done = threading.Event()

        def go():
            try:
                got.append(campaign.run(smoke, tmp_path / "killed.parquet", client=client, progress=False))
            finally:
                done.set()

        thread = threading.Thread(target=go)
        thread.start()
        deadline = time.monotonic() + 120
        while not (tmp_path / "killed.parquet").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not done.is_set(), "the campaign ended before a worker could be killed"
        loopback.kill_worker(0)
        thread.join(timeout=300)
        assert got, "the campaign did not finish"
        results, counts = got[0]
        assert counts == {"done": 16, "failed": 0, "skipped": 0}
        assert campaign.same_metrics(list(results.rows.values()), plain[0])
        assert len(client.nthreads()) == 1   # the killed worker is gone for good
    finally:
        client.close()
