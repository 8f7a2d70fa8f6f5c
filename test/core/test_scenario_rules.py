"""Rules between parameters, and where each value of a refusal came from."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rins_nav.core.offline import run_offline
from rins_sim.errors import ConfigError
from rins_sim.ros.params import scenario_from_sections
from rins_sim.world import scenario as sc
from rins_sim.world.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
DEFAULT = REPO / "config" / "default.yaml"


def _write(tmp_path: Path, text: str | bytes, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


# --- the encoder against the table motion ------------------------------------------------

def _max_attitude_error_deg(*overrides: str) -> float:
    s = load_scenario(None, ["shared.duration_s=60.0", "shared.earth_rotation=false",
                             "turntable.rate_dps=36.0", *overrides])
    r = run_offline(s, open_loop=False)
    return float(np.degrees(np.abs(r.errors.attitude_rad).max()))


@pytest.mark.parametrize("scheme, limit_hz", [
    (("turntable.scheme=reversing", "turntable.reverse_every_revs=0.37"), 18.0),  # 2 deg
    (("turntable.scheme=indexing", "turntable.dwell_s=1.23"), 9.0),  # 4 deg
])
def test_interpolation_rule_bounds_the_error_at_rate_steps(scheme, limit_hz):
    """At the slowest encoder the rule admits, the interpolation across a reversal or an
    indexing start/stop (off the readings) errs by at most 1 deg; just below it is refused,
    naming both parameters and the rule."""
    at_limit = _max_attitude_error_deg(*scheme, f"turntable.encoder_rate_hz={limit_hz!r}",
                                       "nav.max_encoder_gap_s=1.0")
    assert 0.3 < at_limit <= sc.INTERP_ERROR_MAX_DEG + 1e-6
    slower = limit_hz * 0.99
    with pytest.raises(ConfigError) as info:
        load_scenario(None, [*scheme, f"turntable.encoder_rate_hz={slower!r}",
                             "nav.max_encoder_gap_s=1.0"])
    msg = str(info.value)
    assert msg.startswith(f"turntable.encoder_rate_hz = {slower!r} Hz (--set ")
    assert "turntable.rate_dps = 36.0 deg/s (default)" in msg
    assert f"so encoder_rate_hz >= {limit_hz:g} Hz" in msg and "\n" not in msg


def test_a_dwell_shorter_than_a_reading_interval_counts_as_a_reversal():
    """Stop and reversed restart inside one interval: the reversal bound (2 deg) applies."""
    over = ["turntable.scheme=indexing", "turntable.dwell_s=0.05", "nav.max_encoder_gap_s=1.0"]
    assert _max_attitude_error_deg(*over, "turntable.encoder_rate_hz=18.0") <= 1.0 + 1e-6
    assert _max_attitude_error_deg(*over[:1], "turntable.dwell_s=0.2", *over[2:],
                                   "turntable.encoder_rate_hz=9.0") <= 1.0 + 1e-6
    with pytest.raises(ConfigError, match=r"turntable\.dwell_s = 0\.05 s \(--set .*\) shorter "
                                          r"than a reading interval.*encoder_rate_hz >= 18 Hz"):
        load_scenario(None, [*over, "turntable.encoder_rate_hz=9.0"])


def test_constant_rates_interpolate_exactly_up_to_the_unwrapping_limit():
    """Continuous and two-axis rotation at constant rates: exact at 90 deg per reading (the
    unwrapping rule), refused beyond; the 0.1 Hz encoder of the issue is refused."""
    exact = _max_attitude_error_deg("turntable.encoder_rate_hz=0.4",
                                    "nav.max_encoder_gap_s=2.5")
    assert exact < 1e-9
    assert _max_attitude_error_deg(
        "turntable.scheme=two_axis", "turntable.inner_rate_dps=27.0",
        "turntable.encoder_rate_hz=0.4", "nav.max_encoder_gap_s=2.5") < 1e-9
    for rate in ("0.39", "0.1"):
        with pytest.raises(ConfigError, match=r"unwrapping of the angles is ambiguous near a "
                                              r"half turn; rule: rate_dps / encoder_rate_hz "
                                              r"<= 90 deg, so encoder_rate_hz >= 0\.4 Hz"):
            load_scenario(DEFAULT, [f"turntable.encoder_rate_hz={rate}",
                                    "nav.max_encoder_gap_s=10.0"])
    with pytest.raises(ConfigError, match=r"turntable\.inner_rate_dps = 270\.0 deg/s"):
        load_scenario(None, ["turntable.scheme=two_axis", "turntable.inner_rate_dps=270.0",
                             "turntable.encoder_rate_hz=2.0", "nav.max_encoder_gap_s=0.5"])


def test_max_encoder_gap_against_the_encoder_interval_and_the_table():
    with pytest.raises(ConfigError, match=r"nav\.max_encoder_gap_s = 0\.1 s \(default\) is "
                                          r"shorter than one encoder interval.*reject every "
                                          r"reading as a gap"):
        load_scenario(None, ["turntable.encoder_rate_hz=5.0"])
    load_scenario(None, ["turntable.encoder_rate_hz=5.0", "nav.max_encoder_gap_s=0.2"])
    load_scenario(None, ["turntable.encoder_rate_hz=10.0", "nav.max_encoder_gap_s=0.1"])
    with pytest.raises(ConfigError, match=r"across an accepted gap of 5 s the table turns "
                                          r"180 deg.*max_encoder_gap_s <= 2\.5 s"):
        load_scenario(None, ["nav.max_encoder_gap_s=5.0"])
    # a table that does not move has no rule on the encoder
    load_scenario(None, ["turntable.scheme=none", "turntable.encoder_rate_hz=0.1",
                         "nav.max_encoder_gap_s=10.0"])


# --- other rules -----------------------------------------------------------------------------

def test_output_rate_at_most_the_imu_rate():
    load_scenario(None, ["imu.rate_hz=100.0", "nav.output_rate_hz=100.0"])
    with pytest.raises(ConfigError) as info:
        load_scenario(DEFAULT, ["nav.output_rate_hz=500.0"])
    assert str(info.value).startswith(
        "nav.output_rate_hz = 500.0 Hz (--set nav.output_rate_hz=500.0) is faster than "
        f"imu.rate_hz = 200.0 Hz ({DEFAULT}:")
    # an output rate that does not divide the IMU rate is allowed (nearest samples)
    assert load_scenario(None, ["nav.output_rate_hz=3.0"]).nav.output_rate_hz == 3.0


@pytest.mark.parametrize(("sets", "ok"), [
    (["imu.truth_every=20"], True),  # rows every 20 samples (200 Hz / 10 Hz)
    (["imu.truth_every=4"], True),
    (["imu.truth_every=5", "nav.output_rate_hz=50.0"], False),  # rows every 4
    (["imu.truth_every=2", "nav.output_rate_hz=3.0"], False),  # rows not a whole step
    (["imu.truth_every=1", "nav.output_rate_hz=3.0"], True),
])
def test_truth_every_must_cover_the_output_rows(sets, ok):
    """The truth of a live IMU node at every N-th stamp must include every output row."""
    from rins_sim.world.scenario import row_step

    if ok:
        sc = load_scenario(DEFAULT, sets)
        assert row_step(sc) % sc.imu.truth_every == 0 or sc.imu.truth_every == 1
        return
    with pytest.raises(ConfigError) as info:
        load_scenario(DEFAULT, sets)
    msg = str(info.value)
    assert msg.startswith(f"imu.truth_every = {sets[0].split('=')[1]} (--set {sets[0]}) does "
                          f"not fit nav.output_rate_hz = ")
    assert "rule: imu.rate_hz / output_rate_hz is a whole multiple of truth_every" in msg


def test_row_step_is_exact():
    from rins_sim.world.scenario import row_step

    assert row_step(load_scenario(DEFAULT)) == 20
    assert row_step(load_scenario(DEFAULT, ["nav.output_rate_hz=3.0"])) == 0
    assert row_step(load_scenario(DEFAULT, ["imu.rate_hz=100.0",
                                            "nav.output_rate_hz=0.1"])) == 1000


def test_stamp_range_is_a_rule_of_the_table():
    with pytest.raises(ConfigError, match=r"shared\.epoch_s = 2147483000\.0 s \(--set .*\) \+ "
                                          r"shared\.duration_s = 648\.0 s \(--duration 648\)"):
        load_scenario(None, ["shared.epoch_s=2147483000.0",
                             ("shared.duration_s=648.0", "--duration 648")])
    load_scenario(None, ["shared.epoch_s=2147483000.0", "shared.duration_s=647.0"])


def test_a_node_checks_only_the_rules_it_has_every_section_for():
    """A turntable node does not know the navigator's gap limit, an IMU node not its output
    rate: their defaults must not refuse a run whose navigator has other values."""
    tt = scenario_from_sections({"turntable": {"encoder_rate_hz": 5.0},
                                 "shared": {"duration_s": 1.0}}, "/rins/turntable")
    assert tt.turntable.encoder_rate_hz == 5.0
    imu = scenario_from_sections({"imu": {"rate_hz": 5.0}}, "/rins/imu")
    assert imu.imu.rate_hz == 5.0
    with pytest.raises(ConfigError, match=r"\(/rins/nav\)"):  # the navigator has them all
        scenario_from_sections({"imu": {"rate_hz": 5.0}, "nav": {"output_rate_hz": 10.0}},
                               "/rins/nav")


# --- origins ---------------------------------------------------------------------------------

def test_every_value_names_where_it_came_from(tmp_path):
    p = _write(tmp_path, "/**:\n  ros__parameters:\n    duration_s: 10.0\n"
                         "/**/imu:\n  ros__parameters:\n    seed: 3\n    rate_hz: -5.0\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(p)
    assert str(info.value) == (f"{p}:7: imu.rate_hz: -5.0 is out of range; allowed "
                               "[1.0, 10000.0] Hz")
    with pytest.raises(ConfigError) as info:
        load_scenario(DEFAULT, ["imu.rate_hz=-5.0"])
    assert str(info.value).startswith("--set imu.rate_hz=-5.0: imu.rate_hz: -5.0 is out of")
    with pytest.raises(ConfigError, match=r"^--duration 0: shared\.duration_s: 0\.0 is out"):
        load_scenario(DEFAULT, [("shared.duration_s=0.0", "--duration 0")])
    # a value replaced later is still checked, at its own line
    with pytest.raises(ConfigError, match=rf"^{p}:7: imu\.rate_hz"):
        load_scenario(p, ["imu.rate_hz=100.0"])
    # merged files: each value keeps its file and line
    q = _write(tmp_path, "/**/turntable:\n  ros__parameters:\n    rate_dps: 720.0\n", "q.yaml")
    s = load_scenario([DEFAULT, q], ["nav.mode=rins"])
    assert s.origin("turntable.rate_dps") == f"{q}:3"
    assert s.origin("nav.mode") == "--set nav.mode=rins"
    assert s.origin("nav.max_wait_s") == "default"
    assert s.with_overrides(["imu.seed=4"]).origin("turntable.rate_dps") == f"{q}:3"


def test_file_errors_are_one_line_with_the_position(tmp_path):
    p = _write(tmp_path, b"/**:\n  ros__parameters:\n    duration_s: 1.0\n    \xff\xfe: 1\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(p)
    assert str(info.value) == (f"{p}:4: not UTF-8 text (byte 48, 0xff): a scenario file is "
                               "UTF-8 YAML")
    p = _write(tmp_path, "/**:\n  ros__parameters:\n    duration_s: [1.0\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(p)
    assert str(info.value).startswith(f"{p}:4:1: not valid YAML: ") and "\n" not in str(
        info.value)
    p = _write(tmp_path, "[" * 5000 + "]" * 5000)
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scenario(p)
    with pytest.raises(ConfigError, match=r"^--set imu\.rate_hz=\[: not valid YAML"):
        load_scenario(None, ["imu.rate_hz=["])
    p = _write(tmp_path, "/**:\n  ros__parameters:\n    duration_s: abc\n    duration_s: 2.0\n")
    with pytest.raises(ConfigError) as info:  # PyYAML alone keeps 2.0 and hides 'abc'
        load_scenario(p)
    assert str(info.value) == (f"{p}:4:5: not valid YAML: key 'duration_s' repeated (first "
                               "at line 3); each key once per mapping")
    bom = _write(tmp_path, b"\xef\xbb\xbf/**:\n  ros__parameters:\n    duration_s: 2.0\n")
    assert load_scenario(bom).world.duration_s == 2.0


def test_an_ideal_imu_is_warned_about():
    assert sc.scenario_warnings(load_scenario(None)) and sc.ideal_imu(load_scenario(None))
    assert not sc.scenario_warnings(load_scenario(DEFAULT))
    one = load_scenario(None, ["imu.accel_vrw_mpsph=0.01"])
    assert not sc.ideal_imu(one)
    # a rate random walk or a population's spread alone is an error too (issue 25)
    for item in ("imu.gyro_rrw_dphpsh=0.1", "imu.gyro_bias_sigma_dph=[1.0, 0.0, 0.0]",
                 "imu.accel_misalignment_sigma_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 10.0]"):
        assert not sc.ideal_imu(load_scenario(None, [item])), item


def test_check_value_names_the_option():
    with pytest.raises(ConfigError, match=r"^--latitude 95: shared\.latitude_deg: 95\.0 is out"):
        sc.check_value("shared.latitude_deg", 95.0, "--latitude 95")
    assert sc.check_value("shared.latitude_deg", 45.0, "--latitude 45") == 45.0
    assert math.isclose(sc.STAMP_LIMIT_S, 2147483648.0)
