"""Bags that rins did not write: plain rosbags scripts, as a driver's recording looks.

Everything here uses rosbags' own :class:`rosbags.rosbag2.Writer` and the Jazzy typestore
(``get_typestore(Stores.ROS2_JAZZY)``), never the project's writer, recorder or codecs:

* ``sensor_msgs/Imu`` as a ROS driver publishes it: REP 103 axes (FLU: x forward, y left,
  z up) unless asked otherwise, ``header.frame_id`` = the driver's frame, no orientation
  (``orientation_covariance[0] = -1``), its own covariances;
* the topic metadata ``ros2 bag record`` writes for a sensor-data publisher (best effort,
  keep last 5, volatile);
* ``sensor_msgs/JointState`` as ros2_control's ``joint_state_broadcaster`` publishes it:
  every joint of the robot (the table's among others, not first), positions, velocities
  and efforts;
* ``sensor_msgs/NavSatFix`` fixes, ``nav_msgs/Odometry`` reference poses (REP 105: local
  ENU, body FLU);
* MCAP or sqlite3 storage.

The values come from a rins world evaluated at the (jittered) stamps of
:func:`rins_testing.hil_peer.streams`, so the tests know the truth at every stamp.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: FRD sensor axes -> FLU message axes (and back): x, -y, -z.
FRD_TO_FLU = np.array([1.0, -1.0, -1.0])


def typestore():
    """rosbags' ROS 2 Jazzy typestore."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def sensor_data_qos():
    """The offered QoS ``ros2 bag record`` stores for a sensor-data publisher."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    inf = QosTime(9223372036, 854775807)
    return [Qos(history=QosHistory.KEEP_LAST, depth=5,
                reliability=QosReliability.BEST_EFFORT, durability=QosDurability.VOLATILE,
                deadline=inf, lifespan=inf, liveliness=QosLiveliness.AUTOMATIC,
                liveliness_lease_duration=inf, avoid_ros_namespace_conventions=False)]


EPOCH = 1_700_000_000.0
LAT, LON = 35.7, 51.4
HW = """\
/**:
  ros__parameters:
    duration_s: {duration}
    epoch_s: {epoch}
    latitude_deg: {lat}
    longitude_deg: {lon}
    heading_deg: 30.0
    trajectory: straight_and_turn
    speed_mps: 10.0
    straight_s: 4.0
    turn_deg: 90.0
    turn_rate_dps: 15.0
    sensor_frame_id: imu_link
    body_frame_id: base_link
/**/turntable:
  ros__parameters:
    scheme: {scheme}
    axis: z
    rate_dps: 36.0
    encoder_rate_hz: 100.0
/**/imu:
  ros__parameters:
    rate_hz: 100.0
    output: rate
/**/nav:
  ros__parameters:
    mode: {mode}
    time_base: stamps
    config_source: parameters
    imu_rate_hz: 100.0
    imu_output: rate
    table_axes: {axes}
    encoder_rate_hz: 100.0
    input_reliability: best_effort
    output_rate_hz: 10.0
    initial_state: parameters
    initial_latitude_deg: {lat}
    initial_longitude_deg: {lon}
    initial_height_m: 0.0
    initial_rpy_deg: [0.0, 0.0, 30.0]
    initial_velocity_ned_mps: [{vn}, {ve}, 0.0]
"""


def hardware_params(tmp_path, *, mode="cins", duration=20.0, name="hw.yaml", extra=""):
    """A parameter file: the hardware navigation and its world (a vehicle that drives a
    90 deg turn; the table turning about z at 36 deg/s for a RINS)."""
    rins = mode == "rins"
    text = HW.format(duration=duration, epoch=EPOCH, lat=LAT, lon=LON, mode=mode,
                     scheme="continuous" if rins else "none", axes="z" if rins else "none",
                     vn=repr(10.0 * math.cos(math.radians(30.0))),
                     ve=repr(10.0 * math.sin(math.radians(30.0))))
    path = tmp_path / name
    path.write_text(text + extra, encoding="utf-8")
    return path


@dataclass
class Topic:
    """One topic to write: name, type and ``(stamp_ns, message)`` pairs in log order."""

    name: str
    msgtype: str
    messages: list


def _stamp(store, t_ns: int):
    Time = store.types["builtin_interfaces/msg/Time"]
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def _header(store, t_ns: int, frame_id: str):
    return store.types["std_msgs/msg/Header"](stamp=_stamp(store, t_ns), frame_id=frame_id)


def imu_messages(store, stamps_ns: Sequence[int], omega_frd: np.ndarray, f_frd: np.ndarray,
                 *, axes: str = "flu", frame_id: str = "imu_link") -> list:
    """``sensor_msgs/Imu`` messages of FRD samples, written in the driver's axes."""
    Imu = store.types["sensor_msgs/msg/Imu"]
    Quaternion = store.types["geometry_msgs/msg/Quaternion"]
    Vector3 = store.types["geometry_msgs/msg/Vector3"]
    sign = FRD_TO_FLU if axes == "flu" else np.ones(3)
    if axes not in ("flu", "frd"):
        raise ValueError(axes)
    w = np.asarray(omega_frd, dtype=float) * sign
    f = np.asarray(f_frd, dtype=float) * sign
    gyro_cov = np.array([1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6], dtype=float)
    acc_cov = np.array([1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4], dtype=float)
    no_orientation = np.array([-1.0] + [0.0] * 8)
    out = []
    for i, t in enumerate(stamps_ns):
        out.append((int(t), Imu(
            header=_header(store, int(t), frame_id),
            orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=no_orientation,
            angular_velocity=Vector3(x=float(w[i, 0]), y=float(w[i, 1]), z=float(w[i, 2])),
            angular_velocity_covariance=gyro_cov,
            linear_acceleration=Vector3(x=float(f[i, 0]), y=float(f[i, 1]), z=float(f[i, 2])),
            linear_acceleration_covariance=acc_cov)))
    return out


def joint_state_messages(store, stamps_ns: Sequence[int], angles_rad: np.ndarray,
                         rates_rps: np.ndarray | None, table_joints: Sequence[str],
                         *, others: Sequence[str] = ("left_wheel_joint", "zz_lidar_joint"),
                         frame_id: str = "") -> list:
    """``sensor_msgs/JointState`` as joint_state_broadcaster publishes it.

    Every joint in alphabetical order (the table's joints among ``others``), positions,
    velocities (omitted when ``rates_rps`` is None) and efforts of every joint.
    """
    JointState = store.types["sensor_msgs/msg/JointState"]
    names = sorted([*table_joints, *others])
    where = [names.index(j) for j in table_joints]
    out = []
    for i, t in enumerate(stamps_ns):
        pos = np.zeros(len(names))
        vel = np.zeros(len(names))
        pos[where] = angles_rad[i]
        if rates_rps is not None:
            vel[where] = rates_rps[i]
        for k, name in enumerate(names):  # the other joints move too
            if name not in table_joints:
                pos[k] = 0.1 * k + 1e-3 * i
                vel[k] = 0.1
        out.append((int(t), JointState(
            header=_header(store, int(t), frame_id), name=list(names), position=pos,
            velocity=vel if rates_rps is not None else np.zeros(0),
            effort=np.full(len(names), 0.25))))
    return out


def navsatfix_messages(store, stamps_ns: Sequence[int], lat_rad, lon_rad, h_m,
                       frame_id: str = "gnss_link", sigma_m: float = 1.0) -> list:
    """``sensor_msgs/NavSatFix`` fixes (status FIX, GPS service, diagonal covariance)."""
    NavSatFix = store.types["sensor_msgs/msg/NavSatFix"]
    NavSatStatus = store.types["sensor_msgs/msg/NavSatStatus"]
    out = []
    for i, t in enumerate(stamps_ns):
        out.append((int(t), NavSatFix(
            header=_header(store, int(t), frame_id),
            status=NavSatStatus(status=0, service=1),
            latitude=math.degrees(float(lat_rad[i])), longitude=math.degrees(float(lon_rad[i])),
            altitude=float(h_m[i]),
            position_covariance=np.array([sigma_m ** 2, 0, 0, 0, sigma_m ** 2, 0, 0, 0,
                                          sigma_m ** 2], dtype=float),
            position_covariance_type=2)))
    return out


def odometry_messages(store, stamps_ns: Sequence[int], C_nb, v_n, lat_rad, lon_rad, h_m,
                      origin_rad_m: tuple[float, float, float],
                      frame_id: str = "map", child_frame_id: str = "base_link") -> list:
    """``nav_msgs/Odometry`` of a NED/FRD state: REP 105 local ENU pose of the FLU body.

    The ENU position is the exact local tangent-plane position (ECEF difference rotated to
    ENU at the origin), computed here with plain formulas; the twist is in the child (FLU)
    frame.
    """
    Odometry = store.types["nav_msgs/msg/Odometry"]
    g = store.types
    lat0, lon0, h0 = origin_rad_m
    x0 = np.array(_ecef(lat0, lon0, h0))
    sl, cl, so, co = math.sin(lat0), math.cos(lat0), math.sin(lon0), math.cos(lon0)
    R = np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])
    frd_to_flu = np.diag(FRD_TO_FLU)
    out = []
    for i, t in enumerate(stamps_ns):
        x = np.array(_ecef(float(lat_rad[i]), float(lon_rad[i]),
                                            float(h_m[i])))
        p = R @ (x - x0)
        # orientation of the FLU body in the ENU axes of the origin: ECEF -> ENU(origin),
        # NED(here) -> ECEF, body FRD -> NED(here), FLU -> FRD
        la, lo = float(lat_rad[i]), float(lon_rad[i])
        C_ne = np.array([[-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo),
                          math.cos(la)],
                         [-math.sin(lo), math.cos(lo), 0.0],
                         [-math.cos(la) * math.cos(lo), -math.cos(la) * math.sin(lo),
                          -math.sin(la)]])
        C_lf = R @ C_ne.T @ C_nb[i] @ frd_to_flu
        q = _dcm_to_quat_xyzw(C_lf)
        v_f = frd_to_flu @ C_nb[i].T @ v_n[i]
        pose = g["geometry_msgs/msg/PoseWithCovariance"](
            pose=g["geometry_msgs/msg/Pose"](
                position=g["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                orientation=g["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])),
            covariance=np.zeros(36))
        twist = g["geometry_msgs/msg/TwistWithCovariance"](
            twist=g["geometry_msgs/msg/Twist"](
                linear=g["geometry_msgs/msg/Vector3"](x=v_f[0], y=v_f[1], z=v_f[2]),
                angular=g["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36))
        out.append((int(t), Odometry(header=_header(store, int(t), frame_id),
                                     child_frame_id=child_frame_id, pose=pose, twist=twist)))
    return out


def _ecef(lat: float, lon: float, h: float) -> tuple[float, float, float]:
    """WGS-84 geodetic to ECEF [m] (plain formulas, not rins's)."""
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    n = a / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
    return ((n + h) * math.cos(lat) * math.cos(lon), (n + h) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - e2) + h) * math.sin(lat))


def _dcm_to_quat_xyzw(C: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(C)
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s, (C[2, 1] - C[1, 2]) / s, (C[0, 2] - C[2, 0]) / s, \
            (C[1, 0] - C[0, 1]) / s
    else:
        i = int(np.argmax(np.diag(C)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + C[i, i] - C[j, j] - C[k, k])
        q = np.zeros(3)
        q[i] = 0.25 * s
        q[j] = (C[j, i] + C[i, j]) / s
        q[k] = (C[k, i] + C[i, k]) / s
        w = (C[k, j] - C[j, k]) / s
        x, y, z = q
    return np.array([x, y, z, w])


def write_bag(path: Path, topics: Sequence[Topic], *, storage: str = "mcap",
              version: int = 9, qos: dict[str, list] | None = None, store=None) -> Path:
    """Write a rosbag2 bag with rosbags alone, messages interleaved in stamp order.

    ``qos`` maps topic names to offered QoS profiles (default: sensor data for every
    topic, as ``ros2 bag record`` stores a driver's).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = store or typestore_with_rins_msgs()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    events = []
    with Writer(path, version=version, storage_plugin=plugin) as w:
        conns = {}
        for tp in topics:
            prof = (qos or {}).get(tp.name, sensor_data_qos())
            conns[tp.name] = w.add_connection(tp.name, tp.msgtype, typestore=store,
                                              offered_qos_profiles=prof)
            for t, msg in tp.messages:
                events.append((t, tp.name, store.serialize_cdr(msg, tp.msgtype)))
        events.sort(key=lambda e: e[0])  # stable: equal stamps keep the topic order
        for t, name, data in events:
            # log time = receive time: the stamp plus a small, growing transport delay
            w.write(conns[name], int(t) + 200_000, data)
    return path


def typestore_with_rins_msgs():
    """The Jazzy typestore plus rins_msgs, registered from the package's .msg files (the
    interface a third-party tool would build from; not rins's own typestore)."""
    from rosbags.typesys import get_types_from_msg

    from rins_testing import REPO_ROOT

    store = typestore()
    msg_dir = REPO_ROOT / "src" / "rins_msgs" / "msg"
    defs = {}
    for path in sorted(msg_dir.glob("*.msg")):
        defs.update(get_types_from_msg(path.read_text(encoding="utf-8"),
                                       f"rins_msgs/msg/{path.stem}"))
    store.register(defs)
    return store


def encoder_messages(store, stamps_ns: Sequence[int], angles_rad: np.ndarray,
                     rates_rps: np.ndarray, axis_units: np.ndarray, *,
                     frame_id: str = "base_link", child_frame_id: str = "imu_link") -> list:
    """``rins_msgs/EncoderReading`` messages (a third-party table driver that uses them)."""
    Reading = store.types["rins_msgs/msg/EncoderReading"]
    Axis = store.types["rins_msgs/msg/EncoderAxis"]
    Vector3 = store.types["geometry_msgs/msg/Vector3"]
    out = []
    for i, t in enumerate(stamps_ns):
        axes = [Axis(name=f"axis{m}", axis=Vector3(x=float(u[0]), y=float(u[1]), z=float(u[2])),
                     angle=float(angles_rad[i, m]), rate=float(rates_rps[i, m]))
                for m, u in enumerate(axis_units)]
        out.append((int(t), Reading(header=_header(store, int(t), frame_id),
                                    child_frame_id=child_frame_id, axes=axes,
                                    resolution=0.0)))
    return out
