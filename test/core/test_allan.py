"""Allan deviation: the estimator on white noise, and the IMU model against its own check.

Self-check (``rins allan --params``): a stationary 8 h record at 20 Hz of the population
preset with a stronger gyro rate random walk (5 deg/h/sqrt(h)); the fit must give back
what was configured, within these tolerances (the seed is fixed: deterministic):

* white noise (ARW, VRW), every axis: 2 %;
* Gauss-Markov sigma, every axis: 25 %;
* rate random walk, mean of the three axes: 35 % (a single record of a random walk pins
  its Allan deviation poorly beyond tau ~ T / 10).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rins_nav import cli
from rins_nav.core import allan

REPO = Path(__file__).resolve().parents[2]


def test_white_noise_has_slope_minus_half_and_its_density():
    rng = np.random.default_rng(3)
    dt, N = 0.01, 2e-3
    x = rng.standard_normal(200_000) * N / math.sqrt(dt)
    c = allan.overlapping_adev(x, dt)
    assert np.allclose(c.adev[:10] * np.sqrt(c.tau_s[:10]), N, rtol=0.03)
    t = allan.fit_noise_terms(c)
    assert t.white == pytest.approx(N, rel=0.01)
    assert t.rrw < 0.05 * N / math.sqrt(c.tau_s[-1])


def test_gauss_markov_allan_limits():
    s, T = 2.0, 100.0
    tau = np.array([1e-3, 1e4]) * T
    av = allan.gauss_markov_avar(tau, s, T)
    assert av[0] == pytest.approx(2 * s**2 / T * tau[0] / 3.0, rel=1e-3)  # K^2 tau / 3
    assert av[1] == pytest.approx(2 * s**2 * T / tau[1], rel=2e-3)  # N^2 / tau
    assert allan.gauss_markov_floor(s, T) == pytest.approx(0.62 * s, rel=0.01)


def test_imu_model_passes_its_own_allan_check(tmp_path, capsys):
    out = tmp_path / "allan"
    assert cli.main(["allan", "--params", str(REPO / "config/campaign/mems.yaml"),
                     "--params", str(REPO / "config/presets/adis16465_1_population.yaml"),
                     "--set", "imu.rate_hz=20.0", "--set", "imu.gyro_rrw_dphpsh=5.0",
                     "--duration", "28800",
                     "--out", str(out), "--no-progress"]) == 0
    rep = json.loads((out / "allan.json").read_text())["axes"]
    for kind in ("gyro", "accel"):
        for a in rep[kind]:
            assert a["white"]["value"] == pytest.approx(a["white"]["configured"], rel=0.02)
            assert a["gm_sigma"]["value"] == pytest.approx(a["gm_sigma"]["configured"],
                                                           rel=0.25)
        rrw = np.mean([a["rrw"]["value"] for a in rep[kind]])
        assert rrw == pytest.approx(rep[kind][0]["rrw"]["configured"], rel=0.35)
    assert (out / "allan.png").stat().st_size > 20_000
    assert "gyro_arw_dpsh: 0.15" in (out / "allan_imu.yaml").read_text()
    assert "GM sigma" in capsys.readouterr().out


def test_allan_of_a_bag(tmp_path, capsys):
    out = tmp_path / "bag"
    assert cli.main(["allan", str(REPO / "bags/default"), "--out", str(out),
                     "--no-progress"]) == 0
    rep = json.loads((out / "allan.json").read_text())
    assert rep["samples"] >= 10_000 and "/cins" in rep["source"]
    for a in rep["axes"]["gyro"]:  # the default scenario's ARW, 0.15 deg/sqrt(h)
        assert a["white"]["value"] == pytest.approx(0.15, rel=0.05)


def test_allan_refuses_both_or_neither(capsys):
    assert cli.main(["allan"]) == 2
    assert "either a BAG or --params" in capsys.readouterr().err


def test_allan_of_a_driver_recording_rins_did_not_write(tmp_path, capsys):
    """A bag written by a plain rosbags script: a driver's topic name, REP 103 axes, host-side
    stamps jittering by +-3 % around its 100 Hz clock, white noise of a known density: the
    fitted white noise is that density; two IMU topics need --imu-topic."""
    from rins_testing import foreign_bag as fb

    rng = np.random.default_rng(11)
    n, rate = 40_000, 100.0
    arw = 0.5 * math.pi / 180.0 / 60.0  # 0.5 deg/sqrt(h) in rad/sqrt(s)
    w = rng.standard_normal((n, 3)) * arw * math.sqrt(rate)
    f = np.array([0.0, 0.0, -9.80665]) + rng.standard_normal((n, 3)) * 1e-3
    stamps = (1_700_000_000 * 10**9 + np.arange(n) * 10**7
              + rng.integers(-300_000, 300_000, n)).tolist()
    store = fb.typestore()
    msgs = fb.imu_messages(store, stamps, w, f, axes="flu", frame_id="xsens_imu")
    fb.write_bag(tmp_path / "drv", [fb.Topic("/xsens/imu/data_raw", "sensor_msgs/msg/Imu",
                                             msgs)])
    out = tmp_path / "a"
    assert cli.main(["allan", str(tmp_path / "drv"), "--out", str(out), "--no-progress"]) == 0
    rep = json.loads((out / "allan.json").read_text())
    assert rep["source"].endswith("/xsens/imu/data_raw") and rep["samples"] == n
    for a in rep["axes"]["gyro"]:
        assert a["white"]["value"] == pytest.approx(0.5, rel=0.1)
    capsys.readouterr()
    fb.write_bag(tmp_path / "two", [fb.Topic("/a/imu", "sensor_msgs/msg/Imu", msgs),
                                    fb.Topic("/b/imu", "sensor_msgs/msg/Imu", msgs)])
    assert cli.main(["allan", str(tmp_path / "two"), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--imu-topic" in err[0] and "/a/imu" in err[0]
    assert cli.main(["allan", str(tmp_path / "two"), "--imu-topic", "/b/imu", "--out",
                     str(out), "--no-progress"]) == 0


def test_a_short_record_reports_what_it_cannot_resolve_and_fits_nothing_it_cannot(
        tmp_path, capsys):
    """5 s of a MEMS unit whose Gauss-Markov bias has T = 100 s (issue 25): the fit must not
    invent a Gauss-Markov term (it found 75 deg/h and 5 ms), nor write 0 and 0: the terms the
    record cannot show are reported unresolved and left out of allan_imu.yaml."""
    out = tmp_path / "short"
    assert cli.main(["allan", "--params", str(REPO / "config/default.yaml"), "--set",
                     "imu.gyro_bias_instability_dph=2.0", "--set",
                     "imu.gyro_bias_corr_time_s=100.0", "--duration", "5", "--out", str(out),
                     "--no-progress"]) == 0
    rep = json.loads((out / "allan.json").read_text())["axes"]
    for a in rep["gyro"]:
        assert a["gm_sigma"]["value"] == 0.0 and "gm" in a["unresolved"], a
        assert a["gm_resolvable_s"][1] < 100.0
        assert a["white"]["value"] == pytest.approx(0.15, rel=0.15)
    text = (out / "allan_imu.yaml").read_text()
    assert "gyro_bias_instability_dph: not written, unresolved" in text
    assert "\n    gyro_bias_instability_dph:" not in text
    assert "\n    gyro_arw_dpsh: " in text
    assert "unresolved gm:" in capsys.readouterr().out


def test_a_record_too_short_to_fit_is_one_line(tmp_path, capsys):
    assert cli.main(["allan", "--params", str(REPO / "config/default.yaml"), "--duration",
                     "0.04", "--out", str(tmp_path / "a"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "needs at least 100" in err, err
    assert "--duration 0.04" in err


def test_a_model_that_misses_the_curve_is_a_poor_fit():
    """A curve the model cannot follow (a sinusoidal disturbance: a bump and a dip over
    decades, as a vehicle's log at rest shows) is marked a poor fit."""
    dt = 0.01
    n = 200_000
    rng = np.random.default_rng(3)
    t = np.arange(n) * dt
    x = 1e-4 * rng.standard_normal(n) + 3e-3 * np.sin(2 * np.pi * t / 7.0)
    fit = allan.fit_noise_terms(allan.overlapping_adev(x, dt))
    assert fit.poor_fit and fit.fit_ratio > allan.POOR_FIT_RATIO
    white = allan.fit_noise_terms(allan.overlapping_adev(1e-4 * rng.standard_normal(n), dt))
    assert not white.poor_fit and white.fit_ratio < 1.3
