"""Coarse alignment on a still and on a swaying base, both methods side by side.

Heading errors against the filter's sigma and the closed form.

    python benchmarks/bench_alignment.py [--align 300] [--fine 300] [--states 15 21]

Cases: the FOG (navigation-grade) and MEMS (ADIS16465-1) presets, the IMU fixed to the
body (CINS), carouseling about the vertical (z, 36 deg/s) and turning about a horizontal
axis (x, 36 deg/s); a stationary base and the marine sea state of the parameters' defaults
at zero speed (roll 5 deg / 10 s, pitch 2 deg / 7 s, yaw 1.5 deg / 12 s, heave 1 m / 8 s: a
ship at the pier). Each run: ``nav.align_s`` of coarse alignment, then ``nav.fine_align_s``
of zero-velocity updates (sigma 0.01 m/s still, 0.6 m/s swaying: the heave's velocity).
Printed per case: the heading error at the end of the coarse alignment and the filter's
sigma there, the closed form of the constant sensor errors
(:func:`rins_nav.core.kalman.alignment_theory`, first order), the tilt error and sigma, and
the heading error and sigma after the fine alignment. Noise and the seeded unit are the
presets'; one run per case (the figures are one draw of the noise).
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

from rins_nav.core.kalman import alignment_theory
from rins_nav.core.offline import run_offline
from rins_sim.world.earth import WGS84_OMEGA_IE_RPS, normal_gravity_mps2
from rins_sim.world.imu_model import ImuErrorModel
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import World
from rins_sim.world.turntable import turntable_from_config

REPO = Path(__file__).resolve().parents[1]
PRESETS = {"FOG": "fog_navigation_grade.yaml", "MEMS": "adis16465_1.yaml"}
TABLES = {"fixed": ("nav.mode=cins", "turntable.scheme=none"),
          "carousel z": ("nav.mode=rins", "turntable.scheme=continuous", "turntable.axis=z",
                         "turntable.rate_dps=36.0"),
          "about x": ("nav.mode=rins", "turntable.scheme=continuous", "turntable.axis=x",
                      "turntable.rate_dps=36.0")}
BASES = {"still": ("shared.trajectory=stationary", "nav.zupt_sigma_mps=0.01"),
         "swaying": ("shared.trajectory=marine", "shared.speed_mps=0.0",
                     "shared.straight_s=100000.0", "nav.zupt_sigma_mps=0.6")}


def theory_deg(sc, align_s: float) -> float:
    """First-order heading error of the nominal unit's constant sensor errors [deg].

    The table-rate part of the scale factors and misalignments is included.
    """
    im = sc.imu
    model = ImuErrorModel.from_params(gyro_bias_dph=im.gyro_bias_dph,
                                      gyro_scale_factor_ppm=im.gyro_scale_factor_ppm,
                                      gyro_misalignment_ppm=im.gyro_misalignment_ppm)
    rins = sc.nav.mode == "rins"
    table = turntable_from_config(sc.turntable)
    w_bs = table.omega_bs_s(np.array([1.0]))[0] if rins else np.zeros(3)
    t = np.arange(1, int(round(align_s * sc.imu.rate_hz)) + 1) / sc.imu.rate_hz
    cbs = table.C_bs(t) if rins else np.broadcast_to(np.eye(3), (t.shape[0], 3, 3))
    world = World.from_scenario(sc)
    lat = math.radians(sc.world.latitude_deg)
    return math.degrees(alignment_theory(
        world.truth(np.array([align_s])).C_nb[0], cbs, model.gyro_error(w_bs), lat,
        WGS84_OMEGA_IE_RPS, accel_bias_s_mps2=np.asarray(im.accel_bias_mps2),
        g_mps2=float(normal_gravity_mps2(lat, 0.0)),
        window_s=align_s if sc.nav.align_method == "inertial" else 0.0))


def run_case(preset: str, table: str, base: str, method: str, states: int, align_s: float,
             fine_s: float) -> dict[str, float]:
    """One run: the errors and sigmas at the end of the coarse and of the fine alignment."""
    items = [f"shared.duration_s={align_s + fine_s + 1.0!r}", "shared.heading_deg=30.0",
             "nav.filter=ekf", f"nav.filter_states={states}", f"nav.align_s={align_s!r}",
             f"nav.align_method={method}", "nav.output_rate_hz=1.0", *TABLES[table],
             *BASES[base]]
    if fine_s > 0.0:
        items += ["nav.zupt=align", f"nav.fine_align_s={fine_s!r}"]
    sc = load_scenario([REPO / "config" / "default.yaml",
                        REPO / "config" / "presets" / PRESETS[preset]], items)
    t0 = time.perf_counter()
    r = run_offline(sc, open_loop=False)
    assert r.t_s is not None and r.errors is not None and r.filter_cov is not None
    i = int(np.argmin(np.abs(r.t_s - align_s)))
    j = int(np.argmin(np.abs(r.t_s - (align_s + fine_s))))
    e = np.degrees(r.errors.attitude_rad)
    sig = np.degrees(np.sqrt(np.diagonal(r.filter_cov, axis1=-2, axis2=-1)))
    return {"coarse": e[i, 2], "coarse_sig": sig[i, 2], "theory": theory_deg(sc, align_s),
            "tilt": float(np.max(np.abs(e[i, :2]))), "tilt_sig": float(np.max(sig[i, :2])),
            "fine": e[j, 2], "fine_sig": sig[j, 2], "s": time.perf_counter() - t0}


def main() -> None:
    """Print the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--align", type=float, default=300.0)
    p.add_argument("--fine", type=float, default=300.0)
    p.add_argument("--states", type=int, nargs="+", default=[15, 21])
    p.add_argument("--bases", nargs="+", default=list(BASES))
    p.add_argument("--methods", nargs="+", default=["inertial", "analytic"])
    a = p.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f}; align {a.align:g} s, fine {a.fine:g} s; "
          "heading and tilt [deg], (filter sigma), k = |error| / sigma")
    print(f"{'base':8s} {'method':8s} {'st':>2s} {'IMU':4s} {'table':10s} "
          f"{'coarse':>8s} {'(sigma)':>9s} {'k':>5s} {'theory':>8s} {'tilt':>7s} "
          f"{'(sigma)':>8s} {'fine':>8s} {'(sigma)':>9s} {'k':>5s}")
    for base in a.bases:
        for method in a.methods:
            for states in a.states:
                for preset in PRESETS:
                    for table in TABLES:
                        d = run_case(preset, table, base, method, states, a.align, a.fine)
                        print(f"{base:8s} {method:8s} {states:2d} {preset:4s} {table:10s} "
                              f"{d['coarse']:8.3f} ({d['coarse_sig']:7.3f}) "
                              f"{abs(d['coarse']) / d['coarse_sig']:5.2f} {d['theory']:8.3f} "
                              f"{d['tilt']:7.4f} ({d['tilt_sig']:6.4f}) {d['fine']:8.3f} "
                              f"({d['fine_sig']:7.3f}) {abs(d['fine']) / d['fine_sig']:5.2f}",
                              flush=True)


if __name__ == "__main__":
    main()
