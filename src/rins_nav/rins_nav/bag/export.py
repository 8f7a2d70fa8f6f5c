"""``rins bag export BAG --format csv|parquet --out DIR``: every topic as a table.

One file per topic, at the topic's path under ``DIR`` (``/rins/imu/data`` ->
``DIR/rins/imu/data.csv``), one row per message in log-time order, one column per primitive
field: ``log_time_ns`` first, then the fields by their path in the message
(``header.stamp.sec``, ``angular_velocity.x``, ``orientation_covariance[4]``,
``axes[1].angle``, ``status[0].values[2].key``). A sequence whose length changes from message
to message gets as many columns as its longest one, empty where a message is shorter.
Column names carry the unit where the type defines one: ``angular_velocity.x [rad/s]``
(:data:`UNITS`; the rins types are NED/FRD and SI, ``NavSatFix`` degrees).

CSV: a header line, floats written so that they read back to the same double (Python's
shortest round-trip form), strings quoted where needed, booleans ``true``/``false``.
Parquet (pyarrow): the same columns, typed (integers ``int64``, floats ``float64``,
strings, booleans), zstd-compressed, each field's unit also in its metadata (``unit``),
the topic and type in the file's metadata (``rins.topic``, ``rins.type``).

Messages are decoded with the bag's stored definitions (:meth:`rins_nav.bag.reader.Bag.
deserialize`), so a bag of any type the definitions describe exports; a message that does
not decode is an error naming the topic.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype

from rins_sim.errors import BagError

FORMATS = ("csv", "parquet")

#: Units per type: a path (indices written ``[]``) or a prefix ending in ``.`` -> unit.
#: ``*``: every type.
UNITS: dict[str, dict[str, str]] = {
    "*": {"header.stamp.sec": "s", "header.stamp.nanosec": "ns"},
    "sensor_msgs/msg/Imu": {
        "angular_velocity.": "rad/s", "angular_velocity_covariance[]": "rad^2/s^2",
        "linear_acceleration.": "m/s^2", "linear_acceleration_covariance[]": "m^2/s^4"},
    "rins_msgs/msg/EncoderReading": {"axes[].angle": "rad", "axes[].rate": "rad/s",
                                     "resolution": "rad"},
    "rins_msgs/msg/NavState": {"rpy.": "rad", "velocity_ned.": "m/s", "latitude": "rad",
                               "longitude": "rad", "height": "m"},
    "rins_msgs/msg/NavError": {"attitude_error_ned.": "rad", "velocity_error_ned.": "m/s",
                               "position_error_ned.": "m"},
    "nav_msgs/msg/Odometry": {"pose.pose.position.": "m", "twist.twist.linear.": "m/s",
                              "twist.twist.angular.": "rad/s"},
    "sensor_msgs/msg/NavSatFix": {"latitude": "deg", "longitude": "deg", "altitude": "m",
                                  "position_covariance[]": "m^2"},
    "sensor_msgs/msg/JointState": {"position[]": "rad", "velocity[]": "rad/s",
                                   "effort[]": "N m"},
    "rosgraph_msgs/msg/Clock": {"clock.sec": "s", "clock.nanosec": "ns"},
    "diagnostic_msgs/msg/DiagnosticArray": {},
}
_INDEX_RE = re.compile(r"\[\d+\]")


def unit_of(msgtype: str, path: str) -> str:
    """Unit of a field path of a type (``""``: none known or dimensionless)."""
    if path == "log_time_ns":
        return "ns"
    norm = _INDEX_RE.sub("[]", path)
    for table in (UNITS.get(msgtype, {}), UNITS["*"]):
        for key, unit in table.items():
            if norm == key or (key.endswith(".") and norm.startswith(key)):
                return unit
    return ""


def column_name(msgtype: str, path: str) -> str:
    """``path [unit]``, or ``path`` without a unit."""
    unit = unit_of(msgtype, path)
    return f"{path} [{unit}]" if unit else path


def flattener(store: Any, msgtype: str) -> Callable[[Any], dict[str, Any]]:
    """A function taking a decoded message to ``{field path: value}`` (primitives only)."""
    fielddefs = store.fielddefs

    def walk(obj: Any, typ: str, prefix: str, out: dict[str, Any]) -> None:
        for name, (kind, spec) in fielddefs[typ][1]:
            value = getattr(obj, name)
            path = prefix + name
            if kind == Nodetype.BASE:
                out[path] = value
            elif kind == Nodetype.NAME:
                walk(value, spec, path + ".", out)
            else:  # ARRAY or SEQUENCE
                (inner_kind, inner), _ = spec
                if inner_kind == Nodetype.BASE:
                    items = value.tolist() if isinstance(value, np.ndarray) else list(value)
                    for i, item in enumerate(items):
                        out[f"{path}[{i}]"] = item
                else:
                    for i, item in enumerate(value):
                        walk(item, inner, f"{path}[{i}].", out)

    def flat(msg: Any) -> dict[str, Any]:
        out: dict[str, Any] = {}
        walk(msg, msgtype, "", out)
        return out

    return flat


def topic_table(bag: Any, topic: str) -> tuple[list[str], dict[str, list[Any]]]:
    """The columns of one topic: ``(paths in order, path -> values, None where absent)``."""
    info = bag.require(topic)
    times, datas = bag.raw(topic)
    flat = flattener(bag.typestore, info.msgtype)
    rows = [flat(bag.deserialize(topic, d)) for d in datas]
    paths = ["log_time_ns", *dict.fromkeys(p for r in rows for p in r)]
    cols: dict[str, list[Any]] = {"log_time_ns": [int(t) for t in times]}
    for p in paths[1:]:
        cols[p] = [r.get(p) for r in rows]
    return paths, cols


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, bytes):
        return v.hex()
    return v


def write_csv(path: Path, msgtype: str, paths: list[str], cols: dict[str, list[Any]]) -> None:
    """One CSV file (module docstring)."""
    with path.open("w", encoding="utf-8", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow([column_name(msgtype, p) for p in paths])
        for row in zip(*(cols[p] for p in paths), strict=True):
            w.writerow([_csv_value(v) for v in row])


def write_parquet(path: Path, topic: str, msgtype: str, paths: list[str],
                  cols: dict[str, list[Any]]) -> None:
    """One Parquet file (module docstring)."""
    pa, pq = _pyarrow()
    fields, arrays = [], []
    for p in paths:
        arr = pa.array(cols[p])
        unit = unit_of(msgtype, p)
        fields.append(pa.field(column_name(msgtype, p), arr.type,
                               metadata={"unit": unit} if unit else None))
        arrays.append(arr)
    schema = pa.schema(fields, metadata={"rins.topic": topic, "rins.type": msgtype})
    pq.write_table(pa.Table.from_arrays(arrays, schema=schema), path, compression="zstd")


def _pyarrow() -> tuple[Any, Any]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise BagError("--format parquet needs pyarrow (in tools/requirements.lock; on a "
                       "native install: pip install pyarrow); --format csv needs "
                       "nothing") from None
    return pa, pq


def topic_file(out: Path, topic: str, fmt: str) -> Path:
    """``out/<topic path>.<fmt>``."""
    parts = [p for p in topic.split("/") if p]
    if not parts or any(p in (".", "..") for p in parts):
        raise BagError(f"topic {topic!r}: cannot be a file name")
    return out.joinpath(*parts[:-1], f"{parts[-1]}.{fmt}")


def export(bag_path: str | Path, out: str | Path, fmt: str = "csv",
           topics: Iterable[str] | None = None) -> dict[str, Path]:
    """Export topics of a bag; return ``topic -> file``.

    Raises
    ------
    BagError
        For a bad bag, an unknown topic, a message that does not decode, or a format whose
        library is missing.
    """
    from rins_nav.bag.reader import open_bag

    if fmt not in FORMATS:
        raise BagError(f"--format {fmt!r}: allowed {', '.join(FORMATS)}")
    if fmt == "parquet":
        _pyarrow()
    out = Path(out)
    written: dict[str, Path] = {}
    with open_bag(bag_path) as bag:
        names = list(topics) if topics else sorted(bag.topics)
        for topic in names:
            info = bag.require(topic)
            if not info.count:
                continue
            paths, cols = topic_table(bag, topic)
            target = topic_file(out, topic, fmt)
            target.parent.mkdir(parents=True, exist_ok=True)
            if fmt == "csv":
                write_csv(target, info.msgtype, paths, cols)
            else:
                write_parquet(target, topic, info.msgtype, paths, cols)
            written[topic] = target
    return written


