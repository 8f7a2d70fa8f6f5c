"""``rins bag export``: every topic as a CSV / Parquet table whose values read back exactly."""

from __future__ import annotations

import csv
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from rins_nav import cli
from rins_nav.bag import export
from rins_nav.bag.writer import BagWriter, stamp_ns
from rins_nav.nodes.std_outputs import StdMessages
from rins_sim.ros import convert as rc
from rins_sim.world.frames import euler_to_dcm

N = 30


def _joint_state(k):
    n = 1 + k % 2  # the length changes between messages
    return JointState(header=Header(stamp=rc.to_time(10**9 + k)),
                      name=["table_outer_joint", "table_inner_joint"][:n],
                      position=[0.1 * k + i for i in range(n)],
                      velocity=[math.pi / (k + 1)] * n)


def _messages(peer):
    """topic -> (type, [messages])."""
    out = {t: (typ, [peer.message(t, k) for k in range(N)]) for t, typ in (
        ("/imu/data", "sensor_msgs/msg/Imu"), ("/encoder", "rins_msgs/msg/EncoderReading"),
        ("/truth", "rins_msgs/msg/NavState"))}
    odo = []
    fix = []
    std = StdMessages(0.6, 0.9, 12.0, "odom", "base_link")
    for k in range(N):
        C = euler_to_dcm(0.01 * k, -0.02 * k, 1.0 + 0.1 * k)
        o, f = std.messages(10**9 + k * 10**7, C, [1.0, 1 / 3, 0.0], 0.6 + k * 1e-9, 0.9,
                            12.5 + k * 1e-3)
        odo.append(o)
        fix.append(f)
    out["/rins/nav/odometry"] = ("nav_msgs/msg/Odometry", odo)
    out["/rins/nav/fix"] = ("sensor_msgs/msg/NavSatFix", fix)
    out["/rins/joint_states"] = ("sensor_msgs/msg/JointState", [_joint_state(k)
                                                                for k in range(N)])
    diag = []
    for k in range(3):
        st = DiagnosticStatus(level=bytes([k % 3]), name="/rins/nav", message=f"m{k}",
                              values=[KeyValue(key=f"k{i}", value=str(i)) for i in range(k)])
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = rc.to_time(10**9 + k)
        diag.append(arr)
    out["/diagnostics"] = ("diagnostic_msgs/msg/DiagnosticArray", diag)
    return out


@pytest.fixture
def bag(tmp_path, peer):
    path = tmp_path / "bag"
    msgs = _messages(peer)
    with BagWriter(path) as w:
        for topic, (typ, ms) in msgs.items():
            w.add_topic(topic, typ)
            for m in ms:
                data = serialize_message(m)
                w.write(topic, stamp_ns(data), data)
    return path, msgs


def _expected(msg, prefix=""):
    """Flat field values of an rclpy message (independent of the exporter's flattener)."""
    out = {}
    for name, _typ in msg.get_fields_and_field_types().items():
        v = getattr(msg, name)
        path = prefix + name
        if hasattr(v, "get_fields_and_field_types"):
            out.update(_expected(v, path + "."))
        elif isinstance(v, (list, tuple)) or hasattr(v, "tolist"):
            items = v.tolist() if hasattr(v, "tolist") else list(v)
            for i, item in enumerate(items):
                if hasattr(item, "get_fields_and_field_types"):
                    out.update(_expected(item, f"{path}[{i}]."))
                else:
                    out[f"{path}[{i}]"] = item
        elif isinstance(v, bytes):
            out[path] = v[0]
        else:
            out[path] = v
    return out


def _strip_unit(name):
    return name.split(" [")[0]


def test_csv_tables_read_back_exactly(bag, tmp_path, capsys):
    path, msgs = bag
    out = tmp_path / "csv"
    assert cli.main(["bag", "export", str(path), "--out", str(out)]) == 0
    assert "7 topics written" in capsys.readouterr().err
    for topic, (_typ, ms) in msgs.items():
        f = export.topic_file(out, topic, "csv")
        with f.open(encoding="utf-8", newline="") as fh:
            rows = list(csv.reader(fh))
        header, body = rows[0], rows[1:]
        assert len(body) == len(ms)
        names = [_strip_unit(h) for h in header]
        assert names[0] == "log_time_ns"
        for m, row in zip(ms, body, strict=True):
            want = _expected(m)
            got = dict(zip(names, row, strict=True))
            assert int(got.pop("log_time_ns")) == stamp_ns(serialize_message(m))
            for p, v in want.items():
                if isinstance(v, float):
                    assert float(got[p]) == v, (topic, p)  # bit for bit
                elif isinstance(v, bool):
                    assert got[p] == ("true" if v else "false")
                else:
                    assert got[p] == str(v), (topic, p)
            # columns a shorter message lacks are empty
            assert all(got[p] == "" for p in set(got) - set(want)), topic
    imu_header = (out / "imu" / "data.csv").read_text().splitlines()[0].split(",")
    assert "angular_velocity.x [rad/s]" in imu_header
    assert "linear_acceleration.z [m/s^2]" in imu_header
    fix_header = (out / "rins" / "nav" / "fix.csv").read_text().splitlines()[0].split(",")
    assert "latitude [deg]" in fix_header and "altitude [m]" in fix_header
    odo_header = (out / "rins" / "nav" / "odometry.csv").read_text().splitlines()[0]
    assert "pose.pose.position.x [m]" in odo_header
    assert "twist.twist.angular.z [rad/s]" in odo_header
    js = (out / "rins" / "joint_states.csv").read_text().splitlines()[0].split(",")
    assert "position[1] [rad]" in js and "velocity[0] [rad/s]" in js


def test_parquet_tables_are_typed_and_exact(bag, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")  # in the lock: never skipped here
    path, msgs = bag
    out = tmp_path / "pq"
    written = export.export(path, out, "parquet")
    assert set(written) == set(msgs)
    for topic, (typ, ms) in msgs.items():
        table = pq.read_table(written[topic])
        assert table.schema.metadata[b"rins.topic"].decode() == topic
        assert table.schema.metadata[b"rins.type"].decode() == typ
        cols = {_strip_unit(n): table.column(n).to_pylist() for n in table.column_names}
        for i, m in enumerate(ms):
            for p, v in _expected(m).items():
                assert cols[p][i] == v, (topic, p)
    t = pq.read_table(written["/imu/data"])
    field = t.schema.field("angular_velocity.x [rad/s]")
    assert field.metadata == {b"unit": b"rad/s"} and str(field.type) == "double"
    assert str(t.schema.field("header.stamp.sec [s]").type) == "int64"
    assert str(t.schema.field("header.frame_id").type) == "string"


def test_topics_subset_and_errors(bag, tmp_path, capsys):
    path, _ = bag
    written = export.export(path, tmp_path / "one", "csv", ["/rins/nav/fix"])
    assert list(written) == ["/rins/nav/fix"]
    assert cli.main(["bag", "export", str(path), "--out", str(tmp_path / "x"), "--topics",
                     "/nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rins bag: error:") and "/nope" in err[0]
    assert cli.main(["bag", "export", str(tmp_path / "missing"), "--out",
                     str(tmp_path / "y")]) == 2
    assert "error:" in capsys.readouterr().err
    assert cli.main(["bag", "export", str(path), "--out", str(tmp_path / "z"), "--format",
                     "xlsx"]) == 2
    assert "invalid choice: 'xlsx'" in capsys.readouterr().err
