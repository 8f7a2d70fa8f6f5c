"""``rins replay --offline``: the bag re-navigated equals the run it came from, bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from rins_nav import cli
from rins_nav.bag import reader
from rins_nav.bag.renav import renavigate_bag
from rins_nav.bag.writer import BagWriter
from rins_nav.core.offline import run_offline
from rins_nav.live.simbag import write_scenario_bag, write_stack
from rins_sim.errors import BagError
from rins_sim.world.scenario import load_scenario, scenario_to_yaml
from rins_testing import REPO_ROOT

DEFAULT = REPO_ROOT / "config" / "default.yaml"
SHORT = ["shared.duration_s=20.0"]


@pytest.fixture(scope="module")
def rins_bag(tmp_path_factory):
    """A 20 s bag of the default scenario (RINS, noisy MEMS IMU), written from simulate()."""
    scenario = load_scenario(DEFAULT, SHORT)
    path = tmp_path_factory.mktemp("bags") / "default20"
    write_scenario_bag(path, scenario)
    return path, scenario


def _files(d):
    return json.loads((d / "summary.json").read_text()), (d / "errors.csv").read_text()


def test_offline_replay_equals_rins_sim(rins_bag, tmp_path, capsys):
    path, scenario = rins_bag
    assert cli.main(["replay", str(path), "--offline", "--out", str(tmp_path / "re")]) == 0
    assert cli.main(["sim", "--params", str(DEFAULT), "--set", SHORT[0], "--out",
                     str(tmp_path / "sim"), "--no-progress"]) == 0
    capsys.readouterr()
    s_re, csv_re = _files(tmp_path / "re")
    s_sim, csv_sim = _files(tmp_path / "sim")
    assert csv_re == csv_sim  # every output row, to the last digit
    for key in ("final", "open_loop", "closed_form", "max_abs", "nav_final", "samples",
                "parameters", "mode"):
        assert s_re[key] == s_sim[key], key
    assert s_re["source"] == {"bag": str(path), "namespace": "/", "params": None}


@pytest.mark.parametrize("overrides", [
    ["nav.output_rate_hz=50.0", "nav.earth_model=wgs84_no_rotation"],
    ["nav.coning_correction=false", "nav.sculling_correction=false"],
])
def test_renavigate_with_other_navigation_parameters(rins_bag, tmp_path, overrides):
    path, scenario = rins_bag
    got = renavigate_bag(path, tmp_path / "o", overrides=overrides, quiet=True)[""]
    ref = run_offline(scenario.with_overrides(overrides))
    assert got.k.tolist() == ref.k.tolist()
    for attr in ("attitude_rad", "velocity_mps", "position_m"):
        assert np.array_equal(getattr(got.errors, attr), getattr(ref.errors, attr)), attr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["overrides"] == overrides
    assert summary["output_rate_hz"] == scenario.with_overrides(overrides).nav.output_rate_hz


@pytest.mark.parametrize("world", [
    ["imu.output=rate"],
    ["turntable.scheme=none", "nav.mode=cins"],
    ["turntable.scheme=two_axis", "turntable.inner_rate_dps=9.0", "shared.trajectory="
     "straight_and_turn", "shared.straight_s=3.0", "turntable.encoder_rate_hz=50.0",
     "shared.epoch_s=1700000000.25"],
])
def test_other_worlds_replay_exactly(tmp_path, world):
    scenario = load_scenario(DEFAULT, ["shared.duration_s=8.0", *world])
    write_scenario_bag(tmp_path / "w", scenario)
    got = renavigate_bag(tmp_path / "w", tmp_path / "o", quiet=True)[""]
    ref = run_offline(scenario)
    for attr in ("velocity_mps", "position_m"):
        assert np.array_equal(getattr(got.errors, attr), getattr(ref.errors, attr)), attr
    # The replay measures attitude against the recorded truth quaternion, rins sim against
    # the world's DCM: equal to the rounding of that conversion.
    np.testing.assert_allclose(got.errors.attitude_rad, ref.errors.attitude_rad, rtol=1e-12,
                               atol=1e-15)


def test_renavigate_as_cins_refused_for_a_turning_imu(rins_bag, tmp_path):
    from rins_sim.errors import ConfigError

    path, _ = rins_bag
    with pytest.raises(ConfigError, match="nav.mode: 'cins' navigates with C_bs = I"):
        renavigate_bag(path, tmp_path / "c", overrides=["nav.mode=cins"], quiet=True)


def test_only_navigation_parameters_change(rins_bag, tmp_path, capsys):
    path, _ = rins_bag
    code = cli.main(["replay", str(path), "--offline", "--out", str(tmp_path / "x"),
                     "--set", "imu.rate_hz=100.0"])
    assert code == 2
    err = capsys.readouterr().err
    assert "only navigation parameters (nav.*) can change" in err and "Traceback" not in err


def test_two_stacks_and_a_cut_recording(tmp_path):
    """A bag with /cins and /rins stacks (as rins run records), the CINS stack cut short."""
    rins = load_scenario(DEFAULT, ["shared.duration_s=6.0"])
    cins = rins.with_overrides(["turntable.scheme=none", "nav.mode=cins"])
    text = scenario_to_yaml(rins, "two stacks") + (
        "/cins/turntable:\n  ros__parameters:\n    scheme: none\n"
        "/cins/nav:\n  ros__parameters:\n    mode: cins\n")
    assert load_scenario_text(tmp_path, text, "cins") == cins
    path = tmp_path / "two"
    with BagWriter(path, scenario_yaml=text) as w:
        write_stack(w, rins, "/rins")
        write_stack(w, cins, "/cins")
    cut = tmp_path / "cut"
    with reader.open_bag(path) as bag, BagWriter(cut, scenario_yaml=text) as w:
        for topic, info in bag.topics.items():
            w.add_topic(topic, info.msgtype)
            times, datas = bag.raw(topic)
            keep = len(datas) if topic.startswith("/rins") else len(datas) // 2
            w.write_many(topic, times[:keep].tolist(), datas[:keep])
    got = renavigate_bag(cut, tmp_path / "out", quiet=True)
    assert sorted(got) == ["/cins", "/rins"]
    assert (tmp_path / "out" / "cins" / "errors.csv").is_file()
    ref_rins = run_offline(rins)
    assert np.array_equal(got["/rins"].final.position_m, ref_rins.final.position_m)
    n_cut = got["/cins"].n_imu
    assert 0 < n_cut < cins.n_imu_samples
    ref_cins = run_offline(cins.with_overrides([f"shared.duration_s={n_cut / 200.0}"]))
    assert np.array_equal(got["/cins"].final.attitude_rad, ref_cins.final.attitude_rad)


def load_scenario_text(tmp_path, text, namespace):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return load_scenario(p, namespace=namespace)


def test_a_hole_in_a_stream_is_refused(rins_bag, tmp_path):
    path, _ = rins_bag
    holed = tmp_path / "holed"
    with reader.open_bag(path) as bag, BagWriter(holed, scenario_yaml=bag.scenario_yaml) as w:
        for topic, info in bag.topics.items():
            w.add_topic(topic, info.msgtype)
            times, datas = bag.raw(topic)
            idx = [i for i in range(len(datas)) if not (topic == "/imu/data" and i == 700)]
            w.write_many(topic, times[idx].tolist(), [datas[i] for i in idx])
    with pytest.raises(BagError, match=r"/imu/data: sample 701 expected as message 700, "
                                       r"found 702 \(gap or reordering\)"):
        renavigate_bag(holed, tmp_path / "o", quiet=True)


def test_truth_at_the_output_rows_only_replays_the_same(rins_bag, tmp_path):
    """A bag whose truth came at every 20th IMU stamp and the last (a live run's
    imu.truth_every at 10 Hz rows) replays to the full bag's rows, to the last digit; a
    replay whose rows need other stamps is refused naming the first such row."""
    path, scenario = rins_bag
    n = scenario.n_imu_samples
    sparse = tmp_path / "sparse"
    with reader.open_bag(path) as bag, BagWriter(sparse, scenario_yaml=bag.scenario_yaml) as w:
        for topic, info in bag.topics.items():
            w.add_topic(topic, info.msgtype)
            times, datas = bag.raw(topic)
            idx = range(len(datas))
            if topic == "/truth":
                idx = [k for k in idx if k % 20 == 0 or k == n]
            w.write_many(topic, times[list(idx)].tolist(), [datas[i] for i in idx])
    renavigate_bag(path, tmp_path / "full", quiet=True)
    renavigate_bag(sparse, tmp_path / "rows", quiet=True)
    assert _files(tmp_path / "rows")[1] == _files(tmp_path / "full")[1]
    with pytest.raises(BagError, match=r"/truth: no recorded truth at output row 4 \(.*"
                                       r"nav.output_rate_hz = 50 Hz"):
        renavigate_bag(sparse, tmp_path / "o", overrides=["nav.output_rate_hz=50.0"],
                       quiet=True)


def test_a_stamp_off_the_grid_is_refused(rins_bag, tmp_path):
    from sensor_msgs.msg import Imu

    path, _ = rins_bag
    odd = tmp_path / "odd"
    with reader.open_bag(path) as bag, BagWriter(odd, scenario_yaml=bag.scenario_yaml) as w:
        for topic, info in bag.topics.items():
            w.add_topic(topic, info.msgtype)
            times, datas = bag.raw(topic)
            if topic == "/imu/data":
                m = deserialize_message(datas[3], Imu)
                m.header.stamp.nanosec += 1
                datas[3] = serialize_message(m)
            w.write_many(topic, times.tolist(), datas)
    with pytest.raises(BagError, match="/imu/data: message 3 is stamped 20000001 ns, not on "
                                       "the grid"):
        renavigate_bag(odd, tmp_path / "o", quiet=True)
