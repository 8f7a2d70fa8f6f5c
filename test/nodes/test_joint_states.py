"""The turntable as a joint: the installed URDF and the node's ``joint_states`` agree with the
simulator's ``C_bs``.

Convention checked here: the URDF root ``base_link`` is FLU (REP 103), the table joints turn
about sensor axes written in the FRD body link ``base_link_frd``, so the URDF's forward
kinematics ``C_{base_link, imu_link}`` equals ``C_FLU_FRD @ C_bs``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from rins_sim.nodes.turntable_node import TurntableNode
from rins_sim.ros import convert as rc
from rins_sim.ros.node import data_qos
from rins_sim.world import urdf
from rins_sim.world.enu import C_FRD_FLU
from rins_sim.world.frames import rot_x, rot_y, rot_z
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import load_scenario
from rins_sim.world.turntable import turntable_from_config
from rins_testing import INSTALL, REPO_ROOT, spin_until
from rins_testing.live import DEFAULT, Background, overlay

URDF_DIR = INSTALL / "rins_sim" / "share" / "rins_sim" / "urdf"

#: Installed URDF -> the table section it was generated for.
TABLES = {
    "rins_turntable.urdf": {"scheme": "continuous", "axis": "x"},
    "rins_turntable_two_axis.urdf": {"scheme": "two_axis", "axis": "x", "inner_axis": "z",
                                     "inner_rate_dps": 10.0},
}


def _rpy(rpy: list[float]) -> np.ndarray:
    r, p, y = rpy
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def _axis_rotation(axis: np.ndarray, q: float) -> np.ndarray:
    """Rodrigues: the active rotation by q about a unit axis (URDF revolute joints)."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(q) * K + (1.0 - np.cos(q)) * (K @ K)


class Urdf:
    """A URDF parsed with ElementTree (rotations only: every origin xyz here is zero)."""

    def __init__(self, text: str) -> None:
        root = ET.fromstring(text)
        self.links = [e.get("name") for e in root.findall("link")]
        self.joints = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            axis = j.find("axis")
            self.joints[j.get("name")] = {
                "type": j.get("type"), "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "xyz": [float(v) for v in origin.get("xyz").split()],
                "rpy": [float(v) for v in origin.get("rpy").split()],
                "axis": None if axis is None else [float(v) for v in axis.get("xyz").split()]}

    def movable(self) -> list[str]:
        return [n for n, j in self.joints.items() if j["type"] in ("revolute", "continuous")]

    def chain(self, root: str, tip: str) -> list[str]:
        by_child = {j["child"]: n for n, j in self.joints.items()}
        out, link = [], tip
        while link != root:
            name = by_child[link]
            out.append(name)
            link = self.joints[name]["parent"]
        return out[::-1]

    def fk(self, root: str, tip: str, positions: dict[str, float]) -> np.ndarray:
        """``C_root,tip``: x_root = C x_tip."""
        C = np.eye(3)
        for name in self.chain(root, tip):
            j = self.joints[name]
            assert j["xyz"] == [0.0, 0.0, 0.0]
            C = C @ _rpy(j["rpy"])
            if j["type"] != "fixed":
                C = C @ _axis_rotation(j["axis"], positions[name])
        return C


def _scenario(table: dict, shared: dict | None = None):
    sets = [f"turntable.{k}={v!r}" for k, v in table.items()]
    sets += [f"shared.{k}={v!r}" for k, v in (shared or {}).items()]
    return load_scenario(DEFAULT, sets)


@pytest.mark.parametrize("name", sorted(TABLES))
def test_installed_urdf_is_the_generated_one(name):
    sc = _scenario(TABLES[name])
    installed = (URDF_DIR / name).read_text(encoding="utf-8")
    assert installed == urdf.scenario_urdf(sc)
    assert installed == (REPO_ROOT / "src" / "rins_sim" / "urdf" / name).read_text("utf-8")
    u = Urdf(installed)
    axes = turntable_from_config(sc.turntable).axes
    assert u.movable() == list(urdf.joint_names(len(axes)))
    assert u.links[0] == "base_link" and "imu_link" in u.links
    chain = u.chain("base_link", "imu_link")
    assert chain == ["base_link_to_frd", *urdf.joint_names(len(axes))]
    assert u.joints["base_link_to_frd"]["parent"] == "base_link"
    assert u.joints["base_link_to_frd"]["child"] == "base_link_frd"
    assert u.joints[chain[-1]]["child"] == "imu_link"
    for joint, axis in zip(urdf.joint_names(len(axes)), axes, strict=True):
        e = np.zeros(3)
        e["xyz".index(axis)] = 1.0
        assert u.joints[joint]["axis"] == e.tolist()
    # the fixed joint is FLU -> FRD
    np.testing.assert_array_equal(np.round(u.fk("base_link", "base_link_frd", {}), 15),
                                  C_FRD_FLU)


def test_generator_names_the_scenario_frames():
    sc = _scenario({"scheme": "indexing", "positions": 8, "axis": "y", "inner_axis": "x"},
                   {"body_frame_id": "vehicle", "sensor_frame_id": "imu_s"})
    u = Urdf(urdf.scenario_urdf(sc))
    assert u.chain("vehicle", "imu_s") == ["vehicle_to_frd", "table_outer_joint",
                                           "table_inner_joint"]
    assert u.joints["table_outer_joint"]["axis"] == [0.0, 1.0, 0.0]
    assert u.joints["table_inner_joint"]["axis"] == [1.0, 0.0, 0.0]


def test_turntable_urdf_tool(tmp_path, capsys):
    assert urdf.main(["--params", str(DEFAULT)]) == 0
    assert capsys.readouterr().out == (URDF_DIR / "rins_turntable.urdf").read_text("utf-8")
    assert urdf.main(["--set", "turntable.axis=w"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("turntable_urdf: error:") and "turntable.axis" \
        in err[0]


@pytest.mark.parametrize("name", sorted(TABLES))
def test_joint_states_drive_the_urdf_to_c_bs(name, ros_context, ros_node, tmp_path,
                                             destroy_later):
    table = {**TABLES[name], "rate_dps": 36.0, "encoder_rate_hz": 100.0}
    shared = {"duration_s": 0.5, "epoch_s": 100.0}
    args = overlay(tmp_path, DEFAULT, {"turntable": {**shared, **table}})
    got: dict[str, list[bytes]] = {"joints": [], "encoder": []}
    # subscribed before the node starts publishing: it waits for one encoder subscriber
    ros_node.create_subscription(JointState, "joint_states", got["joints"].append, data_qos(),
                                 raw=True)
    tt = TurntableNode(context=ros_context, cli_args=args)
    destroy_later.append(tt)
    spin_until(tt, lambda: tt.pub_joints.get_subscription_count() >= 1, 20.0)
    from rins_msgs.msg import EncoderReading

    ros_node.create_subscription(EncoderReading, "encoder", got["encoder"].append, data_qos(),
                                 raw=True)
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ros_context)
    for n in (tt, ros_node):
        ex.add_node(n)
    spin_until(ex, lambda: tt.state == "done" and len(got["joints"]) == 51
               and len(got["encoder"]) == 51, 30.0,
               what=lambda: f"{tt.state}, { {k: len(v) for k, v in got.items()} }")
    ex.shutdown()

    sc = tt.scenario
    motion = turntable_from_config(sc.turntable)
    u = Urdf((URDF_DIR / name).read_text(encoding="utf-8"))
    grid = SampleGrid(sc.world.epoch_s, sc.turntable.encoder_rate_hz)
    msgs = [deserialize_message(d, JointState) for d in got["joints"]]
    encs = [deserialize_message(d, EncoderReading) for d in got["encoder"]]
    turned = 0.0
    for j, (m, e) in enumerate(zip(msgs, encs, strict=True)):
        assert list(m.name) == u.movable() == list(urdf.joint_names(motion.n_axes))
        assert rc.from_time(m.header.stamp) == rc.from_time(e.header.stamp) == grid.stamp_ns(j)
        assert list(m.position) == [a.angle for a in e.axes]
        assert list(m.velocity) == [a.rate for a in e.axes]
        assert len(m.effort) == len(m.name) and np.isnan(m.effort).all()  # none measured
        C_flu_s = u.fk("base_link", "imu_link", dict(zip(m.name, m.position, strict=True)))
        C_bs = motion.C_bs(np.array([j / sc.turntable.encoder_rate_hz]))[0]
        np.testing.assert_allclose(C_FRD_FLU @ C_flu_s, C_bs, rtol=0.0, atol=1e-12)
        turned = max(turned, float(np.abs(C_bs - np.eye(3)).max()))
    assert turned > 0.3  # the table did turn (18 deg in 0.5 s)


def test_a_rins_navigating_the_joint_states_equals_the_one_navigating_the_encoder(
        ros_context, ros_node, tmp_path, destroy_later):
    """The simulated turntable publishes both: a navigation node reading ``joint_states``
    (``nav.encoder_source: joint_states``, the rins joint names by default) gives the states
    and errors of the one reading ``encoder``, to the last bit."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    from rins_msgs.msg import NavError, NavState
    from rins_nav.nodes.nav_node import NavNode
    from rins_sim.nodes.imu_node import ImuNode
    from rins_sim.ros.node import output_qos

    shared = {"duration_s": 2.0, "epoch_s": 1000.0, "heading_deg": 30.0,
              "trajectory": "straight_and_turn", "straight_s": 0.5}
    table = {"scheme": "two_axis", "axis": "x", "inner_axis": "z", "rate_dps": 36.0,
             "inner_rate_dps": 10.0, "encoder_rate_hz": 100.0}
    args = overlay(tmp_path, DEFAULT, {"turntable": {**shared, **table}, "imu": shared,
                                       "enc/nav": shared,
                                       "js/nav": {**shared, "encoder_source": "joint_states"}})
    sim_time = [Parameter("use_sim_time", value=True)]
    tt = TurntableNode(context=ros_context, cli_args=args, parameter_overrides=sim_time)
    destroy_later.append(tt)
    with Background(ros_context, tt):
        imu = ImuNode(context=ros_context, cli_args=args, parameter_overrides=sim_time)
    destroy_later.append(imu)
    navs = {}
    with Background(ros_context, tt, imu):
        for ns, source in (("/enc", "reading"), ("/js", "joint_states")):
            remap = ["-r", f"__ns:={ns}", "-r", "imu/data:=/imu/data", "-r",
                     "encoder:=/encoder", "-r", "joint_states:=/joint_states", "-r",
                     "truth:=/truth"]
            navs[source] = NavNode(context=ros_context, imu_node="/imu",
                                   turntable_node="/turntable", cli_args=[*args, *remap],
                                   parameter_overrides=sim_time)
            assert navs[source].cfg.encoder_source == source
            destroy_later.append(navs[source])
    got = {k: {"state": [], "error": []} for k in navs}
    for source, ns in (("reading", "/enc"), ("joint_states", "/js")):
        ros_node.create_subscription(NavState, f"{ns}/nav/state", got[source]["state"].append,
                                     output_qos(), raw=True)
        ros_node.create_subscription(NavError, f"{ns}/nav/error", got[source]["error"].append,
                                     output_qos(), raw=True)
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (tt, imu, *navs.values(), ros_node):
        ex.add_node(n)
    spin_until(ex, lambda: tt.pub_joints.get_subscription_count() == 1
               and tt.pub.get_subscription_count() == 1
               and tt.state == "running" and imu.state == "running", 20.0,
               what=lambda: f"turntable {tt.state}, imu {imu.state}")
    clock = ros_node.create_publisher(Clock, "/clock", 10)
    end = Clock()
    end.clock = rc.to_time(SampleGrid(1000.0, 1.0).epoch_ns + 3 * 10**9)
    clock.publish(end)
    rows = 21  # 10 Hz over 2 s, and the initial state
    spin_until(ex, lambda: all(n.state == "done" for n in navs.values())
               and all(len(g["error"]) == rows for g in got.values()), 60.0,
               what=lambda: f"{[n.state for n in navs.values()]} "
                            f"{ {k: len(g['error']) for k, g in got.items()} }")
    ex.shutdown()
    assert navs["joint_states"].core.counters.received["encoder"] == 201
    assert navs["joint_states"].core.counters.rejected == navs["reading"].core.counters.rejected

    def values(raw, typ):
        m = deserialize_message(raw, typ)
        if typ is NavState:
            o, v = m.orientation, m.velocity_ned
            return (rc.from_time(m.header.stamp), o.x, o.y, o.z, o.w, v.x, v.y, v.z,
                    m.latitude, m.longitude, m.height, m.imu_samples)
        a, v, p = m.attitude_error_ned, m.velocity_error_ned, m.position_error_ned
        return (rc.from_time(m.header.stamp), a.x, a.y, a.z, v.x, v.y, v.z, p.x, p.y, p.z)

    for key, typ in (("state", NavState), ("error", NavError)):
        a = sorted(values(x, typ) for x in got["reading"][key])
        b = sorted(values(x, typ) for x in got["joint_states"][key])
        assert len(a) == rows and a == b
    # the table did turn (both axes), so the angles mattered
    assert abs(values(got["reading"]["state"][-1], NavState)[1]) > 0.0
