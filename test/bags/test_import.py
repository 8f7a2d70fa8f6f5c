"""``rins bag import``: a logger's text or CSV file as a standard bag, all or nothing.

The logs are written here by plain Python (a logger's formats: a CSV with a header and
units, a whitespace table without one, increments); the bags are read back with rosbags'
AnyReader (not rins's reader) and navigated with ``rins replay --offline``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rins_nav import cli
from rins_sim.world.scenario import load_scenario
from rins_testing import foreign_bag as fb
from rins_testing.hil_peer import streams

DEG = math.pi / 180.0
G0 = 9.80665


def rins(capsys, *args):
    status = cli.main([*map(str, args)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    return status, err


def any_reader_samples(path):
    """Stamps and values of the bag's Imu topic, read by rosbags' AnyReader."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = [c for c in r.connections if c.msgtype == "sensor_msgs/msg/Imu"]
        out = []
        for c, t_log, raw in r.messages(connections=conns):
            m = r.deserialize(raw, c.msgtype)
            st = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            w, a = m.angular_velocity, m.linear_acceleration
            out.append((t_log, st, m.header.frame_id, w.x, w.y, w.z, a.x, a.y, a.z))
        return [c.topic for c in conns], out


def test_a_csv_with_units_and_axes_reads_back_in_any_reader(tmp_path, capsys):
    log = tmp_path / "imu.csv"
    log.write_text("# exported by a logger v2\n"
                   "time [s];temp_C;gyro_x [dps];gyro_y [dps];gyro_z [dps];"
                   "acc_x [g];acc_y [g];acc_z [g]\n"
                   "1700000000.123456789;25.1;1.0;-2.0;3.0;0.01;-0.02;1.0\n"
                   "1700000000.133456789;25.1;1.5;-2.5;3.5;0.02;-0.03;1.01\n"
                   "1700000000.143456790;25.2;2.0;-3.0;4.0;0.03;-0.04;0.99\n", encoding="utf-8")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "bag", "--units",
                   "deg/s,g", "--axes", "flu")
    assert st == 0, err
    assert "3 samples" in err[-1]
    topics, rows = any_reader_samples(tmp_path / "bag")
    assert topics == ["/imu/data"] and len(rows) == 3
    # stamps to the nanosecond from the decimal text; log time = stamp
    assert [r[1] for r in rows] == [1700000000123456789, 1700000000133456789,
                                    1700000000143456790]
    assert [r[0] for r in rows] == [r[1] for r in rows]
    assert rows[0][2] == "imu_link"
    # FLU -> FRD (x, -y, -z), deg/s -> rad/s, g -> m/s^2
    np.testing.assert_allclose(rows[0][3:6], [1.0 * DEG, 2.0 * DEG, -3.0 * DEG], rtol=1e-15)
    np.testing.assert_allclose(rows[2][6:9], [0.03 * G0, 0.04 * G0, -0.99 * G0], rtol=1e-15)


def test_a_table_without_header_needs_column_numbers(tmp_path, capsys):
    log = tmp_path / "imu.txt"
    log.write_text("0.000 9 0.1 0.2 0.3 1.0 2.0 -9.8\n0.005 9 0.1 0.2 0.3 1.0 2.0 -9.8\n",
                   encoding="utf-8")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "a")
    assert st == 2 and len(err) == 1 and "--columns" in err[0], err
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "a", "--columns",
                   "1,3,4,5,6,7,8")
    assert st == 0, err
    _, rows = any_reader_samples(tmp_path / "a")
    assert [r[1] for r in rows] == [0, 5_000_000] and rows[1][3:] == (0.1, 0.2, 0.3, 1.0,
                                                                      2.0, -9.8)


@pytest.mark.parametrize(("body", "line", "what"), [
    ("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,x,0,-9.8\n", 3, "ax 'x'"),
    ("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0\n", 3, "6 fields"),
    ("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n", 4,
     "repeats"),
    ("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n\n# gap\nnan,0,0,0,0,0,-9.8\n", 5, "time"),
    ("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,inf,0,0,0,0,-9.8\n", 3, "finite"),
])
def test_a_line_that_does_not_parse_is_one_error_and_nothing_is_written(tmp_path, capsys,
                                                                       body, line, what):
    log = tmp_path / "bad.csv"
    log.write_text(body, encoding="utf-8")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "out" / "bag")
    assert st == 2 and len(err) == 1, err
    assert f"{log}:{line}:" in err[0] and what in err[0], err
    assert not (tmp_path / "out" / "bag").exists()
    assert list((tmp_path / "out").iterdir()) == []  # no temporary left either


def test_header_names_that_are_not_found_are_named(tmp_path, capsys):
    log = tmp_path / "odd.csv"
    log.write_text("when,p,q,r,u,v,w\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n",
                   encoding="utf-8")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "b")
    assert st == 2 and len(err) == 1 and "when, p, q, r" in err[0] and "--columns" in err[0]
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "b", "--columns",
                   "when,p,q,r,u,v,w", "--units", "rad/s,furlong")
    assert st == 2 and len(err) == 1 and "--units" in err[0] and "m/s^2" in err[0], err
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "b", "--columns",
                   "when,p,q,r,u,v,w", "--axes", "x,y,-z")
    assert st == 2 and len(err) == 1 and "--axes" in err[0] and "mirror" in err[0], err


def test_the_import_round_trip_navigates_as_the_driver_bag(tmp_path, capsys):
    """A log of a driver's samples (rad/s, m/s^2, written with every digit), imported, gives
    the solution of the same samples written straight into a bag by rosbags."""
    hw = fb.hardware_params(tmp_path)
    s = streams(load_scenario(hw))
    log = tmp_path / "drive.csv"
    with log.open("w", encoding="utf-8") as f:
        f.write("stamp,wx,wy,wz,fx,fy,fz\n")
        for t, w, a in zip(s.imu_ns.tolist(), s.omega_is_s.tolist(), s.f_s.tolist(),
                           strict=True):
            sec, ns = divmod(t, 1_000_000_000)
            f.write(f"{sec}.{ns:09d},{w[0]!r},{w[1]!r},{w[2]!r},{a[0]!r},{a[1]!r},{a[2]!r}\n")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "imported")
    assert st == 0, err
    store = fb.typestore()
    fb.write_bag(tmp_path / "direct", [fb.Topic("/imu/data", "sensor_msgs/msg/Imu",
                                                fb.imu_messages(store, s.imu_ns, s.omega_is_s,
                                                                s.f_s, axes="frd"))])
    for name in ("imported", "direct"):
        st, err = rins(capsys, "replay", tmp_path / name, "--offline", "--params", hw,
                       "--out", tmp_path / f"o_{name}")
        assert st == 0, err
    assert (tmp_path / "o_imported" / "solution.csv").read_text() == \
        (tmp_path / "o_direct" / "solution.csv").read_text()


def test_increments_become_mean_rates(tmp_path, capsys):
    """Increments over jittered intervals of a constant rate and specific force: the bag
    holds the rates themselves, and navigated as increments the IMU stays where it is."""
    rng = np.random.default_rng(4)
    t = np.cumsum(np.concatenate([[0.0], 0.01 * (1.0 + rng.uniform(-0.05, 0.05, 999))]))
    t_ns = 1_000_000_000 + np.rint(t * 1e9).astype(np.int64)
    lat = math.radians(35.7)
    w_ie = 7.292115e-5
    w = np.array([w_ie * math.cos(lat), 0.0, -w_ie * math.sin(lat)])  # level, facing north
    from rins_sim.world import earth

    f = np.array([0.0, 0.0, -float(earth.normal_gravity_mps2(lat, 0.0))])
    h = np.diff(t_ns) * 1e-9
    h = np.concatenate([h[:1], h])
    log = tmp_path / "inc.csv"
    with log.open("w", encoding="utf-8") as fh:
        fh.write("t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n")
        for i in range(t_ns.shape[0]):
            sec, ns = divmod(int(t_ns[i]), 1_000_000_000)
            d_th, d_v = (w * h[i]).tolist(), (f * h[i]).tolist()
            fh.write(f"{sec}.{ns:09d}," + ",".join(repr(x) for x in (*d_th, *d_v)) + "\n")
    st, err = rins(capsys, "bag", "import", log, "--out", tmp_path / "b", "--kind",
                   "increment")
    assert st == 0 and "nav.imu_output increment" in err[-1], err
    _, rows = any_reader_samples(tmp_path / "b")
    got = np.array([r[3:9] for r in rows])
    np.testing.assert_allclose(got[:, :3], np.tile(w, (1000, 1)), rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(got[:, 3:], np.tile(f, (1000, 1)), rtol=1e-12)
    hw = tmp_path / "hw.yaml"
    hw.write_text("""\
/**:
  ros__parameters:
    sensor_frame_id: imu_link
/**/nav:
  ros__parameters:
    mode: cins
    time_base: stamps
    config_source: parameters
    imu_rate_hz: 100.0
    imu_output: increment
    table_axes: none
    earth_model: wgs84
    initial_state: parameters
    initial_latitude_deg: 35.7
    initial_longitude_deg: 51.4
""", encoding="utf-8")
    st, err = rins(capsys, "replay", tmp_path / "b", "--offline", "--params", hw, "--out",
                   tmp_path / "o")
    assert st == 0 and not [e for e in err if "warning" in e], err
    fin = json.loads((tmp_path / "o" / "summary.json").read_text())["final"]
    assert abs(fin["vn_mps"]) < 1e-6 and abs(fin["ve_mps"]) < 1e-6
    assert abs(fin["h_m"]) < 1e-4 and abs(fin["yaw_deg"]) < 1e-6
