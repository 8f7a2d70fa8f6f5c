"""Benchmark of the live pipeline: messages published, received, dropped; nav latency.

Runs ``rins run`` (real executables, one process per node, DDS on loopback) with the IMU and
the encoder at the same rate, live in real time (``--wall-clock``, no ``/clock``), and reads
every node's counters from ``/diagnostics``:

* published: IMU samples and encoder readings the simulators published;
* received: the messages the navigation node received on ``imu/data`` and ``encoder``;
* dropped: published - received (must be 0);
* latency: per IMU sample, from the receipt of its message by the navigation node to its
  integration by the navigator (this includes waiting for the encoder reading after it,
  which the interpolation needs), p50 / p99 / max;
* CPU: seconds of CPU of each process over the run (from /proc).

::

    . tools/env.sh
    python benchmarks/bench_pipeline.py                      # 1 kHz, 60 s, RINS stack
    python benchmarks/bench_pipeline.py --rates 1000 2000 5000 --duration 30

The exit status is 0 when every rate ran with zero drops.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from rins_sim.ros import env as ros_env  # noqa: F401 - LOCALHOST discovery for this process and children

REPO = Path(__file__).resolve().parents[1]


def _children_cpu(root_pid: int) -> dict[str, float]:
    """CPU seconds (user + system) of the descendants of ``root_pid``, by command name."""
    tick = os.sysconf("SC_CLK_TCK")
    parents: dict[int, int] = {}
    info: dict[int, tuple[str, float]] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        rest = stat[stat.rindex(")") + 2:].split()
        parents[int(d.name)] = int(rest[1])
        name = " ".join(Path(c.decode()).name for c in cmd[:2] if c)
        for a in cmd:
            if a.startswith(b"__ns:="):
                name += " " + a.decode()[6:]
        info[int(d.name)] = (name, (int(rest[11]) + int(rest[12])) / tick)
    out: dict[str, float] = {}
    for pid, (name, cpu) in info.items():
        p = pid
        while p in parents and p != root_pid and p > 1:
            p = parents[p]
        if p == root_pid and pid != root_pid and "_node" in name:
            out[f"{name} [{pid}]"] = cpu
    return out


def run_rate(rate_hz: float, duration_s: float, mode: str, params: str, timeout_s: float
             ) -> dict[str, object]:
    """One live run at ``rate_hz``; returns the figures."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor

    from rins_nav.live.pipeline import terminate
    from rins_sim.ros.node import DIAGNOSTICS_TOPIC, diagnostic_values

    ctx = rclpy.Context()
    domain = os.environ.get("ROS_DOMAIN_ID") or str(ros_env.test_domain_id())
    rclpy.init(context=ctx, domain_id=int(domain))
    node = rclpy.create_node("rins_bench", context=ctx)
    diag: dict[str, dict[str, str]] = {}
    node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: diag.update({s.name: diagnostic_values(s) for s in arr.status}), 100)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    argv = [sys.executable, "-m", "rins_nav.cli", "run", "--params", params, "--mode", mode,
            "--wall-clock", "--quiet", "--duration", repr(float(duration_s)),
            "--domain-id", domain,
            "--set", f"imu.rate_hz={float(rate_hz)!r}",
            "--set", f"turntable.encoder_rate_hz={float(rate_hz)!r}"]
    t0 = time.monotonic()
    proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    ns = f"/{mode}"
    nav_key = f"{ns}/nav"
    cpu: dict[str, float] = {}
    last_cpu = 0.0
    try:
        while proc.poll() is None:
            ex.spin_once(timeout_sec=0.1)
            if time.monotonic() - last_cpu > 1.0:  # the processes end with the run
                last_cpu = time.monotonic()
                for k, v in _children_cpu(proc.pid).items():
                    cpu[k] = max(v, cpu.get(k, 0.0))
            if time.monotonic() - t0 > timeout_s:
                proc.send_signal(signal.SIGINT)
                break
        out, _ = proc.communicate(timeout=60)
        t_end = time.monotonic()
        end = time.monotonic() + 2.0
        while time.monotonic() < end and diag.get(nav_key, {}).get("state") != "done":
            ex.spin_once(timeout_sec=0.1)
    finally:
        node.destroy_node()
        ctx.try_shutdown()
        terminate([proc], (60.0, 10.0))  # interrupted here: the run must not outlive us
    nav = diag.get(nav_key, {})
    imu = diag.get(f"{ns}/imu", {})
    tt = diag.get(f"{ns}/turntable", {})
    pub_imu = int(imu.get("published_imu", -1))
    pub_enc = int(tt.get("published_encoder", -1))
    rec_imu = int(nav.get("received_imu", -1))
    rec_enc = int(nav.get("received_encoder", -1))
    return {
        "rate_hz": rate_hz, "duration_s": duration_s, "wall_s": t_end - t0,
        "exit": proc.returncode, "done": nav.get("state") == "done",
        "published_imu": pub_imu, "received_imu": rec_imu, "dropped_imu": pub_imu - rec_imu,
        "published_encoder": pub_enc, "received_encoder": rec_enc,
        "dropped_encoder": pub_enc - rec_enc,
        "publish_retries": int(imu.get("publish_retries", 0)) + int(tt.get("publish_retries",
                                                                             0)),
        "rejected": sum(int(v) for k, v in nav.items() if k.startswith("rejected_")),
        "latency_p50_ms": float(nav.get("latency_p50_ms", "nan")),
        "latency_p99_ms": float(nav.get("latency_p99_ms", "nan")),
        "latency_max_ms": float(nav.get("latency_max_ms", "nan")),
        "cpu_s": cpu, "output": out,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print one block per rate and a summary line."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rates", type=float, nargs="+", default=[1000.0], metavar="HZ",
                   help="IMU = encoder rates to run (default 1000)")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help="simulated (= wall) duration of each run (default 60)")
    p.add_argument("--mode", choices=("rins", "cins"), default="rins")
    p.add_argument("--params", default=str(REPO / "config" / "default.yaml"))
    args = p.parse_args(argv)
    ok = True
    best = None
    for rate in args.rates:
        r = run_rate(rate, args.duration, args.mode, args.params,
                     timeout_s=3.0 * args.duration + 120.0)
        zero = r["done"] and r["dropped_imu"] == 0 and r["dropped_encoder"] == 0
        ok &= bool(zero)
        if zero:
            best = rate
        print(f"rate {rate:g} Hz, {args.duration:g} s live ({args.mode}, wall {r['wall_s']:.1f}"
              f" s, finished: {r['done']})")
        print(f"  IMU      published {r['published_imu']:>8}  received {r['received_imu']:>8}  "
              f"dropped {r['dropped_imu']}")
        print(f"  encoder  published {r['published_encoder']:>8}  received "
              f"{r['received_encoder']:>8}  dropped {r['dropped_encoder']}")
        print(f"  nav latency (receipt -> integration) p50 {r['latency_p50_ms']:.3f} ms, "
              f"p99 {r['latency_p99_ms']:.3f} ms, max {r['latency_max_ms']:.3f} ms")
        print(f"  publish retries (back-pressure) {r['publish_retries']}, rejected "
              f"{r['rejected']}")
        for name, cpu in sorted(r["cpu_s"].items()):
            print(f"  cpu {cpu:7.2f} s  {name}")
        if not r["done"]:
            print("  pipeline output:\n" + "\n".join("    " + ln for ln in
                                                     str(r["output"]).splitlines()[-15:]))
        sys.stdout.flush()
    print(f"highest rate with zero drops: {best:g} Hz" if best is not None else
          "no rate ran with zero drops")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
