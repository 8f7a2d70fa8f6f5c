"""Messages <-> arrays for the live pipeline: stamps on the sample grid, IMU, encoder, states.

Pure functions (no node, no DDS): the nodes are thin adapters around them.

Stamps are integer nanoseconds on the sample grid of :mod:`rins_sim.world.grid`.

Message conventions are those of the ``.msg`` files (NED/FRD, SI); ``sensor_msgs/Imu``
follows REP 145: data in the sensor frame S (``header.frame_id``), orientation unknown
(``orientation_covariance[0] = -1``), covariances of the rate and the specific force from
the noise model (:func:`imu_covariances`).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Vector3
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import Imu

from rins_msgs.msg import EncoderAxis, EncoderReading, FilterState, NavError, NavState
from rins_sim.wire import cdr
from rins_sim.world import frames
from rins_sim.world.grid import NS_PER_S
from rins_sim.world.imu_model import NoiseModel

FloatArray = NDArray[np.float64]


NED_FRAME = "ned"
"""``frame_id`` of navigation states and errors."""

MODES: dict[str, int] = {"cins": NavState.MODE_CINS, "rins": NavState.MODE_RINS,
                         "truth": NavState.MODE_TRUTH}
"""Mode name -> ``NavState`` / ``NavError`` mode constant."""



# --- stamps ---------------------------------------------------------------------------------

def to_time(stamp_ns: int) -> Time:
    """``builtin_interfaces/Time`` of a stamp [ns] (>= 0, <= :data:`STAMP_MAX_NS`)."""
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nsec)


def set_time(t: Time, stamp_ns: int) -> None:
    """Write a stamp [ns] into an existing ``Time``."""
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    t.sec = sec
    t.nanosec = nsec


def from_time(t: Time) -> int:
    """Stamp [ns] of a ``builtin_interfaces/Time``."""
    return t.sec * NS_PER_S + t.nanosec


# --- IMU ------------------------------------------------------------------------------------

def imu_covariances(noise: NoiseModel, dt_s: float) -> tuple[list[float], list[float]]:
    """Row-major 3x3 covariances of one IMU sample (rate and specific force).

    Units (rad/s)^2 and (m/s^2)^2. The variance of each axis is that of the random errors
    of one sample: the white noise
    (``density^2 / dt``) plus the stationary variance of the Gauss-Markov bias (``sigma^2``)
    when that process is on; axes are independent. The constant errors (biases, scale
    factors, misalignments) are deterministic unknowns and are not included. All zeros
    (an ideal IMU) is what REP 145 reads as "covariance unknown".

    Parameters
    ----------
    noise : NoiseModel
    dt_s : float
        Sampling interval [s].

    Returns
    -------
    gyro, accel : list of float, length 9
    """
    var_w = noise.gyro_arw_rpss**2 / dt_s
    var_f = noise.accel_vrw_mpsss**2 / dt_s
    if noise.gyro_gm_sigma_rps > 0.0 and noise.gyro_gm_tau_s > 0.0:
        var_w += noise.gyro_gm_sigma_rps**2
    if noise.accel_gm_sigma_mps2 > 0.0 and noise.accel_gm_tau_s > 0.0:
        var_f += noise.accel_gm_sigma_mps2**2
    return ([var_w, 0.0, 0.0, 0.0, var_w, 0.0, 0.0, 0.0, var_w],
            [var_f, 0.0, 0.0, 0.0, var_f, 0.0, 0.0, 0.0, var_f])


def new_imu_msg(frame_id: str, gyro_cov: Sequence[float], accel_cov: Sequence[float]) -> Imu:
    """An ``Imu`` message with the constant fields set (frame, REP 145 covariances).

    The message is meant to be reused: :func:`fill_imu` writes stamp and data, and
    ``publish`` serializes at once, so one object serves every sample.
    """
    msg = Imu()
    msg.header.frame_id = frame_id
    msg.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
    cov = [0.0] * 9
    cov[0] = -1.0  # REP 145: orientation not provided
    msg.orientation_covariance = cov
    msg.angular_velocity_covariance = [float(c) for c in gyro_cov]
    msg.linear_acceleration_covariance = [float(c) for c in accel_cov]
    return msg


def fill_imu(msg: Imu, stamp_ns: int, omega: Sequence[float], f: Sequence[float]) -> Imu:
    """Write a sample into ``msg`` (stamp [ns]; ``omega_is_s`` [rad/s], ``f_s`` [m/s^2] in S)."""
    set_time(msg.header.stamp, stamp_ns)
    w = msg.angular_velocity
    w.x, w.y, w.z = float(omega[0]), float(omega[1]), float(omega[2])
    a = msg.linear_acceleration
    a.x, a.y, a.z = float(f[0]), float(f[1]), float(f[2])
    return msg


def imu_from_msg(msg: Imu) -> tuple[int, tuple[float, float, float], tuple[float, float, float]]:
    """``(stamp_ns, omega_is_s, f_s)`` of an ``Imu`` message."""
    w = msg.angular_velocity
    a = msg.linear_acceleration
    return from_time(msg.header.stamp), (w.x, w.y, w.z), (a.x, a.y, a.z)


# --- encoder --------------------------------------------------------------------------------

AXIS_ROLE_NAMES: tuple[str, ...] = ("outer", "inner")
"""``EncoderAxis.name`` of the table axes, outer to inner."""


def new_encoder_msg(body_frame_id: str, sensor_frame_id: str, axis_units: ArrayLike,
                    resolution_rad: float) -> EncoderReading:
    """An ``EncoderReading`` with the constant fields set (frames, axes, resolution).

    Parameters
    ----------
    body_frame_id, sensor_frame_id : str
        ``header.frame_id`` (B) and ``child_frame_id`` (S).
    axis_units : array_like, shape (n_axes, 3)
        Unit axes, outer to inner.
    resolution_rad : float
        Quantization step [rad].
    """
    units = np.asarray(axis_units, dtype=float).reshape(-1, 3)
    msg = EncoderReading()
    msg.header.frame_id = body_frame_id
    msg.child_frame_id = sensor_frame_id
    msg.axes = [
        EncoderAxis(name=AXIS_ROLE_NAMES[i],
                    axis=Vector3(x=float(u[0]), y=float(u[1]), z=float(u[2])))
        for i, u in enumerate(units)
    ]
    msg.resolution = float(resolution_rad)
    return msg


def fill_encoder(msg: EncoderReading, stamp_ns: int, angles: Sequence[float],
                 rates: Sequence[float]) -> EncoderReading:
    """Write a reading into ``msg``: stamp [ns], angles [rad] and rates [rad/s] per axis."""
    set_time(msg.header.stamp, stamp_ns)
    for ax, a, r in zip(msg.axes, angles, rates, strict=True):
        ax.angle = float(a)
        ax.rate = float(r)
    return msg


def encoder_from_msg(msg: EncoderReading
                     ) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[tuple[float, ...],
                                                                            ...]]:
    """``(stamp_ns, angles, rates, axis unit vectors)`` of an ``EncoderReading``."""
    axes = msg.axes
    return (from_time(msg.header.stamp), tuple(a.angle for a in axes),
            tuple(a.rate for a in axes), tuple((a.axis.x, a.axis.y, a.axis.z) for a in axes))


# --- navigation states and errors -----------------------------------------------------------

def _vec(v: ArrayLike) -> Vector3:
    x = np.asarray(v, dtype=float)
    return Vector3(x=float(x[0]), y=float(x[1]), z=float(x[2]))


def nav_state_msgs(stamps_ns: Sequence[int], mode: int, C_nb: ArrayLike, v_n: ArrayLike,
                   lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike,
                   samples: Sequence[int]) -> list[NavState]:
    """``NavState`` messages of a batch of states (quaternions and Euler angles vectorized).

    Parameters
    ----------
    stamps_ns : sequence of int, length n
    mode : int
        ``NavState.MODE_*``.
    C_nb : array_like, shape (n, 3, 3)
    v_n : array_like, shape (n, 3)
    lat_rad, lon_rad, h_m : array_like, shape (n,)
    samples : sequence of int, length n
        ``imu_samples`` of each state.

    Returns
    -------
    list of NavState
    """
    C = np.asarray(C_nb, dtype=float).reshape(-1, 3, 3)
    q = frames.dcm_to_quat(C)
    rpy = frames.dcm_to_euler(C)
    v = np.asarray(v_n, dtype=float).reshape(-1, 3)
    lat = np.asarray(lat_rad, dtype=float).reshape(-1)
    lon = np.asarray(lon_rad, dtype=float).reshape(-1)
    h = np.asarray(h_m, dtype=float).reshape(-1)
    out = []
    for i, stamp in enumerate(stamps_ns):
        m = NavState()
        m.header.stamp = to_time(stamp)
        m.header.frame_id = NED_FRAME
        m.mode = mode
        w, x, y, z = (float(c) for c in q[i])
        m.orientation = Quaternion(x=x, y=y, z=z, w=w)
        m.rpy = _vec(rpy[i])
        m.velocity_ned = _vec(v[i])
        m.latitude = float(lat[i])
        m.longitude = float(lon[i])
        m.height = float(h[i])
        m.imu_samples = int(samples[i])
        out.append(m)
    return out


def nav_state_from_msg(msg: NavState) -> tuple[int, FloatArray, FloatArray, float, float, float]:
    """``(stamp_ns, C_nb (3, 3), v_n (3,), lat_rad, lon_rad, h_m)`` of a ``NavState``."""
    o = msg.orientation
    C = frames.quat_to_dcm(np.array([o.w, o.x, o.y, o.z]))
    v = msg.velocity_ned
    return (from_time(msg.header.stamp), C, np.array([v.x, v.y, v.z]), msg.latitude,
            msg.longitude, msg.height)


def filter_state_msg(stamp_ns: int, mode: int, sensor_errors: ArrayLike, cov: ArrayLike
                     ) -> FilterState:
    """A ``FilterState`` of the filter at one row (SI; order of the message definition).

    Parameters
    ----------
    stamp_ns : int
    mode : int
        ``NavState.MODE_CINS`` or ``MODE_RINS``.
    sensor_errors : array_like, shape (n - 9,)
        The sensor-error estimates in use.
    cov : array_like, shape (n, n)
        Error-state covariance.
    """
    c = np.asarray(cov, dtype=float)
    m = FilterState()
    m.header.stamp = to_time(stamp_ns)
    m.header.frame_id = NED_FRAME
    m.mode = int(mode)
    m.n_states = int(c.shape[0])
    m.sigma = [float(x) for x in np.sqrt(np.maximum(np.diag(c), 0.0))]
    m.sensor_errors = [float(x) for x in np.asarray(sensor_errors, dtype=float).ravel()]
    m.navigation_covariance = [float(x) for x in c[:9, :9].ravel()]
    return m


def nav_error_msg(stamp_ns: int, mode: int, attitude_rad: ArrayLike, velocity_mps: ArrayLike,
                  position_m: ArrayLike, samples: int) -> NavError:
    """A ``NavError`` message (vectors NED: attitude [rad], velocity [m/s], position [m])."""
    m = NavError()
    m.header.stamp = to_time(stamp_ns)
    m.header.frame_id = NED_FRAME
    m.mode = mode
    m.attitude_error_ned = _vec(attitude_rad)
    m.velocity_error_ned = _vec(velocity_mps)
    m.position_error_ned = _vec(position_m)
    m.imu_samples = int(samples)
    return m


def nav_error_from_msg(msg: NavError) -> tuple[int, FloatArray, FloatArray, FloatArray]:
    """``(stamp_ns, attitude (3,), velocity (3,), position (3,))`` of a ``NavError``."""
    def arr(v: Vector3) -> FloatArray:
        return np.array([v.x, v.y, v.z])

    return (from_time(msg.header.stamp), arr(msg.attitude_error_ned),
            arr(msg.velocity_error_ned), arr(msg.position_error_ned))


# --- fixed-layout serialized messages -------------------------------------------------------

_CODES: dict[str, str] = {"<f8": "d", "<f4": "f", "<i4": "i", "<u4": "I", "<u8": "Q",
                         "<i8": "q", "|u1": "B", "|i1": "b", "<u2": "H", "<i2": "h"}
"""numpy dtype string of a layout field -> struct code."""


def _get_path(msg: Any, path: str) -> tuple[Any, str]:
    """(object, attribute) of a dotted path; ``axes[1].angle`` indexes sequences."""
    obj = msg
    parts = path.split(".")
    for part in parts[:-1]:
        name, _, idx = part.partition("[")
        obj = getattr(obj, name)
        if idx:
            obj = obj[int(idx.rstrip("]"))]
    return obj, parts[-1]


def _field_offset(layout: cdr.Layout, path: str, code: str, what: str) -> int:
    """Byte offset of a field of a layout, checked against its struct code.

    ``path`` names a primitive field (``header.stamp.sec``), a whole fixed array
    (``orientation_covariance`` with code ``9d``) or one element of an array or sequence of
    primitives (``position[0]``, code ``d``).
    """
    f = layout.fields.get(path)
    if f is not None:
        have, offset = (f"{f.shape[0]}" if f.shape else "") + _CODES.get(f.dtype.str, "?"), \
            f.offset
    else:
        base, _, idx = path[:-1].rpartition("[") if path.endswith("]") else ("", "", "")
        g = layout.fields.get(base)
        if g is None or not g.shape or not idx.isdigit() or int(idx) >= g.shape[0]:
            raise ValueError(f"{what} has no {code} field {path!r}")
        have = _CODES.get(g.dtype.str, "?")
        offset = g.offset + int(idx) * g.dtype.itemsize
    if have != code:
        raise ValueError(f"{what} has no {code} field {path!r}")
    return offset


class FixedCdr:
    """Encode / decode the serialized form of a message whose byte layout does not change.

    A stream of one message type with constant strings and sequence lengths (an IMU's
    ``frame_id``, an encoder's axes) has every field at the same byte offset in every
    message (:func:`rins_sim.wire.cdr.layout_of`, the engine the bag reader uses too). A
    message is written by packing the varying fields into a copy of a template serialized
    once by rclpy, and read by unpacking them: a few
    microseconds instead of building and (de)serializing a Python message object. Values
    are copied bit for bit. Received bytes whose constant data (strings, lengths, constant
    numbers; padding is ignored) differ from the template's are not decoded here
    (:meth:`decode` returns None) and go through rclpy's deserializer instead.

    Parameters
    ----------
    template : ROS message
        The constant fields set; the varying ones are overwritten.
    fields : sequence of (str, str)
        Varying fields as (dotted path, struct code): ``d`` float64, ``i`` int32,
        ``I`` uint32, ``Q`` uint64, ``B`` uint8; ``axes[1].angle`` indexes sequences,
        ``position[1]`` an element of a primitive sequence.

    Raises
    ------
    ValueError
        If the computed layout does not match rclpy's serialization of the template.
    """

    def __init__(self, template: Any, fields: Sequence[tuple[str, str]]) -> None:
        from rclpy.serialization import serialize_message

        self.msg_type = type(template)
        self.paths = [p for p, _ in fields]
        self.codes = [c for _, c in fields]
        for path, _ in fields:  # the template carries zeros in the varying fields
            obj, attr = _get_path(template, path)
            name, _, idx = attr.partition("[")
            if idx:  # an element of a primitive sequence (``position[1]``)
                seq, i = getattr(obj, name), int(idx.rstrip("]"))
                seq[i] = type(seq[i])(0)
            else:
                setattr(obj, attr, type(getattr(obj, attr))(0))
        serialized = serialize_message(template)
        msgtype, defs = cdr.fielddefs_of_message(template)
        layout = cdr.layout_of(defs, msgtype, serialized)
        # rclpy's serializer leaves the alignment padding as it found the buffer: zero it, so
        # that every message written from the template has defined bytes (a bag of the same
        # values is the same bytes, and no stale memory leaves the process).
        clean = bytearray(len(serialized))
        for a, b in layout.spans:
            clean[a:b] = serialized[a:b]
        self.template = bytes(clean)
        size = layout.size
        offsets = []
        for path, code in fields:
            offsets.append((_field_offset(layout, path, code, self.msg_type.__name__), code))
        spans = layout.spans
        runs: list[list[Any]] = []  # contiguous fields of one type, in field order
        for i, (off, code) in enumerate(offsets):
            n = struct.calcsize("<" + code)
            if runs and runs[-1][1] == code and runs[-1][0] + runs[-1][2] * n == off:
                runs[-1][2] += 1
            else:
                runs.append([off, code, 1, i])
        self._runs = [(off, struct.Struct(f"<{n}{code}"), i, n) for off, code, n, i in runs]
        varying = {(off, off + s.size) for off, s, _, _ in self._runs}
        var_bytes = set()
        for a, b in varying:
            var_bytes.update(range(a, b))
        const = sorted({x for a, b in spans for x in range(a, b)} - var_bytes)
        groups: list[list[int]] = []
        for x in const:  # merge into [a, b) ranges
            if groups and groups[-1][1] == x:
                groups[-1][1] = x + 1
            else:
                groups.append([x, x + 1])
        self._const = [(a, b, self.template[a:b]) for a, b in groups]
        self.size = size
        probe = self.encode([(255 if c == "B" else 7) if c in "iIQB" else 0.5
                             for _, c in fields])
        if self.decode(probe) is None:  # pragma: no cover - layout self-check
            raise ValueError(f"CDR layout of {self.msg_type.__name__} not understood")

    def encode(self, values: Sequence[Any]) -> bytes:
        """Serialized message with the varying fields set to ``values`` (field order)."""
        buf = bytearray(self.template)
        for off, s, i, n in self._runs:
            s.pack_into(buf, off, *values[i:i + n])
        return bytes(buf)

    def decode(self, data: bytes) -> list[Any] | None:
        """Varying field values of a serialized message (None: not the template's layout).

        None means the constant data differ from the template's; deserialize it instead.
        """
        if len(data) != self.size:
            return None
        for a, b, ref in self._const:
            if data[a:b] != ref:
                return None
        out: list[Any] = []
        for off, s, _, _ in self._runs:
            out.extend(s.unpack_from(data, off))
        return out

    def deserialize(self, data: bytes) -> Any:
        """The message object of serialized bytes (rclpy's deserializer, any layout)."""
        from rclpy.serialization import deserialize_message

        return deserialize_message(data, self.msg_type)


_XYZ = ("x", "y", "z")
IMU_FIELDS: tuple[tuple[str, str], ...] = (
    ("header.stamp.sec", "i"), ("header.stamp.nanosec", "I"),
    *((f"angular_velocity.{c}", "d") for c in _XYZ),
    *((f"linear_acceleration.{c}", "d") for c in _XYZ),
)
"""Varying fields of the IMU stream: stamp, rate, specific force."""


def imu_codec(frame_id: str, gyro_cov: Sequence[float], accel_cov: Sequence[float]
              ) -> FixedCdr:
    """:class:`FixedCdr` of the ``Imu`` stream (values: sec, nanosec, w x y z, f x y z)."""
    return FixedCdr(new_imu_msg(frame_id, gyro_cov, accel_cov), IMU_FIELDS)


def encoder_codec(body_frame_id: str, sensor_frame_id: str, axis_units: ArrayLike,
                  resolution_rad: float) -> FixedCdr:
    """:class:`FixedCdr` of the encoder stream.

    Values: sec, nanosec, then angle and rate of each axis, outer to inner.
    """
    msg = new_encoder_msg(body_frame_id, sensor_frame_id, axis_units, resolution_rad)
    fields = [("header.stamp.sec", "i"), ("header.stamp.nanosec", "I")]
    for i in range(len(msg.axes)):
        fields += [(f"axes[{i}].angle", "d"), (f"axes[{i}].rate", "d")]
    return FixedCdr(msg, fields)


NAV_STATE_FIELDS: tuple[tuple[str, str], ...] = (
    ("header.stamp.sec", "i"), ("header.stamp.nanosec", "I"), ("mode", "B"),
    *((f"orientation.{c}", "d") for c in ("x", "y", "z", "w")),
    *((f"rpy.{c}", "d") for c in _XYZ), *((f"velocity_ned.{c}", "d") for c in _XYZ),
    ("latitude", "d"), ("longitude", "d"), ("height", "d"), ("imu_samples", "Q"),
)
"""Varying fields of a ``NavState`` (frame ``ned``)."""


def nav_state_codec() -> FixedCdr:
    """:class:`FixedCdr` of ``NavState`` (values in :data:`NAV_STATE_FIELDS` order)."""
    msg = NavState()
    msg.header.frame_id = NED_FRAME
    return FixedCdr(msg, NAV_STATE_FIELDS)


def stamp_values(stamp_ns: int) -> tuple[int, int]:
    """``(sec, nanosec)`` of a stamp [ns]."""
    return divmod(int(stamp_ns), NS_PER_S)


def nav_state_values(stamps_ns: Sequence[int], mode: int, C_nb: ArrayLike, v_n: ArrayLike,
                     lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike,
                     samples: Sequence[int]) -> list[list[Any]]:
    """:func:`nav_state_codec` values of a batch of states (quaternions, Euler vectorized)."""
    C = np.asarray(C_nb, dtype=float).reshape(-1, 3, 3)
    q = frames.dcm_to_quat(C)
    rpy = frames.dcm_to_euler(C)
    cols = np.concatenate([q[:, 1:4], q[:, :1], rpy, np.asarray(v_n, dtype=float).reshape(-1, 3),
                           np.asarray(lat_rad, dtype=float).reshape(-1, 1),
                           np.asarray(lon_rad, dtype=float).reshape(-1, 1),
                           np.asarray(h_m, dtype=float).reshape(-1, 1)], axis=1).tolist()
    return [[*stamp_values(s), mode, *row, int(k)]
            for s, row, k in zip(stamps_ns, cols, samples, strict=True)]
