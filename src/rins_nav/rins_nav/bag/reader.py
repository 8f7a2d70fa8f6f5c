"""Reading rins bags: validation, topics, raw messages, and fast columnar decoding.

:func:`open_bag` checks a bag directory (metadata.yaml, storage files, types) and returns a
:class:`Bag`; every problem is a :class:`rins_sim.errors.BagError` that names the file or
topic and what was expected. :meth:`Bag.columns` decodes a whole topic into numpy arrays
with :mod:`rins_sim.wire.cdr` (bit-exact, about a hundred times faster than decoding message
by message); :func:`read_streams` gives the three streams the navigation runs on: IMU
samples, encoder readings and truth.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from numpy.typing import NDArray

from rins_nav.bag import fastmcap, integrity
from rins_nav.bag import typestore as types
from rins_nav.bag.fastmcap import TopicData
from rins_nav.bag.writer import SCENARIO_FILE, SCENARIO_KEY
from rins_sim.errors import BagError
from rins_sim.wire import cdr

if TYPE_CHECKING:
    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

    from rins_sim.world.scenario import Scenario

#: Topics of the simulated world, relative to a stack's namespace, and their types (what
#: replay needs). A single-stack run uses the root namespace (``/imu/data``), ``rins run``
#: one stack per mode (``/cins/imu/data``, ``/rins/imu/data``).
IMU_TOPIC = "imu/data"
ENCODER_TOPIC = "encoder"
TRUTH_TOPIC = "truth"
STREAM_TYPES: dict[str, str] = {
    IMU_TOPIC: "sensor_msgs/msg/Imu",
    ENCODER_TOPIC: "rins_msgs/msg/EncoderReading",
    TRUTH_TOPIC: "rins_msgs/msg/NavState",
}


def topic_in(namespace: str, name: str) -> str:
    """Full name of a stack topic: ``topic_in("/rins", "imu/data") == "/rins/imu/data"``."""
    ns = namespace.strip("/")
    return f"/{ns}/{name}" if ns else f"/{name}"

Int64Array = NDArray[np.int64]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag.

    Attributes
    ----------
    name : str
    msgtype : str
        ``pkg/msg/Type``.
    count : int
        Messages, from the metadata.
    known : bool
        The type can be decoded: installed, or defined by the definition stored in the bag.
    definition : str
        The complete definition stored in the bag (empty when there is none).
    """

    name: str
    msgtype: str
    count: int
    known: bool
    definition: str


@dataclass(frozen=True)
class ImuColumns:
    """The IMU stream of a bag (``sensor_msgs/Imu`` in the sensor frame S).

    Attributes
    ----------
    t_ns : ndarray of int64, shape (n,)
        Header stamps [ns].
    omega_is_s : ndarray, shape (n, 3)
        ``angular_velocity`` [rad/s].
    f_s : ndarray, shape (n, 3)
        ``linear_acceleration`` (specific force) [m/s^2].
    frame_id : str
        ``header.frame_id`` of the first message.
    log_ns : ndarray of int64, shape (n,), or None
        Log (receive) times [ns]: the order a subscriber got the messages in.
    """

    t_ns: Int64Array
    omega_is_s: FloatArray
    f_s: FloatArray
    frame_id: str
    log_ns: Int64Array | None = None


@dataclass(frozen=True)
class EncoderColumns:
    """The encoder stream of a bag (``rins_msgs/EncoderReading``).

    Attributes
    ----------
    t_ns : ndarray of int64, shape (m,)
        Header stamps [ns].
    angles_rad, rates_rps : ndarray, shape (m, n_axes)
        Axis angles [rad] and rates [rad/s], outer to inner.
    axis_names : tuple of str
        ``axes[i].name`` of the first message.
    axis_units : ndarray, shape (n_axes, 3)
        ``axes[i].axis`` of the first message.
    resolution_rad : float
        ``resolution`` of the first message.
    log_ns : ndarray of int64, shape (m,), or None
        Log (receive) times [ns].
    """

    t_ns: Int64Array
    angles_rad: FloatArray
    rates_rps: FloatArray
    axis_names: tuple[str, ...]
    axis_units: FloatArray
    resolution_rad: float
    log_ns: Int64Array | None = None


@dataclass(frozen=True)
class JointStateColumns:
    """A ``sensor_msgs/JointState`` topic, message by message (names may differ).

    Attributes
    ----------
    t_ns, log_ns : ndarray of int64, shape (m,)
        Header stamps and log times [ns].
    names : list of tuple of str
        ``name`` of each message.
    positions, velocities : list of list of float
        ``position`` [rad] and ``velocity`` [rad/s] of each message (velocities may be
        empty).
    """

    t_ns: Int64Array
    log_ns: Int64Array
    names: list[tuple[str, ...]]
    positions: list[list[float]]
    velocities: list[list[float]]


@dataclass(frozen=True)
class FixColumns:
    """A ``sensor_msgs/NavSatFix`` topic.

    Attributes
    ----------
    t_ns, log_ns : ndarray of int64, shape (m,)
    status : ndarray of int8, shape (m,)
        ``status.status`` (``STATUS_FIX`` = 0 and better are fixes).
    lat_rad, lon_rad, h_m : ndarray, shape (m,)
        WGS-84 latitude, longitude and ellipsoidal height (``altitude``).
    """

    t_ns: Int64Array
    log_ns: Int64Array
    status: NDArray[np.int8]
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray


@dataclass(frozen=True)
class PoseColumns:
    """A pose topic of a bag (``nav_msgs/Odometry`` or ``geometry_msgs/PoseStamped``).

    Attributes
    ----------
    t_ns : ndarray of int64, shape (m,)
        ``header.stamp``.
    p : ndarray, shape (m, 3)
        Position in the header's frame [m].
    q_xyzw : ndarray, shape (m, 4)
        Orientation, ROS field order x, y, z, w.
    v_child : ndarray, shape (m, 3), or None
        ``twist.twist.linear`` of an Odometry, in its ``child_frame_id`` (REP 105: the body)
        [m/s]; None for a PoseStamped.
    """

    t_ns: Int64Array
    p: FloatArray
    q_xyzw: FloatArray
    v_child: FloatArray | None = None


@dataclass(frozen=True)
class TruthColumns:
    """The truth stream of a bag (``rins_msgs/NavState``, mode TRUTH).

    Attributes
    ----------
    t_ns : ndarray of int64, shape (m,)
    q_xyzw : ndarray, shape (m, 4)
        ``orientation`` (body to NED), ROS field order x, y, z, w.
    rpy : ndarray, shape (m, 3)
    v_ned : ndarray, shape (m, 3)
    lat_rad, lon_rad, h_m : ndarray, shape (m,)
    imu_samples : ndarray of uint64, shape (m,)
    """

    t_ns: Int64Array
    q_xyzw: FloatArray
    rpy: FloatArray
    v_ned: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    imu_samples: NDArray[np.uint64]


@dataclass(frozen=True)
class BagStreams:
    """What the navigation needs from a bag.

    Attributes
    ----------
    imu : ImuColumns
    encoder : EncoderColumns
    truth : TruthColumns or None
        None when the bag has no truth topic.
    scenario_yaml : str or None
        The scenario stored with the bag.
    """

    imu: ImuColumns
    encoder: EncoderColumns
    truth: TruthColumns | None
    scenario_yaml: str | None


def _reader_error(path: Path, exc: BaseException) -> BagError:
    text = str(exc).strip() or type(exc).__name__
    return BagError(f"{path}: cannot read the bag: {text}")


@dataclass
class Bag:
    """An opened, validated bag. Use :func:`open_bag`; close with :meth:`close` or ``with``.

    Attributes
    ----------
    path : Path
        The bag directory.
    topics : dict of str to TopicInfo
        Topics in metadata order.
    start_ns, end_ns : int
        First and last log time [ns] (0, 0 for an empty bag).
    message_count : int
    storage : str
        Storage identifier (``mcap``).
    version : int
        rosbag2 metadata version.
    files : list of Path
        Storage files.
    custom_data : dict of str to str
        metadata.yaml's custom_data.
    """

    path: Path
    topics: dict[str, TopicInfo]
    start_ns: int
    end_ns: int
    message_count: int
    storage: str
    version: int
    files: list[Path]
    custom_data: dict[str, str]
    _compression_mode: str = field(repr=False)
    _reader: Any = field(repr=False)
    _store: Typestore = field(repr=False)
    #: Check chunk CRCs when reading (false only to measure what verification costs).
    verify: bool = field(default=True, repr=False)
    #: What was verified of each storage file (:class:`rins_nav.bag.integrity.FileCheck`).
    checks: dict[str, integrity.FileCheck] = field(default_factory=dict, repr=False)

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the storage files."""
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message [s]."""
        return (self.end_ns - self.start_ns) * 1e-9

    @property
    def typestore(self) -> Typestore:
        """Typestore that knows every known type of the bag."""
        return self._store

    # --- the scenario ----------------------------------------------------------------

    @property
    def scenario_yaml(self) -> str | None:
        """The scenario stored with the bag: metadata custom_data, else ``scenario.yaml``."""
        text = self.custom_data.get(SCENARIO_KEY)
        if text:
            return text
        beside = self.path / SCENARIO_FILE
        if beside.is_file():
            return read_text(beside)
        return None

    @property
    def scenario_source(self) -> str | None:
        """Where :attr:`scenario_yaml` comes from (for messages), or None."""
        if self.custom_data.get(SCENARIO_KEY):
            where = f"metadata.yaml custom_data[{SCENARIO_KEY!r}]"
            if (self.path / SCENARIO_FILE).is_file():
                where += f" and {SCENARIO_FILE}"
            return where
        if (self.path / SCENARIO_FILE).is_file():
            return SCENARIO_FILE
        return None

    def scenario(self, overrides: Sequence[str] = (), namespace: str = "") -> Scenario:
        """The stored scenario of a stack, validated, with ``section.name=value`` overrides.

        Parameters
        ----------
        overrides : sequence of str
        namespace : str
            The stack (``"/cins"``); node keys of other namespaces in the stored file are
            ignored. ``""`` keeps every key.

        Raises
        ------
        BagError
            If the bag has no scenario.
        ConfigError
            If the stored scenario or an override is invalid.
        """
        from rins_sim.world.scenario import load_scenario, scenario_from_text

        text = self.scenario_yaml
        if text is None:
            raise BagError(f"{self.path}: no scenario stored with the bag (neither "
                           f"{SCENARIO_FILE} nor metadata custom_data[{SCENARIO_KEY!r}]); "
                           "pass the scenario file with --params")
        ns = namespace.strip("/") or None
        beside = self.path / SCENARIO_FILE
        if beside.is_file() and read_text(beside) == text:
            return load_scenario(beside, overrides, namespace=ns)
        # the loader's own parser types the values the way rcl types them
        return scenario_from_text(text, f"{self.path} (stored scenario)", overrides, ns)

    # --- messages ----------------------------------------------------------------------

    def require(self, topic: str, msgtype: str | None = None) -> TopicInfo:
        """Check that a topic is present (with a type) and decodable.

        Raises
        ------
        BagError
            Naming the topic and what was expected.
        """
        info = self.topics.get(topic)
        if info is None:
            have = ", ".join(self.topics) or "no topics"
            raise BagError(f"{self.path}: topic {topic} is missing"
                           + (f" (expected {msgtype})" if msgtype else "")
                           + f"; the bag has {have}")
        if msgtype is not None and info.msgtype != msgtype:
            raise BagError(f"{self.path}: topic {topic} has type {info.msgtype}, "
                           f"expected {msgtype}")
        if not info.known:
            raise BagError(f"{self.path}: topic {topic} has an unknown message type "
                           f"{info.msgtype}: it is not installed and the bag stores no "
                           "usable definition of it")
        if info.count == 0:
            raise BagError(f"{self.path}: topic {topic} has no messages")
        return info

    def offered_qos(self, topic: str) -> tuple[list[Any], str]:
        """The offered QoS profiles stored for a topic and its type hash (``""``: none)."""
        for c in self._reader.connections:
            if c.topic == topic:
                return list(getattr(c.ext, "offered_qos_profiles", []) or []), c.digest or ""
        raise BagError(f"{self.path}: topic {topic} is missing")

    def _connections(self, topics: Sequence[str]) -> list[Connection]:
        return [c for c in self._reader.connections if c.topic in topics]

    def messages(self, topics: Sequence[str] | None = None
                 ) -> Iterator[tuple[str, int, bytes]]:
        """Serialized messages in log-time order: ``(topic, log_time_ns, cdr_bytes)``.

        Raises
        ------
        BagError
            If the storage is damaged.
        """
        conns = self._connections(list(self.topics) if topics is None else topics)
        if not conns:  # rosbags reads every topic when given no connection
            return
        try:
            for conn, t_ns, data in self._reader.messages(connections=conns):
                yield conn.topic, t_ns, data
        except BagError:
            raise
        except Exception as exc:  # noqa: BLE001  (any decoding failure is a damaged file)
            raise _reader_error(self.path, exc) from None

    def topic_data(self, topics: Sequence[str]) -> dict[str, TopicData]:
        """Every message of some topics (log times and CDR bytes), read in one pass.

        MCAP storage is read through its message indexes (:mod:`rins_nav.bag.fastmcap`),
        other storage (or an unindexed file) message by message.

        Raises
        ------
        BagError
            If a topic is missing, or the storage is damaged or disagrees with the metadata.
        """
        for topic in topics:
            self.require(topic)
        got = None
        if self.storage == "mcap" and self._compression_mode in ("", "none") and all(
                f.suffix == ".mcap" for f in self.files):
            got = fastmcap.read_topics(self.files, list(topics), verify=self.verify)
        if got is None:
            times: dict[str, list[int]] = {t: [] for t in topics}
            datas: dict[str, list[bytes]] = {t: [] for t in topics}
            for topic, t_ns, data in self.messages(list(topics)):
                times[topic].append(t_ns)
                datas[topic].append(bytes(data))
            got = {t: fastmcap.TopicData(np.asarray(times[t], dtype=np.int64), None, datas[t])
                   for t in topics}
        for topic, data in got.items():
            info = self.topics[topic]
            if len(data) != info.count:
                raise BagError(f"{self.path}: topic {topic}: metadata.yaml counts {info.count} "
                               f"messages, the storage holds {len(data)} (damaged or edited "
                               "bag)")
        return got

    def raw(self, topic: str) -> tuple[Int64Array, list[bytes]]:
        """All messages of one topic: log times [ns] and CDR bytes.

        Raises
        ------
        BagError
            If the topic is missing or the storage is damaged.
        """
        data = self.topic_data([topic])[topic]
        return data.log_time_ns, data.as_bytes()

    def deserialize(self, topic: str, data: bytes | memoryview) -> Any:
        """Decode one message of a topic (rosbags message object).

        Raises
        ------
        BagError
            If the bytes are not a message of the topic's type.
        """
        msgtype = self.require(topic).msgtype
        try:
            return self._store.deserialize_cdr(data, msgtype)
        except Exception as exc:  # noqa: BLE001
            # Fast CDR (rclpy, every ROS 2 publisher here) aligns an empty sequence of
            # doubles to 8 bytes even when it ends the message (sensor_msgs/JointState without
            # effort), which rosbags counts as extra bytes: accept up to 7 trailing pad bytes.
            for cut in range(1, min(8, len(data) - 4)):
                try:
                    return self._store.deserialize_cdr(data[:-cut], msgtype)
                except Exception:  # noqa: BLE001, S112
                    continue
            raise BagError(f"{self.path}: topic {topic}: a message does not decode as "
                           f"{msgtype}: {exc}") from None

    def columns(self, topic: str, paths: Sequence[str], msgtype: str | None = None
                ) -> tuple[dict[str, np.ndarray], Any]:
        """Decode fields of every message of a topic as arrays.

        Parameters
        ----------
        topic : str
        paths : sequence of str
            Field paths (:mod:`rins_sim.wire.cdr`), e.g. ``angular_velocity.x``.
        msgtype : str, optional
            Required type of the topic.

        Returns
        -------
        columns : dict of str to ndarray
            Each path's values in message order, plus ``"log_time_ns"``.
        first : object
            The first message, fully decoded (for strings and other constant fields).

        Raises
        ------
        BagError
            If the topic is missing, of another type, empty, or a message does not decode.
        """
        info = self.require(topic, msgtype)
        return self.decode(topic, self.topic_data([topic])[topic], paths, info.msgtype)

    def decode(self, topic: str, data: TopicData, paths: Sequence[str], msgtype: str
               ) -> tuple[dict[str, np.ndarray], Any]:
        """:meth:`columns` of messages already read (:meth:`topic_data`).

        Raises
        ------
        BagError
            If a message does not decode.
        """
        first = self.deserialize(topic, _first(data))
        try:
            out = decode_messages(self._store, msgtype, data, list(paths))
        except (cdr.LayoutError, KeyError) as exc:
            raise BagError(f"{self.path}: topic {topic} ({msgtype}): cannot decode: "
                           f"{exc}") from None
        out["log_time_ns"] = data.log_time_ns
        return out, first


def _first(data: TopicData) -> bytes:
    if data.blob is not None:
        return data.blob[0].tobytes()
    assert data.datas is not None
    return data.datas[0]


def decode_messages(store: Typestore, msgtype: str,
                    datas: Sequence[bytes | memoryview] | TopicData, paths: list[str]
                    ) -> dict[str, np.ndarray]:
    """Decode fields of many serialized messages of one type into arrays.

    Messages are grouped by layout (normally a single group) and each group is decoded
    as columns; messages of one size read as a byte array (:class:`TopicData` with a
    ``blob``) are decoded without a Python step per message.

    Raises
    ------
    LayoutError
        If a message does not fit the type.
    KeyError
        If a path is not a primitive field of some message (e.g. ``axes[1].angle`` where
        a message has one axis).
    """
    if isinstance(datas, TopicData):
        if datas.blob is not None and datas.blob.shape[0]:
            blob = datas.blob
            layout = cdr.layout_of(store, msgtype, blob[0].tobytes())
            if layout.size == blob.shape[1] and bool(np.all(layout.matching_rows(blob))):
                missing = [p for p in paths if p not in layout.fields]
                if missing:
                    raise KeyError(f"message 0 has no field {missing[0]}")
                return cdr.decode(layout, blob, paths)
        datas = datas.as_bytes()
    n = len(datas)
    sizes = np.fromiter(map(len, datas), dtype=np.int64, count=n)
    out: dict[str, np.ndarray] = {}
    todo = np.arange(n)
    while todo.size:
        layout = cdr.layout_of(store, msgtype, datas[int(todo[0])])
        same = todo[sizes[todo] == layout.size]
        blob = cdr.stack([datas[int(i)] for i in same], layout.size)
        ok = layout.matching_rows(blob)
        if not ok[0]:  # pragma: no cover - the first row is the layout's own message
            raise cdr.LayoutError("layout does not match its own message")
        idx = same[ok]
        missing = [p for p in paths if p not in layout.fields]
        if missing:
            raise KeyError(f"message {int(todo[0])} has no field {missing[0]}")
        cols = cdr.decode(layout, blob[ok], paths)
        for p in paths:
            col = cols[p]
            if p not in out:
                out[p] = np.empty((n, *col.shape[1:]), dtype=col.dtype)
            elif out[p].shape[1:] != col.shape[1:]:
                raise KeyError(f"field {p} changes shape between messages")
            out[p][idx] = col
        done = np.zeros(n, dtype=bool)
        done[idx] = True
        todo = todo[~done[todo]]
    return out


def open_bag(path: str | Path, *, verify: bool = True, verify_chunks: bool = False) -> Bag:
    """Open and check a bag directory.

    Parameters
    ----------
    path : str or Path
        The bag directory (the one holding ``metadata.yaml``); a path to its ``.mcap`` or
        ``metadata.yaml`` is accepted too.
    verify : bool
        Check each MCAP file's summary and data-section CRCs now, and each chunk's CRC when
        it is read (default). False only to measure what verification costs.
    verify_chunks : bool
        Also decode every chunk now and check its CRC (``rins bag info``).

    Returns
    -------
    Bag

    Raises
    ------
    BagError
        If the directory, ``metadata.yaml`` or a storage file is missing or damaged (a
        truncated MCAP or a CRC mismatch included), metadata.yaml or ``scenario.yaml``
        disagrees with the metadata stored in the MCAP, or a topic's type differs from the
        installed one.
    """
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if path.is_file() and (path.suffix == ".mcap" or path.name == "metadata.yaml"):
        path = path.parent
    if not path.exists():
        raise BagError(f"{path}: no such bag directory")
    if not path.is_dir():
        raise BagError(f"{path}: not a bag directory (a rosbag2 bag is a directory with "
                       "metadata.yaml and the .mcap file)")
    if not (path / "metadata.yaml").is_file():
        mcaps = sorted(p.name for p in path.glob("*.mcap"))
        hint = f" (it holds {', '.join(mcaps)}, but no metadata)" if mcaps else ""
        raise BagError(f"{path / 'metadata.yaml'}: missing; not a rosbag2 bag{hint}")
    info = _load_metadata(path)
    checks: dict[str, integrity.FileCheck] = {}
    for name in info.get("relative_file_paths") or []:
        storage = path / Path(str(name)).name
        if not storage.is_file():
            raise BagError(f"{storage}: missing; metadata.yaml names it as a storage file "
                           "of the bag")
        if storage.suffix == ".mcap":
            _check_mcap(storage)
            if verify:
                checks[storage.name] = verify_mcap(storage, chunks=verify_chunks)
                _check_metadata_copy(path, storage, info)
    _check_scenario_copies(path, info)
    reader = Reader(path)
    try:
        reader.open()
    except Exception as exc:  # noqa: BLE001  (ReaderError, and decoding errors of damage)
        raise _explain_open_error(path, exc) from None

    try:
        base = types.typestore()
        store = get_typestore(Stores.ROS2_JAZZY)
        store.register({k: v for k, v in base.fielddefs.items() if k not in store.fielddefs})
        topics: dict[str, TopicInfo] = {}
        counts = {x["topic_metadata"]["name"]: int(x["message_count"])
                  for x in info["topics_with_message_count"]}
        for conn in reader.connections:
            definition = conn.msgdef.data if conn.msgdef.format == MessageDefinitionFormat.MSG \
                else ""
            known = conn.msgtype in store.fielddefs
            if known and conn.digest:
                ours = store.hash_rihs01(conn.msgtype)
                if conn.digest != ours:
                    raise BagError(
                        f"{path}: topic {conn.topic}: type {conn.msgtype} was recorded with "
                        f"another definition (hash {conn.digest}, installed {ours})")
            if not known and definition:
                try:
                    types.register_definition(store, conn.msgtype, definition)
                    known = conn.msgtype in store.fielddefs
                except BagError:
                    known = False
            topics[conn.topic] = TopicInfo(conn.topic, conn.msgtype,
                                           counts.get(conn.topic, conn.msgcount), known,
                                           definition)
        count = int(reader.message_count)
        start = int(reader.start_time) if count else 0
        end = int(reader.end_time) - 1 if count else 0
        files = [path / Path(p).name for p in info.get("relative_file_paths", [])]
        custom = {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
        return Bag(path=path, topics=topics, start_ns=start, end_ns=end, message_count=count,
                   storage=str(info.get("storage_identifier", "")),
                   version=int(info.get("version", 0)), files=files, custom_data=custom,
                   _compression_mode=str(info.get("compression_mode") or ""),
                   _reader=reader, _store=store, verify=verify, checks=checks)
    except BaseException:
        reader.close()
        raise


#: Magic bytes at the start and the end of an MCAP file.
MCAP_MAGIC = b"\x89MCAP0\r\n"


def read_text(path: Path) -> str:
    """A bag's text file (metadata.yaml, scenario.yaml), as UTF-8.

    Raises
    ------
    BagError
        If it cannot be read or is not UTF-8 (naming the byte offset).
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise BagError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BagError(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset "
                       f"{exc.start} ({exc.reason}); damaged or not written by a bag "
                       "writer") from None


def verify_mcap(storage: Path, chunks: bool = False) -> integrity.FileCheck:
    """Check an MCAP file's CRCs (summary, data section, and every chunk if ``chunks``).

    Raises
    ------
    BagError
        Naming the file, and the chunk (number, byte offset, topics) when one is damaged.
    """
    import mmap

    def listed() -> dict[int, list[str]]:
        with storage.open("rb") as f:
            summary = fastmcap.summary_of(storage, f)
        if summary is None:
            return {}
        names = {cid: ch.topic for cid, ch in summary.channels.items()}
        return {ci.chunk_start_offset: [names.get(c, f"channel {c}")
                                        for c in ci.message_index_offsets]
                for ci in summary.chunk_indexes}

    def locate() -> None:
        # Every chunk is intact: check the message indexes against their chunks.
        with storage.open("rb") as f:
            summary = fastmcap.summary_of(storage, f)
        if summary is not None:
            fastmcap.read_topics([storage], sorted({c.topic for c in summary.channels.values()}))

    with storage.open("rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        return integrity.check_file(storage, mm, listed, decode_chunks=chunks, locate=locate)


#: Entries of metadata.yaml compared with the copy the MCAP file stores.
_METADATA_COMPARED = ("version", "storage_identifier", "relative_file_paths", "message_count",
                      "compression_format", "compression_mode", "custom_data")


def _metadata_view(info: dict[str, Any]) -> dict[str, Any]:
    out = {k: info.get(k) for k in _METADATA_COMPARED}
    out["custom_data"] = {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
    for key, sub in (("duration", "nanoseconds"), ("starting_time", "nanoseconds_since_epoch")):
        value = info.get(key)
        out[key] = value.get(sub) if isinstance(value, dict) else value
    topics = []
    for x in info.get("topics_with_message_count") or []:
        meta = x.get("topic_metadata", {}) if isinstance(x, dict) else {}
        topics.append((meta.get("name"), meta.get("type"), x.get("message_count")))
    out["topics"] = sorted(topics, key=repr)
    return out


def _check_metadata_copy(path: Path, storage: Path, info: dict[str, Any]) -> None:
    """Refuse a metadata.yaml that disagrees with the ``rosbag2`` metadata in the MCAP.

    :class:`rins_nav.bag.writer.BagWriter` stores the bag's metadata in the MCAP file too,
    where the data-section CRC covers it. Files of other writers (rosbag2 stores a copy
    written at another moment) are not compared.
    """
    from mcap.reader import make_reader

    from rins_nav.bag.writer import LIBRARY

    with storage.open("rb") as f:
        try:
            mcap_reader = make_reader(f)
            if mcap_reader.get_header().library != LIBRARY:
                return
            stored = [m for m in mcap_reader.iter_metadata() if m.name == "rosbag2"]
        except Exception:  # noqa: BLE001  (an unindexed or foreign file: nothing to compare)
            return
    if not stored or "serialized_metadata" not in stored[0].metadata:
        return
    try:
        copy = yaml.safe_load(stored[0].metadata["serialized_metadata"])
    except yaml.YAMLError:
        raise BagError(f"{storage}: the rosbag2 metadata stored in the MCAP is not YAML"
                       ) from None
    if not isinstance(copy, dict):
        return
    ours, theirs = _metadata_view(info), _metadata_view(copy)
    differ = [k for k in ours if ours[k] != theirs[k]]
    if differ:
        raise BagError(f"{path / 'metadata.yaml'}: {', '.join(differ)} differ from the "
                       f"metadata stored in {storage.name} (edited or damaged; "
                       "`rins bag recover` rewrites it from the MCAP)")


def _check_scenario_copies(path: Path, info: dict[str, Any]) -> None:
    """Refuse a ``scenario.yaml`` that differs from ``custom_data["rins.scenario"]``."""
    beside = path / SCENARIO_FILE
    stored = (info.get("custom_data") or {}).get(SCENARIO_KEY)
    if beside.is_file():
        text = read_text(beside)
        if stored and str(stored) != text:
            raise BagError(f"{beside}: differs from the scenario stored in metadata.yaml "
                           f"custom_data[{SCENARIO_KEY!r}] (edited or damaged)")


def _load_metadata(path: Path) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` of a bag's metadata.yaml, checked for the basics."""
    meta = path / "metadata.yaml"
    try:
        dct = yaml.safe_load(read_text(meta))
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        at = f" (line {where.line + 1})" if where is not None else ""
        raise BagError(f"{meta}: not valid YAML{at}; expected rosbag2 metadata") from None
    info = dct.get("rosbag2_bagfile_information") if isinstance(dct, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta}: no 'rosbag2_bagfile_information' mapping; not rosbag2 "
                       "metadata")
    for key in ("version", "storage_identifier", "relative_file_paths",
                "topics_with_message_count"):
        if key not in info:
            raise BagError(f"{meta}: rosbag2 metadata without {key!r}")
    return info


def _check_mcap(storage: Path) -> None:
    """Refuse an empty, foreign or truncated MCAP file with a message saying which."""
    size = storage.stat().st_size
    killed = ("; a recorder that was killed before closing the bag leaves such a file "
              "(`rins bag recover` keeps its complete chunks)")
    if size == 0:
        raise BagError(f"{storage}: truncated or damaged MCAP: the file is empty{killed}")
    with storage.open("rb") as f:
        head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            raise BagError(f"{storage}: not an MCAP file (it does not start with the MCAP "
                           "magic bytes)")
        f.seek(max(0, size - len(MCAP_MAGIC)))
        tail = f.read(len(MCAP_MAGIC))
    if size < 2 * len(MCAP_MAGIC) or tail != MCAP_MAGIC:
        raise BagError(f"{storage}: truncated or damaged MCAP: {size} bytes and no MCAP "
                       f"footer at the end{killed}")


def _explain_open_error(path: Path, exc: BaseException) -> BagError:
    text = str(exc).strip() or type(exc).__name__
    lowered = text.lower()
    files = sorted(path.glob("*.mcap"))
    if "missing" in lowered and "files" in lowered:
        return BagError(f"{path}: a storage file named in metadata.yaml is missing: {text}")
    damaged = ("magic", "footer", "summary", "truncat", "unpack", "index", "record", "eof")
    if any(w in lowered for w in damaged) or isinstance(exc, (EOFError, ValueError)):
        names = ", ".join(str(f) for f in files) or "the storage file"
        return BagError(f"{names}: truncated or damaged MCAP ({text}); a recorder that was "
                        "killed before closing the bag leaves such a file")
    return BagError(f"{path}: cannot open the bag: {text}")


# --- the navigation streams -------------------------------------------------------------

_IMU_PATHS = ["header.stamp.sec", "header.stamp.nanosec",
              "angular_velocity.x", "angular_velocity.y", "angular_velocity.z",
              "linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z"]
_TRUTH_PATHS = ["header.stamp.sec", "header.stamp.nanosec",
                "orientation.x", "orientation.y", "orientation.z", "orientation.w",
                "rpy.x", "rpy.y", "rpy.z",
                "velocity_ned.x", "velocity_ned.y", "velocity_ned.z",
                "latitude", "longitude", "height", "imu_samples"]


def _stamps(cols: dict[str, np.ndarray]) -> Int64Array:
    return (cols["header.stamp.sec"].astype(np.int64) * 1_000_000_000
            + cols["header.stamp.nanosec"].astype(np.int64))


def _vec(cols: dict[str, np.ndarray], prefix: str, names: str = "xyz") -> FloatArray:
    return np.stack([cols[f"{prefix}.{c}"] for c in names], axis=1)


def stack_namespaces(bag: Bag) -> list[str]:
    """Namespaces of the bag's stacks: those with an IMU topic (``""`` for the root)."""
    out = []
    for name in bag.topics:
        if name == "/" + IMU_TOPIC:
            out.append("")
        elif name.endswith("/" + IMU_TOPIC):
            out.append(name[: -len(IMU_TOPIC) - 1])
    return out


def choose_stacks(bag: Bag, wanted: list[str] | None) -> list[str]:
    """The stacks to replay: the requested namespaces, else every stack of the bag."""
    have = stack_namespaces(bag)
    if not have:
        raise BagError(f"{bag.path}: no IMU topic (imu/data in the root, /cins or /rins "
                       f"namespace); the bag has {', '.join(bag.topics) or 'no topics'}")
    if not wanted:
        return have
    out = []
    for ns in wanted:
        norm = "/" + ns.strip("/") if ns.strip("/") else ""
        if norm not in have:
            shown = ", ".join(repr(h or "/") for h in have)
            raise BagError(f"{bag.path}: no stack in namespace {ns!r} "
                           f"(topic {topic_in(norm, IMU_TOPIC)} missing); stacks: {shown}")
        out.append(norm)
    return out


def _columns(bag: Bag, topic: str, paths: list[str], msgtype: str,
             data: TopicData | None) -> tuple[dict[str, np.ndarray], Any]:
    bag.require(topic, msgtype)
    if data is None:
        data = bag.topic_data([topic])[topic]
    return bag.decode(topic, data, paths, msgtype)


def read_imu(bag: Bag, topic: str = "/" + IMU_TOPIC, data: TopicData | None = None
             ) -> ImuColumns:
    """The IMU stream of a bag (``data``: its messages, if already read).

    Raises
    ------
    BagError
        If the topic is missing, not ``sensor_msgs/msg/Imu``, or damaged.
    """
    cols, first = _columns(bag, topic, _IMU_PATHS, STREAM_TYPES[IMU_TOPIC], data)
    return ImuColumns(t_ns=_stamps(cols), omega_is_s=_vec(cols, "angular_velocity"),
                      f_s=_vec(cols, "linear_acceleration"), frame_id=first.header.frame_id,
                      log_ns=cols["log_time_ns"])


def read_encoder(bag: Bag, topic: str = "/" + ENCODER_TOPIC, data: TopicData | None = None
                 ) -> EncoderColumns:
    """The encoder stream of a bag (``data``: its messages, if already read).

    Raises
    ------
    BagError
        If the topic is missing, not ``rins_msgs/msg/EncoderReading``, damaged, or the
        number of axes changes between readings.
    """
    msgtype = STREAM_TYPES[ENCODER_TOPIC]
    info = bag.require(topic, msgtype)
    datas = bag.topic_data([topic])[topic] if data is None else data
    first = bag.deserialize(topic, _first(datas))
    n_axes = len(first.axes)
    if n_axes == 0:
        raise BagError(f"{bag.path}: topic {topic}: the first reading has no axes")
    paths = ["header.stamp.sec", "header.stamp.nanosec"]
    for i in range(n_axes):
        paths += [f"axes[{i}].angle", f"axes[{i}].rate"]
    try:
        cols = decode_messages(bag.typestore, info.msgtype, datas, paths)
    except (cdr.LayoutError, KeyError) as exc:
        raise BagError(f"{bag.path}: topic {topic}: readings differ in their axes ({exc}); "
                       f"expected {n_axes} axes in every reading") from None
    angles = np.stack([cols[f"axes[{i}].angle"] for i in range(n_axes)], axis=1)
    rates = np.stack([cols[f"axes[{i}].rate"] for i in range(n_axes)], axis=1)
    units = np.array([[a.axis.x, a.axis.y, a.axis.z] for a in first.axes], dtype=float)
    return EncoderColumns(t_ns=_stamps(cols), angles_rad=angles, rates_rps=rates,
                          axis_names=tuple(a.name for a in first.axes), axis_units=units,
                          resolution_rad=float(first.resolution), log_ns=datas.log_time_ns)


JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
FIX_TYPE = "sensor_msgs/msg/NavSatFix"


def read_joint_states(bag: Bag, topic: str) -> JointStateColumns:
    """A ``sensor_msgs/JointState`` topic, decoded message by message.

    Raises
    ------
    BagError
        If the topic is missing, of another type, empty, or damaged.
    """
    bag.require(topic, JOINT_STATE_TYPE)
    data = bag.topic_data([topic])[topic]
    t_ns = np.empty(len(data), dtype=np.int64)
    names: list[tuple[str, ...]] = []
    pos: list[list[float]] = []
    vel: list[list[float]] = []
    for i, raw in enumerate(data.as_bytes()):
        msg = bag.deserialize(topic, raw)
        t_ns[i] = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        names.append(tuple(msg.name))
        pos.append(np.asarray(msg.position, dtype=float).tolist())
        vel.append(np.asarray(msg.velocity, dtype=float).tolist())
    return JointStateColumns(t_ns=t_ns, log_ns=data.log_time_ns, names=names, positions=pos,
                             velocities=vel)


def read_fixes(bag: Bag, topic: str) -> FixColumns:
    """A ``sensor_msgs/NavSatFix`` topic.

    Raises
    ------
    BagError
        If the topic is missing, of another type, empty, or damaged.
    """
    paths = ["header.stamp.sec", "header.stamp.nanosec", "status.status", "latitude",
             "longitude", "altitude"]
    cols, _ = _columns(bag, topic, paths, FIX_TYPE, None)
    return FixColumns(t_ns=_stamps(cols), log_ns=cols["log_time_ns"],
                      status=cols["status.status"].astype(np.int8),
                      lat_rad=np.radians(cols["latitude"]), lon_rad=np.radians(cols["longitude"]),
                      h_m=np.asarray(cols["altitude"], dtype=float))


def topics_of_type(bag: Bag, *msgtypes: str) -> list[str]:
    """The bag's topics of some types, in metadata order."""
    return [t for t, info in bag.topics.items() if info.msgtype in msgtypes]


def read_truth(bag: Bag, topic: str = "/" + TRUTH_TOPIC, data: TopicData | None = None
               ) -> TruthColumns:
    """The truth stream of a bag (``data``: its messages, if already read).

    Raises
    ------
    BagError
        If the topic is missing, not ``rins_msgs/msg/NavState``, or damaged.
    """
    cols, _ = _columns(bag, topic, _TRUTH_PATHS, STREAM_TYPES[TRUTH_TOPIC], data)
    return TruthColumns(
        t_ns=_stamps(cols), q_xyzw=_vec(cols, "orientation", "xyzw"), rpy=_vec(cols, "rpy"),
        v_ned=_vec(cols, "velocity_ned"), lat_rad=cols["latitude"], lon_rad=cols["longitude"],
        h_m=cols["height"], imu_samples=cols["imu_samples"],
    )


#: Pose message types -> the path of their ``geometry_msgs/Pose``.
POSE_TYPES: dict[str, str] = {"nav_msgs/msg/Odometry": "pose.pose",
                              "geometry_msgs/msg/PoseStamped": "pose"}


def read_poses(bag: Bag, topic: str) -> PoseColumns:
    """The poses of a topic of one of :data:`POSE_TYPES`.

    Raises
    ------
    BagError
        If the topic is missing, of another type, empty, or damaged.
    """
    msgtype = bag.require(topic).msgtype
    pose = POSE_TYPES.get(msgtype)
    if pose is None:
        raise BagError(f"{bag.path}: topic {topic} is {msgtype}; poses are read from "
                       f"{' or '.join(POSE_TYPES)}")
    if not bag.topics[topic].count:
        raise BagError(f"{bag.path}: topic {topic} has no messages")
    paths = ["header.stamp.sec", "header.stamp.nanosec",
             *(f"{pose}.position.{c}" for c in "xyz"),
             *(f"{pose}.orientation.{c}" for c in "xyzw")]
    odom = msgtype == "nav_msgs/msg/Odometry"
    if odom:
        paths += [f"twist.twist.linear.{c}" for c in "xyz"]
    cols, _ = _columns(bag, topic, paths, msgtype, None)
    return PoseColumns(t_ns=_stamps(cols), p=_vec(cols, f"{pose}.position"),
                       q_xyzw=_vec(cols, f"{pose}.orientation", "xyzw"),
                       v_child=_vec(cols, "twist.twist.linear") if odom else None)


def read_streams(bag: Bag | str | Path, namespace: str = "", *, truth: bool = True
                 ) -> BagStreams:
    """The IMU, encoder and (optionally) truth streams of one stack, and the scenario.

    Parameters
    ----------
    bag : Bag, str or Path
        An opened bag or its directory.
    namespace : str
        The stack's namespace (``""``, ``"/cins"``, ``"/rins"``).
    truth : bool
        Read the truth topic too (required when true).

    Returns
    -------
    BagStreams

    Raises
    ------
    BagError
        If the bag cannot be read or a required topic is missing or has another type.
    """
    own = not isinstance(bag, Bag)
    b = open_bag(bag) if own else bag
    try:
        names = {name: topic_in(namespace, name) for name in STREAM_TYPES
                 if name != TRUTH_TOPIC or truth}
        for name, topic in names.items():
            b.require(topic, STREAM_TYPES[name])
        data = b.topic_data(list(names.values()))
        imu, enc = names[IMU_TOPIC], names[ENCODER_TOPIC]
        tru = names.get(TRUTH_TOPIC)
        return BagStreams(
            imu=read_imu(b, imu, data[imu]), encoder=read_encoder(b, enc, data[enc]),
            truth=read_truth(b, tru, data[tru]) if tru else None,
            scenario_yaml=b.scenario_yaml)
    finally:
        if own:
            b.close()
