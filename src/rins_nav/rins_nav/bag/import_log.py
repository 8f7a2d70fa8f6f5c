"""``rins bag import FILE --out BAG``: an IMU's text or CSV log as a rosbag2 bag.

A logger that writes one line per sample (time, three gyro and three accelerometer values,
in any order among other columns) becomes a standard rosbag2 bag (MCAP, metadata version 8)
of ``sensor_msgs/Imu`` that every reader opens (``ros2 bag info``, rosbags, Foxglove) and that
``rins replay BAG --offline --params HW`` navigates.

The columns
    By the header line (the first line that is not a comment, when its fields are not all
    numbers): time ``t``, ``time``, ``t_s``, ``timestamp`` or ``stamp``; gyro ``gx`` /
    ``gyro_x`` / ``wx`` / ``omega_x`` ...; accelerometer ``ax`` / ``acc_x`` / ``accel_x`` /
    ``fx`` ... (case-insensitive, units in brackets or after an underscore ignored:
    ``gyro_x[dps]``). Or ``--columns T,GX,GY,GZ,AX,AY,AZ``: seven header names or 1-based
    column numbers in that order (a file without a header needs numbers). Fields are
    separated by commas, semicolons, tabs or spaces (the first data line decides); ``#``
    starts a comment.
The values
    ``--units GYRO,ACCEL``: ``rad/s``, ``deg/s`` or ``deg/h``; ``m/s^2`` or ``g``
    (standard gravity 9.80665 m/s^2). With ``--kind increment`` the values are the
    increments over the interval since the previous line, ``rad`` or ``deg`` and ``m/s``; they
    are stored as the mean rates over those intervals (increment / interval; the first
    line's over the interval that follows it), so navigate them with ``nav.imu_output:
    increment``. ``--axes`` maps the logger's axes onto the sensor frame S as
    ``nav.imu_axes`` does (``frd``, ``flu``, ``rfu``, or e.g. ``y,x,-z``): the bag holds the
    samples in S (forward, right, down), so the navigation reads it with ``nav.imu_axes:
    frd``.
The stamps
    The time column as written, in ``--time-unit`` (``s`` default, ``ms``, ``us``, ``ns``),
    read as a decimal to the nanosecond; it must increase from line to line.

Every line is parsed and checked before anything is written; a line that does not parse is
one error naming the file and line. The bag is written into a temporary directory beside
``--out`` and renamed at the end, so an interrupted or failed import leaves nothing.
"""

from __future__ import annotations

import math
import re
import shutil
import tempfile
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rins_sim.errors import BagError, ConfigError

FloatArray = NDArray[np.float64]
G0_MPS2 = 9.80665
"""Standard gravity [m/s^2] (``--units ...,g``)."""

GYRO_UNITS = {"rate": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "deg/h": math.pi / 180.0 / 3600.0},
              "increment": {"rad": 1.0, "deg": math.pi / 180.0}}
ACCEL_UNITS = {"rate": {"m/s^2": 1.0, "g": G0_MPS2}, "increment": {"m/s": 1.0}}
TIME_UNITS = {"s": 9, "ms": 6, "us": 3, "ns": 0}
"""Powers of ten from the time unit to nanoseconds."""

ROLES = ("t", "gx", "gy", "gz", "ax", "ay", "az")
_ALIASES = {
    "t": ("t", "time", "t_s", "times", "timestamp", "stamp", "time_s"),
    **{f"g{c}": (f"g{c}", f"gyro_{c}", f"gyro{c}", f"w{c}", f"omega_{c}", f"omega{c}",
                 f"rate_{c}", f"gyr_{c}", f"dtheta_{c}", f"dang_{c}")
       for c in "xyz"},
    **{f"a{c}": (f"a{c}", f"acc_{c}", f"accel_{c}", f"acc{c}", f"accel{c}", f"f{c}",
                 f"f_{c}", f"dv_{c}", f"dvel_{c}")
       for c in "xyz"},
}


def _norm(name: str) -> str:
    """A header name without units and decoration: ``"Gyro_X [dps]" -> "gyro_x"``."""
    n = re.sub(r"[\[(].*?[\])]", "", name.strip().strip('"').strip("'")).strip().lower()
    return re.sub(r"[\s\-]+", "_", n)


@dataclass(frozen=True)
class ImuLog:
    """The samples of a log, checked.

    Attributes
    ----------
    t_ns : ndarray of int64, shape (n,)
        Stamps [ns], increasing.
    omega_s : ndarray, shape (n, 3)
        Angular rate in S [rad/s] (mean over the interval for increments).
    f_s : ndarray, shape (n, 3)
        Specific force in S [m/s^2] (likewise).
    columns : tuple of str
        The header names (or numbers) read as t, gx, gy, gz, ax, ay, az.
    lines : ndarray of int64, shape (n,)
        The file line of each sample (1-based).
    """

    t_ns: NDArray[np.int64]
    omega_s: FloatArray
    f_s: FloatArray
    columns: tuple[str, ...]
    lines: NDArray[np.int64]


def _split(line: str, sep: str | None) -> list[str]:
    return [x.strip() for x in (line.split(sep) if sep else line.split())]


def _guess_sep(line: str) -> str | None:
    for sep in (",", ";", "\t"):
        if sep in line:
            return sep
    return None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _columns(header: list[str] | None, spec: str | None, n_fields: int, where: str
             ) -> list[int]:
    """Field index of each of :data:`ROLES`."""
    if spec is not None:
        items = [x.strip() for x in spec.split(",")]
        if len(items) != len(ROLES):
            raise ConfigError(f"--columns {spec!r}: expected {len(ROLES)} items (time, gyro x, "
                              "y, z, accelerometer x, y, z), header names or 1-based numbers")
        out = []
        for role, item in zip(ROLES, items, strict=True):
            if item.isdigit():
                i = int(item) - 1
                if not 0 <= i < n_fields:
                    raise ConfigError(f"--columns: {role} = column {item}, but {where} has "
                                      f"{n_fields} fields")
                out.append(i)
            elif header is not None and _norm(item) in [_norm(h) for h in header]:
                out.append([_norm(h) for h in header].index(_norm(item)))
            else:
                have = ", ".join(header) if header else "no header line"
                raise ConfigError(f"--columns: {role} = {item!r} is not a column of {where} "
                                  f"({have}); give names of the header or 1-based numbers")
        return out
    if header is None:
        raise ConfigError(f"{where}: no header line naming the columns; give --columns "
                          "T,GX,GY,GZ,AX,AY,AZ as 1-based column numbers")
    names = [_norm(h) for h in header]
    out = []
    for role in ROLES:
        hits = [i for i, n in enumerate(names) if n in _ALIASES[role]]
        if len(hits) != 1:
            what = "no column" if not hits else f"{len(hits)} columns"
            raise ConfigError(
                f"{where}: {what} for {role} in the header ({', '.join(header)}); name the "
                f"seven columns with --columns T,GX,GY,GZ,AX,AY,AZ (e.g. "
                f"--columns time,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z)")
        out.append(hits[0])
    return out


def _units(spec: str, kind: str) -> tuple[float, float]:
    """Factors to rad/s (rad) and m/s^2 (m/s) of ``--units GYRO,ACCEL``."""
    parts = [p.strip() for p in spec.split(",")]
    g_ok, a_ok = GYRO_UNITS[kind], ACCEL_UNITS[kind]
    if len(parts) != 2 or parts[0] not in g_ok or parts[1] not in a_ok:
        raise ConfigError(f"--units {spec!r}: expected GYRO,ACCEL with --kind {kind}: gyro one "
                          f"of {', '.join(g_ok)}, accelerometer one of {', '.join(a_ok)}")
    return g_ok[parts[0]], a_ok[parts[1]]


def read_log(path: str | Path, *, columns: str | None = None, units: str | None = None,
             kind: str = "rate", axes: str = "frd", time_unit: str = "s") -> ImuLog:
    """Parse and check a log (module docstring).

    Raises
    ------
    BagError
        For a line that does not parse (naming the file and line), time that does not
        increase, fewer than two samples, an unreadable file.
    ConfigError
        For bad options (columns, units, axes).
    """
    from rins_sim.world import frames

    path = Path(path)
    if kind not in GYRO_UNITS:
        raise ConfigError(f"--kind {kind!r}: expected rate or increment")
    units = units or ("rad/s,m/s^2" if kind == "rate" else "rad,m/s")
    k_gyro, k_acc = _units(units, kind)
    if time_unit not in TIME_UNITS:
        raise ConfigError(f"--time-unit {time_unit!r}: expected one of {', '.join(TIME_UNITS)}")
    try:
        C_sd = frames.axes_matrix(axes)
    except ValueError as exc:
        raise ConfigError(f"--axes: {exc}") from None
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise BagError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise BagError(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None
    header: list[str] | None = None
    sep: str | None = None
    idx: list[int] | None = None
    n_fields = 0
    t_list: list[int] = []
    vals: list[list[float]] = []
    lines: list[int] = []
    shift = TIME_UNITS[time_unit]
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if idx is None:
            sep = _guess_sep(line)
            fields = _split(line, sep)
            if header is None and not all(_is_number(x) for x in fields):
                header = fields
                continue
            n_fields = len(header) if header is not None else len(fields)
            idx = _columns(header, columns, n_fields, str(path))
        fields = _split(line, sep)
        where = f"{path}:{no}"
        if len(fields) != n_fields:
            raise BagError(f"{where}: {len(fields)} fields, expected {n_fields} (as "
                           f"{'the header' if header else 'the first line'}); the line: "
                           f"{raw.strip()[:80]!r}")
        try:
            stamp = Decimal(fields[idx[0]]).scaleb(shift)
            if not stamp.is_finite():
                raise InvalidOperation
            t_list.append(int(stamp.to_integral_value()))
        except InvalidOperation:
            raise BagError(f"{where}: time {fields[idx[0]]!r} is not a number") from None
        row = []
        for role, i in zip(ROLES[1:], idx[1:], strict=True):
            try:
                v = float(fields[i])
            except ValueError:
                raise BagError(f"{where}: {role} {fields[i]!r} is not a number") from None
            if not math.isfinite(v):
                raise BagError(f"{where}: {role} is {fields[i]!r}; samples must be finite")
            row.append(v)
        if t_list[-1] < 0:
            raise BagError(f"{where}: time {fields[idx[0]]!r} is negative; ROS stamps start "
                           "at 0")
        if len(t_list) > 1 and t_list[-1] <= t_list[-2]:
            what = "repeats" if t_list[-1] == t_list[-2] else "goes back from"
            raise BagError(f"{where}: time {fields[idx[0]]!r} {what} the previous line's; the "
                           "stamps must increase")
        vals.append(row)
        lines.append(no)
    if len(t_list) < 2:
        raise BagError(f"{path}: {len(t_list)} sample line(s); a log needs two at least")
    if t_list[-1] >= 2**31 * 10**9:
        raise BagError(f"{path}:{lines[-1]}: time beyond the range of a ROS stamp (2^31 s)")
    t_ns = np.array(t_list, dtype=np.int64)
    v = np.array(vals, dtype=float)
    w, f = v[:, 0:3] * k_gyro, v[:, 3:6] * k_acc
    if kind == "increment":
        dt = np.diff(t_ns) * 1e-9
        h = np.concatenate([dt[:1], dt])  # the first line: the interval that follows it
        w, f = w / h[:, None], f / h[:, None]
    w = w @ C_sd.T
    f = f @ C_sd.T
    assert header is not None or columns is not None
    names = tuple((header[i] if header is not None else str(i + 1)) for i in idx or [])
    return ImuLog(t_ns, np.ascontiguousarray(w), np.ascontiguousarray(f), names,
                  np.array(lines, dtype=np.int64))


def write_imu_bag(out: str | Path, log: ImuLog, *, topic: str = "/imu/data",
                  frame_id: str = "imu_link", custom: dict[str, str] | None = None) -> Path:
    """Write the samples as a bag (``sensor_msgs/Imu``, log times = stamps), all or nothing.

    Raises
    ------
    BagError
        If ``out`` exists or cannot be written.
    """
    from rins_nav.bag import typestore as types
    from rins_nav.bag.writer import BagWriter
    from rins_sim.wire import cdr

    out = Path(out)
    if out.exists():
        raise BagError(f"--out {out}: exists already; a bag is never overwritten")
    store = types.typestore()
    g = store.types
    imu = g["sensor_msgs/msg/Imu"](
        header=g["std_msgs/msg/Header"](stamp=g["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                        frame_id=frame_id),
        orientation=g["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.array([-1.0] + [0.0] * 8),
        angular_velocity=g["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=g["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        linear_acceleration_covariance=np.zeros(9))
    template = bytes(store.serialize_cdr(imu, "sensor_msgs/msg/Imu"))
    layout = cdr.layout_of(store, "sensor_msgs/msg/Imu", template)
    t = log.t_ns
    cols = {"header.stamp.sec": t // 1_000_000_000, "header.stamp.nanosec": t % 1_000_000_000}
    for i, c in enumerate("xyz"):
        cols[f"angular_velocity.{c}"] = log.omega_s[:, i]
        cols[f"linear_acceleration.{c}"] = log.f_s[:, i]
    rows = cdr.encode(layout, template, cols)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise BagError(f"--out {out}: cannot write there: {exc.strerror or exc}") from None
    staged = tmp / out.name
    try:
        with BagWriter(staged, custom_data=custom) as w:
            w.add_topic(topic, "sensor_msgs/msg/Imu")
            w.write_many(topic, t.tolist(), (r.tobytes() for r in rows))
        staged.rename(out)
    except OSError as exc:
        raise BagError(f"--out {out}: cannot write the bag: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out
