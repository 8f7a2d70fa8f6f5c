"""Bags without DDS: definitions in MCAP, write/read round trips, columnar decoding, bad bags."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml
from rclpy.serialization import deserialize_message, serialize_message

from rins_nav import cli
from rins_nav.bag import reader, typestore
from rins_nav.bag.writer import SCENARIO_FILE, SCENARIO_KEY, BagWriter, stamp_ns
from rins_nav.live.record import message_class
from rins_sim.errors import BagError
from rins_sim.wire import cdr
from rins_sim.world.scenario import default_scenario, scenario_to_yaml
from rins_testing import REPO_ROOT

TOPIC_TYPES = {
    "/imu/data": "sensor_msgs/msg/Imu",
    "/encoder": "rins_msgs/msg/EncoderReading",
    "/truth": "rins_msgs/msg/NavState",
}


def write_bag(path, peer, n=50, topics=TOPIC_TYPES, scenario=True, compress=False):
    """A bag of ``n`` peer messages per topic; returns the messages written."""
    text = scenario_to_yaml(default_scenario(), "test") if scenario else None
    written = {t: [] for t in topics}
    with BagWriter(path, scenario_yaml=text, compress=compress) as w:
        for t, msgtype in topics.items():
            w.add_topic(t, msgtype)
        for k in range(n):
            for t in topics:
                msg = peer.message(t, k)
                data = serialize_message(msg)
                w.write(t, stamp_ns(data), data)
                written[t].append(msg)
    return written


# --- message definitions -------------------------------------------------------------------

ALL_TYPES = ["sensor_msgs/msg/Imu", "rins_msgs/msg/EncoderReading", "rins_msgs/msg/NavState",
             "rins_msgs/msg/NavError", "rosgraph_msgs/msg/Clock",
             "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry",
             "sensor_msgs/msg/NavSatFix", "sensor_msgs/msg/JointState"]


def test_mcap_schemas_carry_complete_definitions(tmp_path):
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    path = tmp_path / "defs"
    with BagWriter(path) as w:
        for i, t in enumerate(ALL_TYPES):
            w.add_topic(f"/t{i}", t)
            w.write(f"/t{i}", i, serialize_message(message_class(t)()))
    with open(path / "defs.mcap", "rb") as f:
        mcap = make_reader(f)
        assert mcap.get_header().profile == "ros2"
        summary = mcap.get_summary()
        assert len(summary.channels) == len(ALL_TYPES)
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr"
            assert schema.encoding == "ros2msg"
            text = schema.data.decode()
            assert text == typestore.message_definition(schema.name)
            # Decodable without the project: an empty store learns every type from the text,
            # and the type hash matches the one rosidl generated for the installed package.
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(text, schema.name))
            assert store.hash_rihs01(schema.name) == _installed_hash(schema.name)
            assert "offered_qos_profiles" in channel.metadata


def _installed_hash(msgtype):
    pkg, _, name = msgtype.partition("/msg/")
    share = typestore.share_dir(pkg)
    data = json.loads((share / "msg" / f"{name}.json").read_text())
    return data["type_hashes"][0]["hash_string"]


def test_definition_is_the_msg_files_with_nested_types():
    text = typestore.message_definition("rins_msgs/msg/EncoderReading")
    own = (typestore.rins_msg_dir() / "EncoderReading.msg").read_text()
    assert text.startswith(own)  # comments and all, as rosbag2 stores it
    blocks = text.split("\n" + "=" * 80 + "\n")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names == ["MSG: rins_msgs/EncoderAxis", "MSG: geometry_msgs/Vector3",
                     "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert typestore.rins_msg_dir() == typestore.share_dir("rins_msgs") / "msg"


def test_msg_files_fall_back_to_the_source_tree(monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    assert typestore.rins_msg_dir() == REPO_ROOT / "src" / "rins_msgs" / "msg"


# --- round trips -----------------------------------------------------------------------------

@pytest.mark.parametrize("compress", [False, True])
def test_round_trip_field_by_field(tmp_path, peer, compress):
    written = write_bag(tmp_path / "rt", peer, n=40, compress=compress)
    with reader.open_bag(tmp_path / "rt") as bag:
        assert {t: i.count for t, i in bag.topics.items()} == {t: 40 for t in TOPIC_TYPES}
        assert {t: i.msgtype for t, i in bag.topics.items()} == TOPIC_TYPES
        for topic, msgs in written.items():
            times, datas = bag.raw(topic)
            cls = type(msgs[0])
            back = [deserialize_message(d, cls) for d in datas]
            assert back == msgs
            assert times.tolist() == [1_000_000_000_000 + k * 5_000_000 for k in range(40)]


def test_metadata_is_rosbag2_with_scenario(tmp_path, peer):
    write_bag(tmp_path / "md", peer, n=3)
    meta = yaml.safe_load((tmp_path / "md" / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["version"] == 8 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["md.mcap"]
    assert info["message_count"] == 9
    for entry in info["topics_with_message_count"]:
        md = entry["topic_metadata"]
        assert md["serialization_format"] == "cdr"
        assert md["type_description_hash"] == _installed_hash(md["type"])
        qos = yaml.safe_load(md["offered_qos_profiles"])
        assert qos[0]["reliability"] == 1 and qos[0]["history"] == 2  # reliable, keep all
    stored = info["custom_data"][SCENARIO_KEY]
    assert stored == (tmp_path / "md" / SCENARIO_FILE).read_text()
    with reader.open_bag(tmp_path / "md") as bag:
        assert bag.scenario() == default_scenario()
        assert bag.scenario(["nav.mode=cins"]).nav.mode == "cins"


def test_columns_equal_the_deserializer(tmp_path, peer):
    write_bag(tmp_path / "col", peer, n=30)
    with reader.open_bag(tmp_path / "col") as bag:
        imu = reader.read_imu(bag)
        enc = reader.read_encoder(bag)
        truth = reader.read_truth(bag)
        _, datas = bag.raw("/imu/data")
        for k, d in enumerate(datas):
            m = bag.deserialize("/imu/data", d)
            assert imu.omega_is_s[k].tolist() == [m.angular_velocity.x, m.angular_velocity.y,
                                                  m.angular_velocity.z]
            assert imu.f_s[k].tolist() == [m.linear_acceleration.x, m.linear_acceleration.y,
                                           m.linear_acceleration.z]
        exp = [peer.message("/encoder", k).axes[0].angle for k in range(30)]
        assert enc.angles_rad[:, 0].tolist() == exp
        assert enc.axis_names == ("x",) and enc.axis_units.tolist() == [[1.0, 0.0, 0.0]]
        assert truth.imu_samples.tolist() == list(range(30))
        assert truth.h_m.tolist() == [peer.message("/truth", k).height for k in range(30)]
        assert imu.frame_id == "imu_s"
        assert (imu.t_ns == truth.t_ns).all()


def test_columns_with_changing_layouts():
    """Messages whose strings or sequences change length decode group by group."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Vector3

    from rins_msgs.msg import EncoderAxis, EncoderReading

    store = typestore.typestore()
    msgs = []
    for k in range(12):
        m = EncoderReading()
        m.header.stamp = Time(sec=k, nanosec=7)
        m.header.frame_id = "b" * (k % 3)
        m.axes = [EncoderAxis(name="n" * (k % 4), axis=Vector3(x=1.0), angle=k + 0.5,
                              rate=-k * 1.0)]
        msgs.append(serialize_message(m))
    cols = reader.decode_messages(store, "rins_msgs/msg/EncoderReading", msgs,
                                  ["header.stamp.sec", "axes[0].angle", "axes[0].rate"])
    assert cols["header.stamp.sec"].tolist() == list(range(12))
    assert cols["axes[0].angle"].tolist() == [k + 0.5 for k in range(12)]
    assert cols["axes[0].rate"].tolist() == [-k * 1.0 for k in range(12)]


def test_encode_columns_is_the_serializer(peer):
    store = typestore.typestore()
    template = serialize_message(peer.message("/imu/data", 0))
    layout = cdr.layout_of(store, "sensor_msgs/msg/Imu", template)
    rng = np.random.default_rng(3)
    w = rng.normal(size=(20, 3))
    blob = cdr.encode(layout, template, {"angular_velocity.x": w[:, 0],
                                         "angular_velocity.y": w[:, 1],
                                         "angular_velocity.z": w[:, 2],
                                         "header.stamp.sec": np.arange(20)})
    for k, row in enumerate(blob):
        m = store.deserialize_cdr(row.tobytes(), "sensor_msgs/msg/Imu")
        assert [m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] == \
            w[k].tolist()
        assert m.header.stamp.sec == k and m.header.frame_id == "imu_s"
    back = cdr.decode(layout, blob, ["angular_velocity.y"])
    assert back["angular_velocity.y"].tolist() == w[:, 1].tolist()


def test_never_overwrites(tmp_path, peer):
    write_bag(tmp_path / "once", peer, n=1)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "once")


# --- bad bags --------------------------------------------------------------------------------

def _bad(tmp_path, peer, kind):
    """Make a damaged bag of one kind; return its path."""
    path = tmp_path / "bad"
    if kind == "no_dir":
        return tmp_path / "nothing_here"
    if kind == "unknown_type":
        with BagWriter(path) as w:
            w.add_topic("/imu/data", "sensor_msgs/msg/Imu")
            w._writer.add_connection("/mystery", "foo_msgs/msg/Bar", msgdef="",
                                     rihs01="RIHS01_" + "0" * 64)
            data = serialize_message(peer.message("/imu/data", 0))
            w.write("/imu/data", 0, data)
        return path
    if kind == "wrong_type":
        from rins_msgs.msg import NavError

        with BagWriter(path) as w:
            for topic in ("/imu/data", "/encoder"):
                w.add_topic(topic, TOPIC_TYPES[topic])
                w.write(topic, 0, serialize_message(peer.message(topic, 0)))
            w.add_topic("/truth", "rins_msgs/msg/NavError")
            w.write("/truth", 0, serialize_message(NavError()))
        return path
    write_bag(path, peer, n=200, topics={"/imu/data": "sensor_msgs/msg/Imu",
                                         "/encoder": "rins_msgs/msg/EncoderReading"})
    mcap = path / "bad.mcap"
    if kind == "no_metadata":
        (path / "metadata.yaml").unlink()
    elif kind == "no_mcap":
        mcap.unlink()
    elif kind == "truncated":
        data = mcap.read_bytes()
        mcap.write_bytes(data[: len(data) // 2])
    elif kind == "empty_mcap":
        mcap.write_bytes(b"")
    elif kind == "garbage_metadata":
        (path / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")
    elif kind == "missing_topic":
        pass
    return path


BAD = {
    "no_dir": "no such bag directory",
    "no_metadata": r"metadata.yaml: missing; not a rosbag2 bag \(it holds bad.mcap",
    "no_mcap": "bad.mcap: missing; metadata.yaml names it as a storage file",
    "truncated": "bad.mcap: truncated or damaged MCAP",
    "empty_mcap": "bad.mcap: truncated or damaged MCAP",
    "garbage_metadata": r"metadata.yaml: not valid YAML \(line 2\)",
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_bag_is_a_clear_error(tmp_path, peer, capsys, kind):
    path = _bad(tmp_path, peer, kind)
    with pytest.raises(BagError, match=BAD[kind]):
        reader.open_bag(path)
    assert cli.main(["bag", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rins bag: error: ") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_unknown_type_is_listed_and_refused(tmp_path, peer, capsys):
    path = _bad(tmp_path, peer, "unknown_type")
    assert cli.main(["bag", "info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "/mystery" in out and "foo_msgs/msg/Bar" in out and "unknown type" in out
    with reader.open_bag(path) as bag:
        with pytest.raises(BagError, match="/mystery has an unknown message type "
                                           "foo_msgs/msg/Bar"):
            bag.raw("/mystery")


def test_missing_or_mistyped_topic(tmp_path, peer):
    with pytest.raises(BagError, match=r"topic /truth is missing \(expected "
                                       r"rins_msgs/msg/NavState\); the bag has /imu/data, "
                                       "/encoder"):
        reader.read_streams(_bad(tmp_path, peer, "missing_topic"))
    shutil.rmtree(tmp_path / "bad")
    with pytest.raises(BagError, match="topic /truth has type rins_msgs/msg/NavError, "
                                       "expected rins_msgs/msg/NavState"):
        reader.read_streams(_bad(tmp_path, peer, "wrong_type"))


def test_other_definition_of_a_known_type(tmp_path, peer):
    path = tmp_path / "hash"
    write_bag(path, peer, n=2, topics={"/imu/data": "sensor_msgs/msg/Imu"})
    meta = path / "metadata.yaml"
    text = meta.read_text()
    ours = typestore.type_hash("sensor_msgs/msg/Imu")
    meta.write_text(text.replace(ours, "RIHS01_" + "1" * 64))
    with pytest.raises(BagError, match="/imu/data: type sensor_msgs/msg/Imu was recorded "
                                       "with another definition"):
        reader.open_bag(path)


# --- rins bag info ---------------------------------------------------------------------------

def test_bag_info(tmp_path, peer, capsys):
    write_bag(tmp_path / "info", peer, n=201)
    assert cli.main(["bag", "info", str(tmp_path / "info")]) == 0
    out = capsys.readouterr().out
    assert "/imu/data" in out and "sensor_msgs/msg/Imu" in out and "201 msgs" in out
    assert "200.00 Hz" in out and "duration:  1.000 s" in out
    assert "/: table continuous about x at 36 deg/s" in out
    assert cli.main(["bag", "info", str(tmp_path / "info"), "--json", "--scenario"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["messages"] == 603 and info["duration_s"] == pytest.approx(1.0)
    assert {t["name"]: t["count"] for t in info["topics"]} == {t: 201 for t in TOPIC_TYPES}
    assert info["scenario"]["/"]["nav_mode"] == "rins"
    assert info["scenario_yaml"] == (tmp_path / "info" / SCENARIO_FILE).read_text()


def test_bag_info_without_scenario(tmp_path, peer, capsys):
    write_bag(tmp_path / "nosc", peer, n=2, scenario=False)
    assert cli.main(["bag", "info", str(tmp_path / "nosc")]) == 0
    assert "scenario:  none stored" in capsys.readouterr().out
    with reader.open_bag(tmp_path / "nosc") as bag, pytest.raises(BagError, match="--params"):
        bag.scenario()


@pytest.mark.parametrize("compress", [False, True])
def test_indexed_fast_path_equals_message_by_message(tmp_path, peer, monkeypatch, compress):
    from rins_nav.bag import fastmcap

    write_bag(tmp_path / "fp", peer, n=120, compress=compress)
    with reader.open_bag(tmp_path / "fp") as bag:
        fast = bag.topic_data(list(TOPIC_TYPES))
        assert all(d.blob is not None for d in fast.values())  # one size per topic
        monkeypatch.setattr(fastmcap, "read_topics", lambda *a, **k: None)
        slow = bag.topic_data(list(TOPIC_TYPES))
        assert all(d.datas is not None for d in slow.values())
        for t in TOPIC_TYPES:
            assert fast[t].log_time_ns.tolist() == slow[t].log_time_ns.tolist()
            assert fast[t].as_bytes() == slow[t].as_bytes()
        a = reader.read_streams(bag)
        monkeypatch.undo()
        b = reader.read_streams(bag)
        assert np.array_equal(a.imu.omega_is_s, b.imu.omega_is_s)
        assert np.array_equal(a.truth.q_xyzw, b.truth.q_xyzw)
