"""Soak benchmark of the live pipeline: both stacks at 1 kHz, wall clock, for minutes.

Runs ``rins run --wall-clock`` (CINS and RINS, real executables, DDS on loopback) with the
IMU and the encoder at ``--rate-hz`` for ``--duration`` seconds, in the ROS domain the run
picks for itself (read from its first line), and prints:

* drops: for each stack, IMU samples, encoder readings and truth states published by the
  simulators against those received by the navigator, and IMU samples integrated
  (``/diagnostics``); zero expected;
* latency by window: the navigation errors (``nav/error``, ``nav.output_rate_hz``) as they
  arrive here, against the wall time their IMU sample was due (``k / rate`` from the
  simulator's start; the start itself is taken from the earliest row, so the figure is the
  delay beyond the best row: receipt, integration, publication, delivery); p50 / p99 of the
  first window after the warm-up and of the last, and their ratio (within 2x expected);
  the p99 of every window (the trend); also the navigator's own receipt-to-integration
  p50 / p99 (whole run, ``/diagnostics``);
* memory: every process's resident set (``/proc/<pid>/status``) after the warm-up and at the
  end of the run, and the growth (under 5 % expected);
* CPU: each process's CPU time over the run, as a share of one core (``/proc/<pid>/stat``).

::

    . tools/env.sh
    python benchmarks/bench_soak.py                     # 10 minutes, 1 kHz
    python benchmarks/bench_soak.py --duration 60 --json  # the test's version

Exit status 0 when the run finished with zero drops, 1 otherwise (timing and memory are
printed, not judged, unless ``--strict``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from rins_sim.ros import env as ros_env  # noqa: F401 - LOCALHOST discovery for this process

REPO = Path(__file__).resolve().parents[1]
MODES = ("cins", "rins")
SAMPLE_PERIOD_S = 2.0
"""Period of the /proc samples [s]."""


def _proc_nodes(parent: int) -> dict[int, str]:
    """Children of ``parent``: pid -> name (``<ns>/<executable>``)."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            if int(stat[stat.rindex(")") + 2:].split()[1]) != parent:
                continue
            cmd = [c.decode() for c in (d / "cmdline").read_bytes().split(b"\0") if c]
        except (OSError, ValueError, IndexError):
            continue
        if not cmd:  # a zombie (exited, not yet reaped) has no command line
            continue
        exe = next((Path(c).name for c in cmd if "/lib/rins_" in c), Path(cmd[0]).name)
        if exe == "rins" and "record" in cmd:
            exe = "recorder"
        ns = next((c[6:] for c in cmd if c.startswith("__ns:=")), "")
        out[int(d.name)] = f"{ns}/{exe}".lstrip("/")
    return out


def _proc_sample(pid: int) -> tuple[int, float] | None:
    """(resident set [bytes], CPU time [s]) of a process, None once it is gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    m = re.search(r"^VmRSS:\s+(\d+) kB", status, re.M)
    rest = stat[stat.rindex(")") + 2:].split()
    cpu = (int(rest[11]) + int(rest[12])) / os.sysconf("SC_CLK_TCK")
    return (int(m.group(1)) * 1024 if m else 0), cpu


def soak(duration_s: float, rate_hz: float, params: str, warmup_s: float, window_s: float,
         log_dir: str | None = None, timeout_s: float | None = None,
         sets: list[str] | None = None) -> dict[str, Any]:
    """One soak run; the figures (see the module docstring)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from rins_msgs.msg import NavError
    from rins_nav.live.pipeline import terminate
    from rins_sim.ros.node import DIAGNOSTICS_TOPIC, diagnostic_values, output_qos

    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # the run picks a free domain; we listen there
    argv = [sys.executable, "-m", "rins_nav.cli", "run", "--params", params, "--wall-clock",
            "--quiet", "--duration", repr(float(duration_s)),
            "--set", f"imu.rate_hz={float(rate_hz)!r}",
            "--set", f"turntable.encoder_rate_hz={float(rate_hz)!r}"]
    for item in sets or []:
        argv += ["--set", item]
    if log_dir:
        argv += ["--log-dir", log_dir]
    proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    header = proc.stdout.readline()
    m = re.search(r"ROS domain (\d+)", header)
    if m is None:
        out = header + proc.communicate(timeout=60)[0]
        raise RuntimeError(f"rins run did not start:\n{out}")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(m.group(1)),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("rins_soak", context=ctx)
    diag: dict[str, dict[str, str]] = {}
    arrivals: dict[str, list[tuple[int, float]]] = {mode: [] for mode in MODES}
    node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: diag.update({s.name: diagnostic_values(s) for s in arr.status}), 100)
    for mode in MODES:
        node.create_subscription(
            NavError, f"/{mode}/nav/error",
            lambda msg, mode=mode: arrivals[mode].append((msg.imu_samples, time.monotonic())),
            output_qos())
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    names: dict[int, str] = {}
    samples: dict[int, list[tuple[float, int, float]]] = {}
    t0 = time.monotonic()
    last = -SAMPLE_PERIOD_S
    limit = 3.0 * duration_s + 180.0 if timeout_s is None else timeout_s
    stopped = False
    try:
        while proc.poll() is None:
            ex.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last >= SAMPLE_PERIOD_S:
                last = now
                names.update(_proc_nodes(proc.pid))
                running = all(diag.get(f"/{mo}/nav", {}).get("state") == "running"
                              for mo in MODES)
                for pid in names:
                    s = _proc_sample(pid)
                    if s is not None and running:
                        samples.setdefault(pid, []).append((now, *s))
            if now - t0 > limit and not stopped:
                stopped = True  # once: the run stops itself on SIGTERM, with its summary
                proc.terminate()
        out = proc.communicate(timeout=60)[0]
        end = time.monotonic() + 3.0
        while time.monotonic() < end and not all(
                diag.get(f"/{mo}/{n}", {}).get("state") == "done" for mo in MODES
                for n in ("nav", "imu", "turntable")):
            ex.spin_once(timeout_sec=0.1)
    finally:
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        terminate([proc], (60.0, 10.0))  # interrupted here: the run must not outlive us
    r = _figures(proc.returncode, out, diag, arrivals, names, samples, rate_hz, warmup_s,
                 window_s, duration_s)
    r["timed_out_s"] = limit if stopped else None
    return r


def _figures(status: int, out: str, diag: dict[str, dict[str, str]],
             arrivals: dict[str, list[tuple[int, float]]], names: dict[int, str],
             samples: dict[int, list[tuple[float, int, float]]], rate_hz: float,
             warmup_s: float, window_s: float, duration_s: float) -> dict[str, Any]:
    stacks = {}
    for mode in MODES:
        d = {n: diag.get(f"/{mode}/{n}", {}) for n in ("imu", "turntable", "nav")}

        def i(node: str, key: str, d: dict = d) -> int:
            return int(d[node].get(key, -1))

        drops = {"imu": i("imu", "published_imu") - i("nav", "received_imu"),
                 "truth": i("imu", "published_truth") - i("nav", "received_truth"),
                 "not_integrated": i("nav", "total_imu") - i("nav", "integrated_imu")}
        if mode == "rins":
            drops["encoder"] = (i("turntable", "published_encoder")
                                - i("nav", "received_encoder"))
        rows = np.array(arrivals[mode], dtype=float).reshape(-1, 2)
        windows: dict[str, Any] = {}
        if len(rows):
            delay = rows[:, 1] - rows[:, 0] / rate_hz
            delay = delay - delay.min()
            t_row = rows[:, 0] / rate_hz
            first = delay[(t_row >= warmup_s) & (t_row < warmup_s + window_s)]
            lastw = delay[t_row >= duration_s - window_s]
            for key, w in (("first", first), ("last", lastw)):
                if len(w):
                    p50, p99 = np.percentile(w * 1e3, [50.0, 99.0])
                    windows[key] = {"rows": int(len(w)), "p50_ms": float(p50),
                                    "p99_ms": float(p99)}
            edges = np.arange(warmup_s, duration_s, window_s)
            windows["p99_by_window_ms"] = [
                float(np.percentile(delay[(t_row >= a) & (t_row < a + window_s)] * 1e3, 99.0))
                for a in edges if np.any((t_row >= a) & (t_row < a + window_s))]
            if "first" in windows and "last" in windows and windows["first"]["p99_ms"] > 0:
                windows["p99_ratio"] = windows["last"]["p99_ms"] / windows["first"]["p99_ms"]
        stacks[mode] = {
            "state": d["nav"].get("state"), "drops": drops,
            "rejected": sum(int(v) for k, v in d["nav"].items()
                            if k.startswith(("rejected_", "gave_up_"))),
            "publish_retries": sum(int(d[n].get("publish_retries", 0))
                                   for n in ("imu", "turntable")),
            "nav_latency_p50_ms": float(d["nav"].get("latency_p50_ms", "nan")),
            "nav_latency_p99_ms": float(d["nav"].get("latency_p99_ms", "nan")),
            "output_delay": windows,
        }
    procs = {}
    for pid, ss in samples.items():
        if not ss:
            continue
        t = np.array([s[0] for s in ss]) - ss[0][0]
        rss = np.array([s[1] for s in ss], dtype=float)
        after = rss[t >= min(warmup_s, t[-1])]
        base = float(after[0])
        procs[names.get(pid, str(pid))] = {
            "rss_after_warmup_mb": base / 2**20, "rss_end_mb": float(rss[-1]) / 2**20,
            "rss_growth": float(rss[-1]) / base - 1.0 if base else float("nan"),
            "cpu_share": (ss[-1][2] - ss[0][2]) / max(t[-1], 1e-9),
            "cpu_s": ss[-1][2],
        }
    zero = all(st["state"] == "done" and all(v == 0 for v in st["drops"].values())
               for st in stacks.values())
    return {"exit": status, "zero_drops": zero, "duration_s": duration_s, "rate_hz": rate_hz,
            "warmup_s": warmup_s, "window_s": window_s, "stacks": stacks, "processes": procs,
            "output_tail": out.splitlines()[-12:]}


def _print(r: dict[str, Any]) -> None:
    print(f"soak: both stacks at {r['rate_hz']:g} Hz, wall clock, {r['duration_s']:g} s "
          f"(exit {r['exit']}; warm-up {r['warmup_s']:g} s, windows of {r['window_s']:g} s)")
    if r.get("sets"):
        print("  overrides: " + " ".join(r["sets"]))
    for mode, st in r["stacks"].items():
        drops = ", ".join(f"{k} {v}" for k, v in st["drops"].items())
        print(f"  /{mode}: {st['state']}; drops: {drops}; rejected {st['rejected']}; "
              f"publish retries {st['publish_retries']}")
        w = st["output_delay"]
        if "first" in w and "last" in w:
            print(f"    output delay p50 / p99: first window {w['first']['p50_ms']:.2f} / "
                  f"{w['first']['p99_ms']:.2f} ms, last window {w['last']['p50_ms']:.2f} / "
                  f"{w['last']['p99_ms']:.2f} ms (p99 last/first {w.get('p99_ratio', 0):.2f})")
        if w.get("p99_by_window_ms"):
            print("    p99 by window [ms]: "
                  + " ".join(f"{x:.0f}" for x in w["p99_by_window_ms"]))
        print(f"    navigator receipt -> integration (whole run) p50 "
              f"{st['nav_latency_p50_ms']:.3f} ms, p99 {st['nav_latency_p99_ms']:.3f} ms")
    for name, p in sorted(r["processes"].items()):
        print(f"  {name:<18} RSS {p['rss_after_warmup_mb']:7.1f} -> {p['rss_end_mb']:7.1f} MB "
              f"({100 * p['rss_growth']:+.1f} %), CPU {100 * p['cpu_share']:5.1f} % of a core")
    if r.get("timed_out_s"):
        print(f"  not finished after {r['timed_out_s']:g} s of wall time: stopped")
    if not r["zero_drops"]:
        print("  rins run output:\n" + "\n".join("    " + ln for ln in r["output_tail"]))


def main(argv: list[str] | None = None) -> int:
    """Run the soak; print the figures (``--json``: one JSON object)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=600.0, metavar="S",
                   help="length of the run (simulated = wall) [s] (default 600)")
    p.add_argument("--rate-hz", type=float, default=1000.0, metavar="HZ",
                   help="IMU and encoder rate (default 1000)")
    p.add_argument("--warmup", type=float, default=None, metavar="S",
                   help="warm-up excluded from the memory baseline and the first window "
                        "(default min(60, duration / 4))")
    p.add_argument("--window", type=float, default=None, metavar="S",
                   help="latency window (default min(60, duration / 4))")
    p.add_argument("--params", default=str(REPO / "config" / "default.yaml"))
    p.add_argument("--set", action="append", default=[], metavar="SECTION.NAME=VALUE",
                   help="a scenario override for the run (repeatable), e.g. "
                        "nav.output_history=500")
    p.add_argument("--log-dir", default=None)
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="stop the run (SIGTERM) after S seconds of wall time "
                        "(default 3 x duration + 180)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead")
    p.add_argument("--strict", action="store_true",
                   help="also fail on p99 ratio > 2 or memory growth >= 5 %%")
    args = p.parse_args(argv)
    quarter = min(60.0, args.duration / 4.0)
    r = soak(args.duration, args.rate_hz, args.params,
             quarter if args.warmup is None else args.warmup,
             quarter if args.window is None else args.window, args.log_dir, args.timeout,
             args.set)
    r["sets"] = args.set
    if args.json:
        print(json.dumps(r))
    else:
        _print(r)
    ok = r["exit"] == 0 and r["zero_drops"]
    if args.strict:
        ok &= all(st["output_delay"].get("p99_ratio", 99.0) <= 2.0
                  for st in r["stacks"].values())
        ok &= all(p["rss_growth"] < 0.05 for p in r["processes"].values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
