"""rins campaign end to end: seeds, engines (in-process, local cluster, tcp), resume, errors.

The campaigns are small (20 s at 50 Hz, 1 Hz output, a few runs) so that the whole file
takes well under a minute; every engine must give the same bits.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import xarray as xr

from rins_nav import cli
from rins_nav.campaign import store
from rins_nav.campaign.plan import make_plan
from rins_nav.core.offline import run_offline
from rins_sim.world.imu_model import draw_unit, run_seed_sequences
from rins_sim.world.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
FILES = ["--params", str(REPO / "config/campaign/mems.yaml"),
         "--params", str(REPO / "config/presets/adis16465_1_population.yaml")]
SMALL = ["--set", "imu.rate_hz=50.0", "--set", "turntable.encoder_rate_hz=50.0",
         "--duration", "20", "--vary", "turntable.scheme=continuous,reversing",
         "--no-progress"]
DEADLINE_S = 60.0


def _campaign(out: Path, *extra: str, runs: int = 5) -> int:
    return cli.main(["campaign", *FILES, *SMALL, "--runs", str(runs), "--out", str(out),
                     *extra])


def _assert_same_store(a: Path, b: Path) -> None:
    da, db = store.open_dataset(a / store.STORE_NAME), store.open_dataset(b / store.STORE_NAME)
    assert set(da.data_vars) == set(db.data_vars)
    for v in da.data_vars:
        x, y = da[v].values, db[v].values
        assert x.dtype == y.dtype and x.shape == y.shape, v
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), f"{v} differs"
    assert not np.isnan(da["error"].values[..., :9]).any()  # nees_nav: NaN without a filter


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The small campaign computed in this process (no Dask)."""
    out = tmp_path_factory.mktemp("ref")
    assert _campaign(out, "--workers", "0") == 0
    return out


def test_store_opens_with_xarray_and_holds_the_statistics(reference):
    ds = xr.open_zarr(reference / store.STORE_NAME)
    assert dict(ds["error"].sizes) == {"cell": 3, "run": 5, "time": 21, "channel": 10}
    assert list(ds["cell"].values) == ["cins", "scheme=continuous", "scheme=reversing"]
    assert ds.attrs["seed"] == 1 and "dask" in ds.attrs["versions"]
    assert "/**/imu:" in ds.attrs["scenario"]
    e = ds["error"].values
    np.testing.assert_array_equal(ds["mean"].values, e.mean(axis=1))
    np.testing.assert_allclose(ds["rms"].values, np.sqrt((e * e).mean(axis=1)), rtol=1e-15)
    h = np.hypot(e[..., 6], e[..., 7])
    np.testing.assert_array_equal(ds["cep95_m"].values, np.percentile(h, 95.0, axis=1))
    np.testing.assert_array_equal(ds["p50_abs"].values, np.median(np.abs(e), axis=1))
    summary = json.loads((reference / "campaign.json").read_text())
    assert summary["final"][0]["cell"] == "cins"
    assert summary["final"][2]["cep95_m"] == pytest.approx(float(ds["cep95_m"][2, -1]))
    for f in summary["figures"]:
        assert (reference / f).stat().st_size > 10_000
    assert "CEP95" in (reference / "index.html").read_text()


def test_run_i_is_rins_sim_with_imu_run_i(reference):
    """A stored run is one run_offline of the cell's scenario with imu.run = i."""
    plan = make_plan(load_scenario([FILES[1], FILES[3]], ["imu.rate_hz=50.0",
                                                          "turntable.encoder_rate_hz=50.0",
                                                          "shared.duration_s=20.0"]),
                     5, ["turntable.scheme=continuous,reversing"])
    ds = store.open_dataset(reference / store.STORE_NAME)
    res = run_offline(plan.cells[2].run_scenario(3), open_loop=False)
    e = res.errors
    np.testing.assert_array_equal(ds["error"].values[2, 3, :, :9],
                                  np.concatenate([e.attitude_rad, e.velocity_mps,
                                                  e.position_m], axis=1))
    # common random numbers: the same unit in every cell, another unit in another run
    units = [draw_unit(c.run_scenario(3).imu)["gyro_bias_dph"] for c in plan.cells]
    assert all(np.array_equal(u, units[0]) for u in units)
    assert not np.array_equal(units[0], draw_unit(plan.cells[0].run_scenario(4).imu)
                              ["gyro_bias_dph"])


def test_filter_consistency_over_a_campaign(tmp_path):
    """The filter in a campaign (turn-on biases drawn per run, white noise, rate random walk;
    1 Hz fixes): the ensemble mean of ``nees_nav`` stays in its chi-square 95 % band for at
    least 90 % of the stamps, in CINS and RINS cells alike (campaign.json, index.html)."""
    sets = ["imu.gyro_scale_factor_sigma_ppm=[0.0, 0.0, 0.0]",
            "imu.accel_scale_factor_sigma_ppm=[0.0, 0.0, 0.0]",
            "imu.gyro_misalignment_sigma_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            "imu.accel_misalignment_sigma_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            "imu.gyro_bias_instability_dph=0.0", "imu.accel_bias_instability_mps2=0.0",
            "nav.filter=ekf", "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=1.0",
            "nav.filter_attitude_sigma_deg=[0.0001, 0.0001, 0.0001]",
            "nav.filter_velocity_sigma_mps=0.0001", "nav.filter_position_sigma_m=0.0001",
            "imu.rate_hz=50.0", "turntable.encoder_rate_hz=50.0"]
    args = ["campaign", *FILES, "--duration", "60", "--runs", "24", "--workers", "0",
            "--no-progress", "--out", str(tmp_path / "c")]
    for s in sets:
        args += ["--set", s]
    assert cli.main(args) == 0
    summary = json.loads((tmp_path / "c" / "campaign.json").read_text())
    cons = {r["cell"]: r for r in summary["filter_consistency"]}
    assert set(cons) == {"cins", "rins"}
    for r in cons.values():
        assert r["states"] == 9 and r["inside"] >= 0.9, r
    assert "Filter consistency" in (tmp_path / "c" / "index.html").read_text()


def test_seed_sequences_of_a_run():
    ss = run_seed_sequences(5, 7)
    assert ss["noise"].entropy == 5 and ss["noise"].spawn_key == (7, 0)
    assert ss["unit"].spawn_key == (7, 1) and ss["rrw"].spawn_key == (7, 2)
    single = run_seed_sequences(5)
    assert np.array_equal(np.random.default_rng(single["noise"]).standard_normal(4),
                          np.random.default_rng(5).standard_normal(4))


def test_one_and_two_local_workers_give_the_same_bits(reference, tmp_path):
    for k in (1, 2):
        out = tmp_path / f"w{k}"
        assert _campaign(out, "--workers", str(k)) == 0
        _assert_same_store(reference, out)
        assert json.loads((out / "campaign.json").read_text())["workers"] == k


def test_local_workers_keep_the_adaptive_malloc_thresholds(monkeypatch):
    """The local cluster's workers get the engine's environment, not Dask's default
    ``MALLOC_TRIM_THRESHOLD_`` (which made every run 70 % slower), and run without the
    statistical profiler (18 % slower)."""
    from distributed import Client

    from rins_nav.campaign import engine

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    cluster = engine._local_cluster(1)
    try:
        with Client(cluster) as client:
            env = client.run(lambda: {k: os.environ.get(k) for k in
                                      ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS")})
            prof = client.run(lambda dask_worker: sorted(
                k for k in dask_worker.periodic_callbacks if k.startswith("profile")))
    finally:
        cluster.close()
    assert list(env.values()) == [{"MALLOC_TRIM_THRESHOLD_": None, "OMP_NUM_THREADS": "1"}]
    assert list(prof.values()) == [[]]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("DASK_DISTRIBUTED__WORKER__DAEMON", "True")
    return env


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


def test_tcp_cluster_gives_the_in_process_bits(reference, tmp_path):
    """A real scheduler and two workers, separate processes from Dask's entry points."""
    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    py = sys.executable
    procs: list[subprocess.Popen] = []
    log = (tmp_path / "dask.log").open("w")
    try:
        procs.append(subprocess.Popen(
            [py, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(sched_file)],
            stdout=log, stderr=subprocess.STDOUT, env=_env()))
        deadline = time.monotonic() + DEADLINE_S
        while not (sched_file.exists() and sched_file.stat().st_size > 0):
            assert time.monotonic() < deadline, "scheduler did not start"
            assert procs[0].poll() is None, (tmp_path / "dask.log").read_text()
            time.sleep(0.05)  # polling a file, with a deadline
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            procs.append(subprocess.Popen(
                [py, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                 "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"],
                stdout=log, stderr=subprocess.STDOUT, env=_env()))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=DEADLINE_S)  # polls the scheduler
        out = tmp_path / "tcp"
        assert _campaign(out, "--scheduler", address) == 0
        _assert_same_store(reference, out)
        summary = json.loads((out / "campaign.json").read_text())
        assert summary["engine"] == "tcp" and summary["workers"] == 2
    finally:
        _stop(procs[::-1])
        log.close()
    assert all(p.poll() is not None for p in procs)


def _alive(p: psutil.Process) -> bool:
    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _default_sigint() -> None:
    """In the child, before exec: SIGINT to its default action.

    A suite started as a background job of a non-interactive shell (as CI may start it)
    inherits SIGINT ignored, and a Python started so never raises KeyboardInterrupt.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_resume_after_sigint_computes_only_the_missing_runs(tmp_path):
    runs = 40
    out = tmp_path / "camp"
    cmd = [sys.executable, "-m", "rins_nav.cli", "campaign", *FILES, *SMALL, "--runs",
           str(runs), "--workers", "1", "--out", str(out)]
    # 600 s runs (about half a second each): after the third one there is work left for
    # the interrupt to land, however fast the runs have become
    cmd = [c if c != "20" else "600" for c in cmd]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)
    path = out / store.STORE_NAME
    deadline = time.monotonic() + DEADLINE_S
    children: list[psutil.Process] = []
    try:
        while True:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no run finished"
            children = psutil.Process(proc.pid).children(recursive=True) or children
            if (path / "done" / ".zarray").exists() and store.done_runs(path).sum() >= 3:
                break
            time.sleep(0.05)  # polling the store, with a deadline
        # the worker processes held still while the interrupt is sent: no run can finish
        # between the store's count and the signal
        held = []
        for c in children:
            try:
                c.suspend()
                held.append(c)
            except psutil.NoSuchProcess:
                pass
        seen = f"{int(store.done_runs(path).sum())} runs done, exit status {proc.poll()}"
        proc.send_signal(signal.SIGINT)
        for c in held:
            with contextlib.suppress(psutil.NoSuchProcess):
                c.resume()
        out_text, err = proc.communicate(timeout=DEADLINE_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, f"at the interrupt: {seen}\n{out_text}\n{err}"
    assert "interrupted" in err
    assert children  # the local cluster's processes: none outlives the command
    _, alive = psutil.wait_procs(children, timeout=20)
    assert not [c for c in alive if _alive(c)], alive
    done_before = int(store.done_runs(path).sum())
    assert 3 <= done_before < runs
    long = [a if a != "20" else "600" for a in SMALL]
    args = ["campaign", *FILES, *long, "--runs", str(runs), "--out", str(out),
            "--workers", "0"]
    assert cli.main([*args, "--resume"]) == 0
    summary = json.loads((out / "campaign.json").read_text())
    assert summary["computed_runs"] == runs - done_before
    ref = tmp_path / "ref"
    assert cli.main([*args[:-3], str(ref), "--workers", "0"]) == 0
    _assert_same_store(ref, out)


def test_sigterm_while_the_engine_starts_leaves_no_process_and_no_store(tmp_path):
    """The local cluster starts in the background while the store is created: a TERM at
    that moment stops the command with its interrupt status, closes the cluster once its
    start is done (no worker outlives the command) and removes the empty store."""
    out = tmp_path / "camp"
    cmd = [sys.executable, "-m", "rins_nav.cli", "campaign", *FILES, *SMALL, "--runs", "4",
           "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + DEADLINE_S
    children: list[psutil.Process] = []
    try:
        while not children:  # the cluster's first process: the engine is starting
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no cluster process started"
            children = psutil.Process(proc.pid).children(recursive=True)
            time.sleep(0.02)  # polling the process tree, with a deadline
        proc.send_signal(signal.SIGTERM)
        out_text, err = proc.communicate(timeout=DEADLINE_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, f"{out_text}\n{err}"
    assert "interrupted" in err and "Traceback" not in err, err
    _, alive = psutil.wait_procs(children, timeout=20)
    assert not [c for c in alive if _alive(c)], alive
    assert not (out / store.STORE_NAME).exists()


@pytest.mark.parametrize(("extra", "names"), [
    (["--vary", "turntable.scheme"], "--vary 'turntable.scheme'"),
    (["--vary", "turntable.schema=none,continuous"], "turntable.schema"),
    (["--vary", "turntable.scheme=none,bogus"], "bogus"),
    (["--vary", "imu.run=1,2"], "imu.run"),
    (["--set", "imu.gyro_bias_sigma_dph=[-1.0, 0.0, 0.0]"], "imu.gyro_bias_sigma_dph[0]"),
    (["--scheduler", "127.0.0.1:8786"], "--scheduler '127.0.0.1:8786'"),
    (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler tcp://127.0.0.1:1"),
    (["--runs", "0"], "--runs"),
    (["--runs", "1000000000"], "against at most 4,000,000 chunks"),  # refused up front
])
def test_bad_input_is_refused_in_one_line(tmp_path, capsys, extra, names):
    args = ["campaign", *FILES, "--runs", "2", "--duration", "1", "--no-progress",
            "--out", str(tmp_path / "x"), *extra]
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("rins campaign: error: "), err
    assert names in err
    assert not (tmp_path / "x" / store.STORE_NAME).exists()


def test_a_campaign_without_any_imu_error_says_so_like_rins_sim(tmp_path, capsys):
    """Without the population preset every unit is ideal and every CEP 0: warned, once."""
    args = ["campaign", "--params", str(REPO / "config/campaign/mems.yaml"), "--runs", "2",
            "--duration", "1", "--workers", "0", "--no-progress", "--no-cins",
            "--out", str(tmp_path / "ideal")]
    assert cli.main(args) == 0
    err = capsys.readouterr().err
    assert err.count("rins campaign: warning: every IMU error is zero") == 1, err
    assert cli.main([*args[:-1], str(tmp_path / "real"), *FILES[2:]]) == 0
    assert "every IMU error is zero" not in capsys.readouterr().err


def test_resume_computes_again_the_runs_whose_chunks_are_missing_or_unreadable(
        reference, tmp_path, capsys):
    """A deleted chunk read as NaN (TypeError in the pages), a garbage one raised blosc's
    RuntimeError (issue 25): --resume names them on one line, computes those runs again,
    and the store is the reference's, bit for bit; a store whose metadata is garbage is
    one line, exit 2."""
    import shutil

    out = tmp_path / "damaged"
    shutil.copytree(reference, out)
    zs = out / store.STORE_NAME
    (zs / "error" / "1.3.0.0").unlink()
    (zs / "error" / "0.1.0.0").write_bytes(np.random.default_rng(0).bytes(200))
    assert _campaign(out, "--workers", "0", "--resume") == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "computed again" in ln]
    assert len(lines) == 1, err
    assert "2 runs" in lines[0] and "error/0.1.0.0 is unreadable" in lines[0]
    assert "error/1.3.0.0 is missing" in lines[0]
    _assert_same_store(reference, out)
    (zs / ".zmetadata").write_bytes(b"\x81garbage")
    assert _campaign(out, "--workers", "0", "--resume") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "the store is damaged" in err, err
