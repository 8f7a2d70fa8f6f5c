"""``rins run`` end to end: the installed executables as processes, DDS on loopback.

The test process listens over DDS like any other node: to the navigation errors
(``/<mode>/nav/error``) and to every node's counters on ``/diagnostics``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rins_msgs.msg import NavError
from rins_nav.core.offline import run_offline
from rins_nav.live.pipeline import stack_scenario
from rins_sim.ros.node import DIAGNOSTICS_TOPIC, diagnostic_values, output_qos
from rins_sim.world.scenario import load_scenario
from rins_testing import INSTALL, REPO_ROOT, child_env, spin_until
from rins_testing.pipeline import compare_rows

RINS = str(INSTALL / "rins_nav" / "lib" / "rins_nav" / "rins")
PAPER_CASE = REPO_ROOT / "config" / "paper" / "gyro_bias_rins.yaml"
DEFAULT = REPO_ROOT / "config" / "default.yaml"


class Listener:
    """Errors and diagnostics of a run, received over DDS by the test."""

    def __init__(self, node, modes=("cins", "rins")):
        from diagnostic_msgs.msg import DiagnosticArray

        self.node = node
        self.errors: dict[str, dict[int, NavError]] = {m: {} for m in modes}
        self.diag: dict[str, dict[str, str]] = {}
        for m in modes:
            node.create_subscription(
                NavError, f"/{m}/nav/error",
                lambda msg, m=m: self.errors[m].__setitem__(msg.imu_samples, msg), output_qos())
        node.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC,
            lambda arr: self.diag.update({s.name: diagnostic_values(s) for s in arr.status}),
            100)


def _start(spawn, args: list[str], tmp_path: Path) -> subprocess.Popen:
    return spawn([RINS, "run", "--log-dir", str(tmp_path / "log"), *args],
                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=child_env(),
                 cwd=REPO_ROOT)


def _finish(proc: subprocess.Popen, ros_node, timeout_s: float) -> str:
    """Spin the test node until the run exits; its output (a run still going at the
    deadline is stopped with SIGINT, so that it does not outlive the test)."""
    try:
        spin_until(ros_node, lambda: proc.poll() is not None, timeout_s, what="rins run to end")
    except TimeoutError:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
        raise
    out = proc.stdout.read()
    # nothing at exit either (an executor left to the garbage collector once printed
    # "Exception ignored in: Executor.__del__" and a traceback after the final table)
    assert "Traceback" not in out and "Exception ignored" not in out, out[-3000:]
    return out


@pytest.mark.parametrize(("output", "duration"), [("increment", 30.0), ("rate", 20.0)])
def test_live_errors_equal_rins_sim_on_a_paper_case(ros_node, spawn, tmp_path, output,
                                                    duration):
    """A paper case (gyro bias, RINS; and its CINS counterpart) live at 10 x real time on
    /clock, for both IMU output kinds: the errors received over DDS equal ``rins sim``'s to
    1e-9 relative (the rate output is what drifted before the streaming core)."""
    listener = Listener(ros_node)
    proc = _start(spawn, ["--params", str(PAPER_CASE), "--duration", str(duration),
                          "--rate", "10", "--set", f"imu.output={output}", "--quiet"], tmp_path)
    out = _finish(proc, ros_node, 120.0)
    assert proc.returncode == 0, out
    overrides = [f"imu.output={output}", f"shared.duration_s={duration!r}"]
    for mode in ("cins", "rins"):
        sc = stack_scenario(load_scenario(PAPER_CASE, overrides), mode, PAPER_CASE, overrides)
        off = run_offline(sc)
        rows = len({*off.k.tolist(), sc.n_imu_samples})
        spin_until(ros_node, lambda m=mode, r=rows: len(listener.errors[m]) == r, 10.0,
                   what=lambda m=mode: f"{len(listener.errors[m])} error rows of {m}")
        worst = compare_rows(listener.errors[mode], off)
        assert worst <= 1e-9
        fin = off.final.position_m[0]
        assert f"{fin[0]:+.3e}" in out  # the final table printed by rins run
        # the rows rins run received, in its log folder: rins sim's rows (and the last one)
        got = np.loadtxt(tmp_path / "log" / f"errors_{mode}.csv", delimiter=",", skiprows=1)
        t_want, p_want = off.t_s, off.errors.position_m
        if off.k[-1] != sc.n_imu_samples:  # the last sample is a row of its own
            t_want = np.append(t_want, off.final.t_s)
            p_want = np.concatenate([p_want, off.final.position_m])
        np.testing.assert_allclose(got[:, 0], t_want, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[:, 7:10], p_want, rtol=1e-9, atol=1e-12)
    assert "CINS  final" in out and "RINS  final" in out
    # the picture of those rows, named in the final lines
    png = tmp_path / "log" / "errors.png"
    assert f"wrote {png} in " in out and "errors_cins.csv" in out
    assert png.stat().st_size > 20_000
    img = np.asarray(Image.open(png).convert("RGB"))
    assert img.shape[0] >= 500 and 0.01 < np.any(img < 200, axis=-1).mean() < 0.6
    assert "rows, all drawn" in Image.open(png).text["Description"]


def test_sixty_seconds_live_nothing_lost(ros_node, spawn, tmp_path):
    """60 s of scenario data (default MEMS scenario, moving body) from both stacks, at a
    real-time factor of 10 on /clock: every IMU sample, encoder reading and truth published
    is received, and the errors equal the offline ones. Not recording, the IMU nodes
    publish the truth at the output rows only (every 20th of the 12000 samples, and 0)."""
    listener = Listener(ros_node)
    sets = ["shared.trajectory=straight_and_turn", "shared.straight_s=20.0"]
    args = ["--params", str(DEFAULT), "--duration", "60", "--rate", "10", "--quiet"]
    for s in sets:
        args += ["--set", s]
    proc = _start(spawn, args, tmp_path)
    out = _finish(proc, ros_node, 180.0)
    assert proc.returncode == 0, out

    def final_diag() -> bool:
        return all(listener.diag.get(f"/{m}/{n}", {}).get("state") == "done"
                   for m in ("cins", "rins") for n in ("imu", "turntable", "nav"))

    spin_until(ros_node, final_diag, 10.0, what=lambda: str(sorted(listener.diag)))
    for m in ("cins", "rins"):
        imu = listener.diag[f"/{m}/imu"]
        tt = listener.diag[f"/{m}/turntable"]
        nav = listener.diag[f"/{m}/nav"]
        assert int(imu["published_imu"]) == 12000 == int(nav["received_imu"])
        assert int(imu["published_truth"]) == 601 == int(nav["received_truth"])
        assert int(nav["rows_without_truth"]) == 0
        assert int(tt["published_encoder"]) == 12001
        if m == "rins":
            assert int(nav["received_encoder"]) == 12001
        assert int(nav["integrated_imu"]) == 12000
        assert all(int(v) == 0 for k, v in nav.items() if k.startswith(("rejected_",
                                                                          "gave_up_")))
    overrides = [*sets, "shared.duration_s=60.0"]
    for mode in ("cins", "rins"):
        sc = stack_scenario(load_scenario(DEFAULT, overrides), mode, DEFAULT, overrides)
        compare_rows(listener.errors[mode], run_offline(sc))


def _descendants_alive(marker: str) -> list[int]:
    """Processes whose command line mentions ``marker`` (the run's private log dir)."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if marker.encode() in cmd and int(d.name) != os.getpid():
                pids.append(int(d.name))
    return pids


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_every_process_cleanly(ros_node, spawn, tmp_path, sig):
    listener = Listener(ros_node)
    proc = _start(spawn, ["--params", str(DEFAULT), "--duration", "600", "--rate", "1",
                          "--quiet"], tmp_path)
    # 2 s of outputs: the pipeline's own listener has matched the navigators by then
    spin_until(ros_node, lambda: all(len(e) >= 20 for e in listener.errors.values()), 90.0,
               what="both navigators publishing")
    marker = str(tmp_path / "log")
    assert len(_descendants_alive(marker)) == 7  # 2 x 3 nodes and the clock
    t0 = time.monotonic()
    proc.send_signal(sig)
    out = _finish(proc, ros_node, 30.0)
    assert proc.returncode == 0, out
    assert time.monotonic() - t0 < 20.0
    assert f"stopped by {sig.name}" in out, out
    assert "CINS  last" in out and "RINS  last" in out, out
    assert _descendants_alive(marker) == []


@pytest.mark.parametrize("after_s", [1.0, 3.0])
def test_sigterm_during_start_up_leaves_no_traceback_in_any_log(ros_node, spawn, tmp_path,
                                                                 after_s):
    """SIGTERM a second into the run, while the nodes still import: every node's log is
    free of tracebacks (SIGINT inside an import left a KeyboardInterrupt one in each), the
    run says it was stopped, and nothing is left running (issue 25)."""
    proc = _start(spawn, ["--params", str(DEFAULT), "--duration", "600", "--rate", "1",
                          "--quiet", "--record", str(tmp_path / "bag")], tmp_path)
    marker = str(tmp_path / "log")
    deadline = time.monotonic() + 60
    while len(_descendants_alive(marker)) < 2:  # the recorder and the first nodes started
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()
        time.sleep(0.05)  # polling /proc: nothing to spin on
    time.sleep(after_s)  # the moment of the signal is the point of the test
    proc.send_signal(signal.SIGTERM)
    out = _finish(proc, ros_node, 60.0)
    assert "stopped by SIGTERM" in out, out
    logs = sorted((tmp_path / "log").glob("*.log"))
    assert logs
    for log in logs:
        text = log.read_text(errors="replace")
        assert "Traceback" not in text and "KeyboardInterrupt" not in text, (log.name, text)
    assert _descendants_alive(marker) == []


@pytest.mark.parametrize(("sets", "recording", "expected"), [
    ([], False, 20),  # 200 Hz IMU, rows at 10 Hz: the truth at the rows only
    ([], True, 1),  # a bag keeps the truth at every stamp
    (["nav.output_rate_hz=3.0"], False, 1),  # rows not a whole step apart
    (["imu.truth_every=4"], False, 4),  # the user's choice stays
    (["imu.truth_every=4"], True, 4),
])
def test_the_pipeline_publishes_the_truth_at_the_rows(sets, recording, expected):
    from rins_nav.live.pipeline import truth_every

    assert truth_every(load_scenario(DEFAULT, sets), recording) == expected


def test_bad_scenario_is_refused_before_anything_starts(tmp_path):
    proc = subprocess.run([RINS, "run", "--params", str(tmp_path / "none.yaml")],
                          capture_output=True, text=True, env=child_env(), cwd=REPO_ROOT,
                          timeout=60)
    assert proc.returncode == 2
    assert "rins run: error:" in proc.stderr and "cannot read scenario file" in proc.stderr
    proc = subprocess.run([RINS, "run", "--set", "turntable.rate_dps=-5.0"],
                          capture_output=True, text=True, env=child_env(), cwd=REPO_ROOT,
                          timeout=60)
    assert proc.returncode == 2 and "turntable.rate_dps: -5.0 is out of range" in proc.stderr


def test_live_filter_equals_rins_sim(ros_node, spawn, tmp_path):
    """The filter live (coarse alignment, zero-velocity updates, simulated 1 Hz fixes): the
    errors over DDS equal ``rins sim``'s, ``nav/filter`` carries the covariance, and
    ``nav/fix`` and ``nav/odometry`` have it in their covariance fields."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import NavSatFix

    from rins_msgs.msg import FilterState

    listener = Listener(ros_node)
    got: dict[str, list] = {"filter": [], "fix": [], "odom": []}
    ros_node.create_subscription(FilterState, "/rins/nav/filter",
                                 lambda m: got["filter"].append(m), output_qos())
    ros_node.create_subscription(NavSatFix, "/rins/nav/fix", lambda m: got["fix"].append(m),
                                 output_qos())
    ros_node.create_subscription(Odometry, "/rins/nav/odometry",
                                 lambda m: got["odom"].append(m), output_qos())
    sets = ["nav.filter=ekf", "nav.fix_rate_hz=1.0", "nav.align_s=5.0", "nav.zupt=align",
            "nav.fine_align_s=5.0"]
    args = ["--params", str(DEFAULT), "--duration", "20", "--rate", "10", "--quiet"]
    for s in sets:
        args += ["--set", s]
    proc = _start(spawn, args, tmp_path)
    out = _finish(proc, ros_node, 150.0)
    assert proc.returncode == 0, out
    overrides = [*sets, "shared.duration_s=20.0"]
    for mode in ("cins", "rins"):
        sc = stack_scenario(load_scenario(DEFAULT, overrides), mode, DEFAULT, overrides)
        off = run_offline(sc)
        rows = len({*off.k.tolist(), sc.n_imu_samples})
        spin_until(ros_node, lambda m=mode, r=rows: len(listener.errors[m]) == r, 10.0,
                   what=lambda m=mode: f"{len(listener.errors[m])} error rows of {m}")
        assert compare_rows(listener.errors[mode], off) <= 1e-9
    n = len(off.k)  # the rins stack's rows
    spin_until(ros_node, lambda: min(len(v) for v in got.values()) >= n, 10.0,
               what=lambda: str({k: len(v) for k, v in got.items()}))
    last = got["filter"][-1]
    assert last.n_states == 15 and len(last.sigma) == 15 and len(last.sensor_errors) == 6
    fix = got["fix"][-1]
    assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_KNOWN
    sig_n = last.sigma[6]
    assert fix.position_covariance[4] == pytest.approx(sig_n ** 2, rel=1e-9)  # north = ENU y
    assert got["odom"][-1].pose.covariance[0] > 0.0
