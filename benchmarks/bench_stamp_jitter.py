"""What stamp jitter costs a navigation on measured stamps (``nav.time_base: stamps``).

    python benchmarks/bench_stamp_jitter.py [--jitter 0.03] [--rate 100] [--duration 300]

A manoeuvring vehicle (``--trajectory``: ``marine``, the default: a ship at 10 m/s on a
straight course in the default sea, roll 5 deg / 10 s, pitch 2 deg / 7 s, yaw 1.5 deg / 12
s, heave 1 m / 8 s, smooth rates; or ``straight_and_turn``: legs of 20 s joined by 90 deg
turns at 9 deg/s, whose rate steps at the start and end of each turn fall between samples
and cost a trapezoid of instantaneous samples up to ``rate x interval / 2`` each), an ideal
IMU (error-free instantaneous samples: ``rate`` output), a CINS with the vertical channel
held (``nav.vertical_channel: fixed``, a ship's), the hardware navigation of
``rins_nav.core.stream`` fed message by message. Three drivers:

* **exact**: samples on the nominal grid, stamped exactly (the reference);
* **sample-time stamps**: samples taken at jittered instants (uniform, +-``jitter`` of the
  interval) and stamped with those instants (a hardware time stamp): the navigation
  integrates the real intervals, and only the longer ones cost (discretization);
* **host-side stamps**: samples taken on the nominal grid but stamped by the host with the
  same jitter: the navigation believes each sample is ``e_k`` away from its instant, so
  the attitude is off by ``rate x e_k`` when each specific force is rotated, and the
  velocity collects ``f x (omega e_k)``.

Printed: the horizontal and vertical position error and the attitude error against the
truth at the end, per driver, and the ratio of the jitter cases to the exact one.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from rins_nav.core.nav_errors import nav_errors
from rins_nav.core.stream import StreamConfig, StreamNavigator
from rins_sim.world.scenario import scenario_from_dict
from rins_sim.world.simulate import World


def scenario(rate_hz: float, duration_s: float, trajectory: str):
    """The vehicle and the hardware navigation parameters."""
    heading = 30.0
    v = 10.0
    return scenario_from_dict({
        "/**": {"ros__parameters": {
            "duration_s": duration_s, "epoch_s": 1000.0, "latitude_deg": 35.7,
            "longitude_deg": 51.4, "heading_deg": heading, "trajectory": trajectory,
            "speed_mps": v, "straight_s": 20.0 if trajectory != "marine" else 1e6,
            "turn_deg": 90.0 if trajectory != "marine" else 0.0, "turn_rate_dps": 9.0}},
        "/**/turntable": {"ros__parameters": {"scheme": "none"}},
        "/**/imu": {"ros__parameters": {"rate_hz": rate_hz, "output": "rate"}},
        "/**/nav": {"ros__parameters": {
            "mode": "cins", "time_base": "stamps", "config_source": "parameters",
            "imu_rate_hz": rate_hz, "imu_output": "rate", "table_axes": "none",
            "output_rate_hz": 1.0, "initial_state": "parameters",
            "vertical_channel": "fixed",
            "initial_latitude_deg": 35.7, "initial_longitude_deg": 51.4,
            "initial_height_m": 0.0, "initial_rpy_deg": [0.0, 0.0, heading],
            "initial_velocity_ned_mps": [v * math.cos(math.radians(heading)),
                                         v * math.sin(math.radians(heading)), 0.0]}}},
        where="benchmark")


def navigate(sc, world, t_true: np.ndarray, t_stamp: np.ndarray) -> tuple[float, float, float]:
    """Samples at ``t_true`` (since the start) stamped ``t_stamp``: errors at the end."""
    tr = world.truth(t_true)
    core = StreamNavigator(StreamConfig.from_scenario(sc))
    epoch_ns = 1000 * 1_000_000_000
    stamps = (epoch_ns + np.rint(t_stamp * 1e9)).astype(np.int64).tolist()
    w, f = tr.omega_is_s.tolist(), tr.f_s.tolist()
    for i in range(len(stamps)):
        core.push_imu(stamps[i], w[i], f[i])
        if i % 2000 == 0:
            core.poll()
    core.poll()
    nav = core.navigator
    assert nav is not None
    lat, lon, h = nav.position
    t_end = np.array([t_true[-1]])  # the truth at the last sample's true instant
    te = world.truth(t_end)
    e = nav_errors(t_end, te.C_nb, te.v_n, te.lat_rad, te.lon_rad, te.h_m, nav.C_nb[None],
                   np.asarray(nav.v_n)[None], np.array([lat]), np.array([lon]), np.array([h]))
    p = e.position_m[0]
    return float(np.hypot(p[0], p[1])), float(abs(p[2])), float(np.linalg.norm(e.attitude_rad))


def main() -> None:
    """Print the three drivers side by side."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jitter", type=float, default=0.03)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--duration", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--trajectory", choices=("straight_and_turn", "marine"),
                    default="marine")
    a = ap.parse_args()
    sc = scenario(a.rate, a.duration, a.trajectory)
    world = World.from_scenario(sc)
    n = int(round(a.duration * a.rate))
    dt = 1.0 / a.rate
    grid = np.arange(n + 1) * dt
    rng = np.random.default_rng(a.seed)
    e = rng.uniform(-a.jitter, a.jitter, n + 1) * dt
    e[0] = 0.0  # the first stamp is the initial state's
    t0 = time.perf_counter()
    rows = {"exact": navigate(sc, world, grid, grid),
            "sample-time stamps": navigate(sc, world, grid + e, grid + e),
            "host-side stamps": navigate(sc, world, grid, grid + e)}
    print(f"load average {os.getloadavg()[0]:.1f}; {a.duration:g} s at {a.rate:g} Hz, "
          f"jitter +-{100 * a.jitter:g} % of the interval ({1e3 * a.jitter * dt:.3g} ms), "
          f"ideal instantaneous samples, {a.trajectory} at 10 m/s "
          f"({time.perf_counter() - t0:.1f} s)")
    ref = rows["exact"]
    for name, (hz, vz, att) in rows.items():
        print(f"  {name:20s} horizontal {hz:9.4f} m  vertical {vz:9.4f} m  attitude "
              f"{att:.3e} rad" + (f"   (horizontal - exact: {hz - ref[0]:+.4f} m)"
                                  if name != "exact" else ""))


if __name__ == "__main__":
    main()
