"""A navigation node stopped by SIGSTOP in ``rins run`` (issue 25).

``rins run`` waited forever for the stopped stack, and on SIGTERM printed a RINS/CINS ratio
of two different times. Now a stack whose rows stop for ``--stall-s`` ends the run with one
error naming it and its node's state, the stopped node is continued so that it can stop
cleanly, nothing is left running, and the final table compares the stacks at one time (the
latest both reached) or says it does not compare them.
"""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

from rins_testing import REPO_ROOT, child_env
from rins_testing.pipeline import pipeline_processes, wait_until


def _nav_pid(pipeline_pid: int, ns: str) -> int | None:
    for pid in pipeline_processes(pipeline_pid):
        try:
            argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if any(a.endswith(b"nav_node") for a in argv) and f"__ns:={ns}".encode() in argv:
            return pid
    return None


def test_a_stopped_navigation_node_is_named_and_the_run_ends(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "rins_nav.cli", "run", "--duration", "300", "--rate", "2",
         "--stall-s", "8", "--log-dir", str(tmp_path / "log")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_env(),
        cwd=REPO_ROOT)
    out: list[str] = []
    try:
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + 300
        def rins_past_start() -> bool:  # the RINS stack has rows past t = 0
            return any("rins: t " in ln and "rins: t     0.0 s" not in ln for ln in out)

        while not rins_past_start():
            assert proc.poll() is None and time.monotonic() < deadline, (out, proc.stderr)
            if sel.select(timeout=1.0):
                out.append(proc.stdout.readline())
        pid = _nav_pid(proc.pid, "/rins")
        assert pid is not None
        os.kill(pid, signal.SIGSTOP)
        rest, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    out.append(rest)
    text = "".join(out)
    assert proc.returncode == 1, err
    assert "Traceback" not in err and "Traceback" not in text
    errors = [ln for ln in err.splitlines() if ": error: " in ln]
    assert len(errors) == 1, err
    assert "the RINS stack stopped advancing: no navigation row for 8 s" in errors[0]
    assert "is stopped (SIGSTOP" in errors[0], errors[0]
    ratio = [ln for ln in text.splitlines() if ln.startswith("position error")]
    assert len(ratio) == 1, text
    assert ("the latest time both reached" in ratio[0] or "not compared" in ratio[0]), ratio
    wait_until(lambda: not pipeline_processes(proc.pid), 30, "the pipeline's processes end")
