"""Output paths that the machine refuses: a full file system, a name too long, a directory
another command is writing into (issue 25).

The property: one line on stderr naming the file or option and the reason, exit 1 (the
machine refused a write) or 2 (the path cannot work, refused before any work), never a
traceback; two commands never interleave their files in one directory.
"""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rins_testing import REPO_ROOT, child_env
from rins_testing.faults import small_fs

RINS = [sys.executable, "-m", "rins_nav.cli"]


def _rins(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*RINS, *args], capture_output=True, text=True, env=child_env(),
                          cwd=REPO_ROOT, timeout=timeout)


def _one_line_error(proc: subprocess.CompletedProcess, status: int, *needles: str) -> str:
    err = proc.stderr
    assert "Traceback" not in err, err
    assert proc.returncode == status, (proc.returncode, err)
    lines = [ln for ln in err.splitlines() if ": error: " in ln]
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


@pytest.fixture
def full(tmp_path):
    """A 64 KiB file system: the outputs of any verb below overflow it."""
    with small_fs(tmp_path / "full", 64) as mount:
        yield mount


def test_sim_on_a_full_file_system_is_one_line_exit_1(full):
    proc = _rins("sim", "--params", "config/default.yaml", "--duration", "120", "--set",
                 "nav.output_rate_hz=50.0", "--out", str(full / "sim"))
    _one_line_error(proc, 1, "rins sim: error: ", "No space left on device [ENOSPC]")


def test_bag_export_on_a_full_file_system_is_one_line_exit_1(full, tmp_path):
    from rins_testing import bagfuzz

    bag = bagfuzz.make_clean_bag(tmp_path / "bag", duration_s=4.0, chunk_size=1 << 14)
    proc = _rins("bag", "export", str(bag), "--out", str(full / "tables"))
    _one_line_error(proc, 1, "rins bag: error: ", "[ENOSPC]")


def test_campaign_on_a_full_file_system_is_one_line_exit_1(full):
    proc = _rins("campaign", "--params", "config/campaign/mems.yaml", "--params",
                 "config/presets/adis16465_1_population.yaml", "--runs", "3",
                 "--duration", "20", "--workers", "0", "--no-progress",
                 "--out", str(full / "camp"))
    _one_line_error(proc, 1, "rins campaign: error: ", "[ENOSPC]")


@pytest.mark.parametrize("verb", [["sim", "--params", "config/default.yaml"],
                                  ["report", "--quick"],
                                  ["allan", "--params", "config/default.yaml"]])
def test_a_name_too_long_is_refused_before_any_work(tmp_path, verb):
    out = tmp_path / ("x" * 300) / "out"
    proc = _rins(*verb, "--out", str(out))
    line = _one_line_error(proc, 2, "--out", "File name too long", "255 bytes")
    assert len(line) < 400, line  # the path shortened, not 300 characters of it
    assert "%" not in proc.stderr  # refused up front: no progress of a computation


def test_two_commands_never_share_an_output_directory(tmp_path):
    """The second `rins sim --out X` while the first writes there is refused on one line;
    the first one's files are its own."""
    out = tmp_path / "shared"
    first = subprocess.Popen([*RINS, "sim", "--params", "config/default.yaml", "--duration",
                              "3600", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             env=child_env(), cwd=REPO_ROOT)
    try:
        deadline = time.monotonic() + 300
        while True:  # the first holds the directory (its lock is the flock on it)
            assert first.poll() is None, first.stderr.read()
            if out.is_dir():
                fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    fcntl.flock(fd, fcntl.LOCK_UN)
                except BlockingIOError:
                    break
                finally:
                    os.close(fd)
            assert time.monotonic() < deadline, "the first sim never held its --out"
            time.sleep(0.05)  # polling a lock: nothing to spin on
        second = _rins("sim", "--params", "config/default.yaml", "--duration", "10", "--out",
                       str(out))  # the timeout only guards a hang: a loaded machine is slow
        _one_line_error(second, 2, "--out", "another rins command is writing there")
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(timeout=60)
    # released at exit: a third one may write there
    third = _rins("sim", "--params", "config/default.yaml", "--duration", "5", "--out",
                  str(out))
    assert third.returncode == 0, third.stderr
    assert Path(out / "errors.csv").exists()


def _first_row_peak_mib(duration: str, out: Path) -> float:
    """Start ``rins sim`` at a 10 kHz IMU; its peak resident set at its first row [MiB].

    Then SIGINT: it must end with status 130 (the interrupted run's files kept). The
    deadlines only guard against a hang (a loaded machine is slow); nothing is timed.
    """
    from rins_testing.pipeline import wait_until

    proc = subprocess.Popen([*RINS, "sim", "--params", "config/default.yaml", "--duration",
                             duration, "--set", "imu.rate_hz=10000.0", "--no-plot",
                             "--no-progress", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=child_env(), cwd=REPO_ROOT)

    def has_row() -> bool:
        assert proc.poll() is None, proc.stderr.read()
        path = out / "errors.csv"
        return path.exists() and path.read_bytes()[:1 << 16].count(b"\n") >= 2

    try:
        wait_until(has_row, 300, f"the first row of a {duration} s run")
        status = Path(f"/proc/{proc.pid}/status").read_text()
        peak_kib = int(next(ln for ln in status.splitlines()
                            if ln.startswith("VmHWM:")).split()[1])
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=120) == 130, proc.stderr.read()
        assert "Traceback" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
    return peak_kib / 1024.0


def test_the_longest_run_streams_its_rows_and_stops_on_sigint(tmp_path):
    """rins sim --duration 1e7 (the longest allowed) built the output-row indices of the
    whole run before its first row: gigabytes, and at imu.rate_hz=10000 SIGINT went unheard
    inside np.unique of them (issue 25). The rows are now found block by block: the first
    row of a 1e7 s run comes with the memory of a 10 s run, and SIGINT ends it.

    The bound is not a figure (both peaks were 234 MiB, benchmarks/bench_first_row.py): the
    old code held 100,000,001 row indices (800 MB each copy) before that first row."""
    short = _first_row_peak_mib("10", tmp_path / "short")
    longest = _first_row_peak_mib("1e7", tmp_path / "longest")
    assert longest < short + 200.0, (short, longest)


def test_run_recording_onto_a_full_file_system_fails_on_one_line(full, tmp_path):
    """rins run --record onto a full disk exited 0 with the normal table, the bag truncated
    and the recorder's ENOSPC only in its log (issue 25): now the run fails, naming the
    recorder and the reason, and nothing is left running."""
    proc = _rins("run", "--duration", "10", "--rate", "5", "--quiet", "--record",
                 str(full / "bag"), "--log-dir", str(tmp_path / "log"), timeout=400)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert "rins run: error: record exited with status 1" in proc.stderr, proc.stderr
    assert "No space left on device [ENOSPC]" in proc.stderr, proc.stderr
