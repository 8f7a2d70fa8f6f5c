"""``rins sim`` and :func:`run_offline`: files, keys, reproducibility, refused input."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from rins_nav import cli
from rins_nav.core import offline
from rins_nav.core.offline import CSV_HEADER, run_offline
from rins_nav.verbs.progress import Progress
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "config" / "paper"
KEYS = ("attitude_error_rad", "velocity_error_mps", "position_error_m")


def sim(*args: str) -> int:
    return cli.main(["sim", *args, "--no-progress"])


def read_csv(path: Path) -> tuple[str, np.ndarray]:
    lines = path.read_text().splitlines()
    return lines[0], np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


def test_rins_sim_writes_summary_and_csv(tmp_path, capsys):
    out = tmp_path / "run"
    params = PAPER / "accel_bias_rins.yaml"
    assert sim("--params", str(params), "--duration", "20.0", "--set",
               "imu.gyro_bias_dph=[1.0, 2.0, 3.0]", "--out", str(out)) == 0
    assert "wrote" in capsys.readouterr().out
    header, rows = read_csv(out / "errors.csv")
    assert header == CSV_HEADER
    assert header == ("t_s,att_err_n_rad,att_err_e_rad,att_err_d_rad,vel_err_n_mps,"
                      "vel_err_e_mps,vel_err_d_mps,pos_err_n_m,pos_err_e_m,pos_err_d_m")
    assert rows.shape == (201, 10)  # 10 Hz from t = 0 to 20 s
    np.testing.assert_allclose(rows[:, 0], np.arange(201) * 0.1, atol=1e-12)
    np.testing.assert_array_equal(rows[0, 1:], 0.0)
    s = json.loads((out / "summary.json").read_text())
    assert s["mode"] == "rins" and s["duration_s"] == 20.0
    assert s["scenario"] == str(params)
    assert s["overrides"][-1] == "shared.duration_s=20.0"
    for view in ("final", "open_loop", "closed_form"):
        for key in KEYS:
            assert len(s[view][key]) == 3, (view, key)
    assert s["samples"] == {"imu": 4000, "encoder": 4001, "output_rows": 201}
    assert set(s["closed_form"]["cases"]) == {"gyro_bias_attitude", "accel_bias_velocity",
                                              "accel_bias_position"}
    # The CSV's last row is the summary's final row, to the last digit.
    np.testing.assert_array_equal(rows[-1, 1:4], s["final"]["attitude_error_rad"])
    np.testing.assert_array_equal(rows[-1, 7:10], s["final"]["position_error_m"])
    # Over 20 s the paper view and the full mechanization agree to about a percent.
    np.testing.assert_allclose(s["final"]["position_error_m"][0],
                               s["closed_form"]["position_error_m"][0], rtol=1e-2)
    np.testing.assert_allclose(s["open_loop"]["position_error_m"],
                               s["closed_form"]["position_error_m"], rtol=1e-9)


def test_csv_round_trips_the_result_exactly(tmp_path):
    sc = load_scenario(PAPER / "gyro_misalignment_rins.yaml",
                       ["shared.duration_s=5.0", "imu.gyro_arw_dpsh=0.3",
                        "shared.earth_rotation=true"])
    res = run_offline(sc)
    _, p_csv = res.write(tmp_path)
    _, rows = read_csv(p_csv)
    e = res.errors
    np.testing.assert_array_equal(rows[:, 1:4], e.attitude_rad + 0.0)
    np.testing.assert_array_equal(rows[:, 4:7], e.velocity_mps + 0.0)
    np.testing.assert_array_equal(rows[:, 7:10], e.position_m + 0.0)


def test_run_offline_does_not_depend_on_the_chunk_size():
    sc = load_scenario(None, ["shared.duration_s=8.0", "shared.trajectory=straight_and_turn",
                              "shared.straight_s=2.0", "shared.turn_rate_dps=20.0",
                              "turntable.scheme=two_axis", "turntable.rate_dps=90.0",
                              "turntable.inner_rate_dps=40.0", "imu.gyro_arw_dpsh=0.3",
                              "imu.accel_bias_mps2=[0.01, 0.02, 0.03]",
                              "turntable.encoder_rate_hz=100.0"])
    a = run_offline(sc)
    b = run_offline(sc, chunk=333)
    for view in ("errors", "open_loop"):
        for f in ("t_s", "attitude_rad", "velocity_mps", "position_m"):
            np.testing.assert_array_equal(getattr(getattr(a, view), f),
                                          getattr(getattr(b, view), f))
    assert a.closed_form is None and a.summary()["closed_form"] is None
    assert a.n_encoder == 801


def test_output_rows_follow_the_output_rate():
    sc = load_scenario(None, ["shared.duration_s=1.01", "nav.output_rate_hz=3.0"])
    k = offline.output_indices(sc)
    np.testing.assert_array_equal(k, [0, 67, 133, 200])
    res = run_offline(sc)
    np.testing.assert_array_equal(res.k, k)
    assert res.final.t_s[0] == pytest.approx(1.01)  # the last sample, not on the grid


@pytest.mark.parametrize("args, message", [
    (["--set", "imu.gyro_bias_dph=[1, 2, 3]"], "imu.gyro_bias_dph"),
    (["--set", "turntable.rate_dsp=3.0"], "did you mean"),
    (["--set", "nav.mode=gimbal"], "nav.mode"),
    (["--duration", "-5"], "--duration"),
    (["--set", "turntable.scheme=continuous", "--set", "nav.mode=cins"], "nav.mode"),
])
def test_invalid_input_is_refused_with_a_clear_message(tmp_path, capsys, args, message):
    params = PAPER / "gyro_bias_cins.yaml"
    assert sim("--params", str(params), *args, "--out", str(tmp_path / "o")) == 2
    err = capsys.readouterr().err
    assert err.startswith("rins sim: error: ") and message in err
    assert "Traceback" not in err
    assert not (tmp_path / "o" / "summary.json").exists()


def test_missing_file_and_bad_output_directory(tmp_path, capsys):
    assert sim("--params", str(tmp_path / "nope.yaml"), "--out", str(tmp_path)) == 2
    assert "cannot read scenario file" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert sim("--params", str(PAPER / "gyro_bias_cins.yaml"), "--duration", "0.1", "--out",
               str(blocker)) == 2
    assert "not a directory" in capsys.readouterr().err
    assert sim("--out", str(tmp_path)) == 2  # --params is required (argparse)


def test_cins_with_a_turning_table_is_a_config_error():
    sc = load_scenario(None, ["nav.mode=cins", "turntable.scheme=continuous"])
    with pytest.raises(ConfigError, match="turntable.scheme"):
        run_offline(sc)


def test_progress_bar_appears_only_for_long_runs():
    buf = io.StringIO()
    bar = Progress("rins sim", stream=buf)
    bar.update(1, 10)
    assert buf.getvalue() == ""  # a fast run stays quiet
    bar = Progress("rins sim", stream=buf, show_after_s=0.0, unit="runs")
    bar.update(5, 10)
    bar.update(10, 10, "last")
    bar.close()
    text = buf.getvalue()
    assert "50.0%" in text and "100.0%" in text and "runs/s" in text and "last" in text
    assert text.count("\n") == 2  # not a terminal: one line per update
    quiet = io.StringIO()
    off = Progress("x", stream=quiet, enabled=False, show_after_s=0.0)
    off.update(10, 10)
    off.close()
    assert quiet.getvalue() == ""


def test_open_loop_view_only_where_asked_and_nothing_else_changes(tmp_path):
    """``rins sim`` leaves the open-loop view out beyond a paper case; every other bit stays."""
    params = REPO / "config" / "marine.yaml"
    args = ["--params", str(params), "--duration", "30.0", "--set",
            "imu.gyro_arw_dpsh=0.3", "--set", "imu.accel_bias_mps2=[0.01, 0.02, 0.03]"]
    assert sim(*args, "--out", str(tmp_path / "a")) == 0
    assert sim(*args, "--open-loop", "--out", str(tmp_path / "b")) == 0
    sa, sb = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    assert sa["open_loop"] is None and sb["open_loop"] is not None
    assert (tmp_path / "a" / "errors.csv").read_text() == (
        tmp_path / "b" / "errors.csv").read_text()
    for key in set(sa) - {"open_loop", "timing_s"}:
        assert sa[key] == sb[key], key
    # a paper case keeps it by default, as run_offline computes it
    paper = PAPER / "gyro_bias_rins.yaml"
    assert offline.wants_open_loop(load_scenario(paper))
    assert sim("--params", str(paper), "--duration", "5.0", "--out", str(tmp_path / "c")) == 0
    sc = json.loads((tmp_path / "c" / "summary.json").read_text())
    ref = run_offline(load_scenario(paper, ["shared.duration_s=5.0"])).summary()
    assert sc["open_loop"] == ref["open_loop"] and sc["final"] == ref["final"]


def test_shared_truth_memo_and_prefetch_leave_every_bit():
    """Runs of one truth sharing their error-free samples, with or without the second thread."""
    from rins_sim.world.simulate import truth_key

    base = load_scenario(None, ["shared.duration_s=3.0", "imu.gyro_arw_dpsh=0.3",
                                "imu.gyro_bias_sigma_dph=[5.0, 5.0, 5.0]"])
    runs = [base.with_overrides([f"imu.run={i}"]) for i in range(3)]
    assert len({truth_key(sc) for sc in runs}) == 1
    memo: dict = {}
    for sc in runs:
        ref = run_offline(sc, open_loop=True, threads=1, chunk=250)
        got = run_offline(sc, open_loop=True, threads=2, chunk=250, truth_memo=memo)
        for view in ("errors", "open_loop"):
            for f in ("attitude_rad", "velocity_mps", "position_m"):
                assert np.array_equal(getattr(getattr(ref, view), f),
                                      getattr(getattr(got, view), f)), (view, f)
    assert len(memo) == 3  # 600 samples in chunks of 250, computed once


@pytest.mark.parametrize("over", [
    ("turntable.scheme=two_axis",),
    ("turntable.scheme=indexing", "turntable.rate_dps=90.0", "turntable.dwell_s=0.0123"),
    ("nav.filter=ekf", "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=1.0"),
    ("imu.output=rate",),
])
def test_shared_table_memo_leaves_every_bit(over):
    """Runs of one table sharing its part of the increments (TableMemo): every bit as
    without it; the memo is read back by the later runs of mean samples (a stepped rate
    and a filter's batches included), and never used for instantaneous ones."""
    from rins_nav.core.mechanization import TableMemo

    base = load_scenario(None, ["shared.duration_s=3.0", "imu.gyro_arw_dpsh=0.3",
                                "imu.gyro_bias_sigma_dph=[5.0, 5.0, 5.0]", *over])
    memo = TableMemo()
    for i in range(3):
        sc = base.with_overrides([f"imu.run={i}"])
        ref = run_offline(sc, open_loop=False, threads=1, chunk=250)
        got = run_offline(sc, open_loop=False, threads=1, chunk=250, table_memo=memo)
        for f in ("attitude_rad", "velocity_mps", "position_m"):
            assert np.array_equal(getattr(ref.errors, f), getattr(got.errors, f)), f
        if ref.filter_cov is not None:
            assert np.array_equal(ref.filter_cov, got.filter_cov)
    if "imu.output=rate" in over:
        assert memo.hits == 0 and memo.kept_samples == 0
    else:
        assert memo.hits > 0 and memo.kept_samples == base.n_imu_samples
