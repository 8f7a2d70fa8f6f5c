"""Writing rins bags: rosbag2 bags with MCAP storage, the scenario stored with them.

A rins bag is a rosbag2 bag directory that ``ros2 bag info`` / ``ros2 bag play`` of a
native ROS 2 Jazzy install and MCAP viewers read without the project installed::

    <bag>/metadata.yaml        rosbag2 metadata (version 8), custom_data["rins.scenario"]
    <bag>/<bag>.mcap           MCAP, profile ros2: one schema per type with the complete
                               ros2msg definition (nested types after "MSG:" lines), CDR
    <bag>/scenario.yaml        the scenario the run used (a ROS 2 parameter file)

Metadata version 8 is read by rosbag2 of Iron, Jazzy and later (Jazzy itself reads
versions up to 9). Message log times are the messages' header stamps (simulation time), so
that playing the bag reproduces the original timing.

Integrity: the MCAP is written by the ``mcap`` library (rosbags writes metadata.yaml and
the connections): every chunk carries the CRC-32 of its uncompressed records, the DataEnd
record the CRC of the whole data section, the footer the CRC of the summary, so a reader
finds any damaged byte (:mod:`rins_nav.bag.integrity`). The rosbag2 metadata is stored
in the MCAP too (a ``rosbag2`` metadata record, as rosbag2 does), so metadata.yaml can be
checked against it and rebuilt. With ``flush_period_s`` the open chunk is closed and
written to the operating system at least that often (as well as at 1 MiB), so a writer
killed mid-recording loses at most that much (``rins bag recover``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import (
    CompressionFormat,
    CompressionMode,
    StoragePlugin,
    Writer,
    WriterError,
)

from rins_nav.bag import typestore as types
from rins_sim.errors import BagError

if TYPE_CHECKING:
    from rosbags.interfaces import Connection

#: rosbag2 metadata version written.
METADATA_VERSION = 8
#: Key of the scenario YAML in metadata.yaml's custom_data.
SCENARIO_KEY = "rins.scenario"
#: Name of the scenario file beside the bag's storage file.
SCENARIO_FILE = "scenario.yaml"

#: Uncompressed size at which a chunk is closed [bytes] (rosbags and the mcap library).
CHUNK_SIZE = 1 << 20
#: Library string of the MCAP header.
LIBRARY = "rins (rosbags metadata, mcap records)"

#: QoS the rins sample streams are published with: reliable, volatile, keep all.
SAMPLE_QOS = Qos(
    history=QosHistory.KEEP_ALL,
    depth=0,
    reliability=QosReliability.RELIABLE,
    durability=QosDurability.VOLATILE,
    deadline=QosTime(0, 0),
    lifespan=QosTime(0, 0),
    liveliness=QosLiveliness.AUTOMATIC,
    liveliness_lease_duration=QosTime(0, 0),
    avoid_ros_namespace_conventions=False,
)


def stamp_ns(data: bytes | memoryview) -> int | None:
    """The stamp [ns] of a serialized message whose first field is a Header or a Time.

    Returns None when the message is too short or not little-endian CDR.
    """
    if len(data) < 12 or bytes(data[:2]) != b"\x00\x01":
        return None
    mv = memoryview(data)
    sec = int.from_bytes(mv[4:8], "little", signed=True)
    nanosec = int.from_bytes(mv[8:12], "little")
    return sec * 1_000_000_000 + nanosec


class _McapStorage:
    """rosbags' storage-writer protocol on the ``mcap`` library's writer, CRCs on.

    rosbags' own MCAP storage leaves every CRC zero (no damage can be found) and keeps up
    to a chunk in a Python buffer; this one writes the chunk, data-section and summary
    CRCs, and can :meth:`flush` a chunk on demand.
    """

    #: Uncompressed size at which a chunk closes [bytes] (set by :class:`BagWriter`).
    chunk_size = CHUNK_SIZE

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        from mcap.writer import CompressionType
        from mcap.writer import Writer as McapWriter

        self.path = path / f"{path.name}.mcap"
        self._file = self.path.open("xb")
        kind = CompressionType.ZSTD if compression == CompressionMode.STORAGE \
            else CompressionType.NONE
        self._mcap = McapWriter(self._file, chunk_size=self.chunk_size, compression=kind,
                                enable_crcs=True, enable_data_crcs=True)
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, int] = {}

    def add_msgtype(self, connection: Connection) -> None:
        from rosbags.interfaces import MessageDefinitionFormat

        fmt = "ros2msg" if connection.msgdef.format == MessageDefinitionFormat.MSG \
            else "ros2idl"
        self._schemas[connection.msgtype] = self._mcap.register_schema(
            connection.msgtype, fmt, connection.msgdef.data.encode())

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        self._channels[connection.id] = self._mcap.register_channel(
            connection.topic, connection.ext.serialization_format,  # type: ignore[union-attr]
            self._schemas[connection.msgtype],
            metadata={"offered_qos_profiles": offered_qos_profiles})

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        self._mcap.add_message(self._channels[connection.id], timestamp, bytes(data),
                               timestamp)

    def flush(self, sync: bool = False) -> None:
        """Close the open chunk (if it holds messages) and hand it to the OS (and disk)."""
        self._mcap.flush()
        if sync:
            os.fsync(self._file.fileno())

    def close(self, version: int, metadata: str) -> None:
        del version
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": metadata})
        self._mcap.finish()
        self._file.close()

    def abort(self) -> None:
        self._file.close()


class BagWriter:
    """A rins bag being written; use as a context manager.

    Parameters
    ----------
    path : str or Path
        Bag directory to create; must not exist.
    scenario_yaml : str, optional
        The scenario (parameter-file text) stored in ``scenario.yaml`` and in the metadata.
    custom_data : mapping of str to str, optional
        More ``custom_data`` entries for metadata.yaml.
    compress : bool
        zstd-compress the MCAP chunks (MCAP-internal: every MCAP reader, rosbag2's
        included, reads them; metadata.yaml says no bag-level compression).
    flush_period_s : float, optional
        Close the open chunk and write it to the file (``os.fsync`` included) when its
        first message is this old [s, wall clock], checked at each write and at
        :meth:`flush_due`; None: chunks close at ``chunk_size`` only.
    chunk_size : int
        Uncompressed size at which a chunk closes [bytes] (default 1 MiB).

    Raises
    ------
    BagError
        If the directory exists or cannot be created.

    Notes
    -----
    Leaving the ``with`` block closes the bag (index, metadata) even after an exception,
    so that what was written stays readable.
    """

    def __init__(self, path: str | Path, *, scenario_yaml: str | None = None,
                 custom_data: dict[str, str] | None = None, compress: bool = False,
                 flush_period_s: float | None = None, chunk_size: int = CHUNK_SIZE) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path}: exists already; a bag is never overwritten "
                           "(choose a new --out directory)")
        # rosbags writes metadata.yaml and the connections; the MCAP is _McapStorage's.
        storage = type("_Storage", (_McapStorage,), {"chunk_size": int(chunk_size)})
        self._writer = Writer(self.path, version=METADATA_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.STORAGE_PLUGINS = {StoragePlugin.MCAP: storage}
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        if scenario_yaml is not None:
            self._writer.set_custom_data(SCENARIO_KEY, scenario_yaml)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, value)
        self._scenario_yaml = scenario_yaml
        self._connections: dict[str, Connection] = {}
        self._open = False
        self.counts: dict[str, int] = {}
        self.flush_period_s = flush_period_s
        #: Monotonic time by which the open chunk must be flushed (inf: nothing pending).
        self._flush_at = float("inf")
        #: Chunks flushed on time (not by size) so far.
        self.timed_flushes = 0

    def open(self) -> BagWriter:
        """Create the bag directory and storage file.

        Raises
        ------
        BagError
            If the directory cannot be created.
        """
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer.open()
        except (OSError, WriterError) as exc:
            raise BagError(f"{self.path}: cannot create the bag: {exc}") from None
        self._open = True
        if self._scenario_yaml is not None:
            self._write_scenario()
        return self

    def _write_scenario(self) -> None:
        # Replaced whole (a writer killed meanwhile leaves the old file or the new one).
        tmp = self.path / f".{SCENARIO_FILE}.tmp"
        tmp.write_text(self._scenario_yaml or "", encoding="utf-8")
        tmp.replace(self.path / SCENARIO_FILE)

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def set_scenario(self, scenario_yaml: str) -> None:
        """Replace the stored scenario (``scenario.yaml`` and the metadata entry)."""
        self._scenario_yaml = scenario_yaml
        self._writer.set_custom_data(SCENARIO_KEY, scenario_yaml)
        if self._open:
            self._write_scenario()

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of the topics added so far."""
        return {t: c.msgtype for t, c in self._connections.items()}

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = (SAMPLE_QOS,),
                  msgdef: str | None = None, rihs01: str | None = None) -> None:
        """Add a topic, with the complete definition of its type.

        Parameters
        ----------
        topic : str
            Topic name, e.g. ``/imu/data``.
        msgtype : str
            ``pkg/msg/Type``.
        qos : sequence of Qos
            Offered QoS profiles stored for the topic (``ros2 bag play`` publishes with
            them); default reliable, volatile, keep all.
        msgdef, rihs01 : str, optional
            The complete ``ros2msg`` definition and type hash (a type this installation does
            not have: copied from another bag); default the installed type's.

        Raises
        ------
        BagError
            If the topic exists with another type, or the type is unknown.
        """
        if topic in self._connections:
            if self._connections[topic].msgtype != msgtype:
                raise BagError(f"{self.path}: topic {topic} added twice, as "
                               f"{self._connections[topic].msgtype} and {msgtype}")
            return
        if not self._open:
            self.open()
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef or types.message_definition(msgtype),
            rihs01=(rihs01 or "") if msgdef else types.type_hash(msgtype),
            offered_qos_profiles=list(qos))
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """Write one serialized (CDR) message.

        Parameters
        ----------
        topic : str
            An added topic.
        t_ns : int
            Log time [ns] (the header stamp, for rins streams).
        data : bytes
            The CDR bytes, encapsulation header included.

        Raises
        ------
        BagError
            If the topic was not added.
        """
        try:
            conn = self._connections[topic]
        except KeyError:
            raise BagError(f"{self.path}: topic {topic} was not added") from None
        self._writer.write(conn, int(t_ns), data)
        self.counts[topic] += 1
        if self.flush_period_s is not None:
            now = time.monotonic()
            if now >= self._flush_at:
                self.flush()
            elif self._flush_at == float("inf"):
                self._flush_at = now + self.flush_period_s

    def flush(self) -> None:
        """Close the open chunk and write it to disk (``fsync``), whatever its size."""
        storage = self._writer.storage
        if self._open and isinstance(storage, _McapStorage):
            storage.flush(sync=True)
            self.timed_flushes += 1
        self._flush_at = float("inf")

    def flush_due(self) -> None:
        """Flush if the open chunk's first message is older than ``flush_period_s``.

        Call it periodically (a recorder's spin loop) so that a quiet stream is flushed too.
        """
        if self._flush_at != float("inf") and time.monotonic() >= self._flush_at:
            self.flush()

    def write_many(self, topic: str, t_ns: Iterable[int], rows: Iterable[bytes | memoryview]
                   ) -> None:
        """Write many serialized messages of one topic (log times and bytes, in order)."""
        try:
            conn = self._connections[topic]
        except KeyError:
            raise BagError(f"{self.path}: topic {topic} was not added") from None
        write = self._writer.write
        n = 0
        for t, data in zip(t_ns, rows, strict=True):
            write(conn, int(t), data)
            n += 1
        self.counts[topic] += n

    def close(self) -> None:
        """Write the MCAP summary and metadata.yaml; idempotent."""
        if self._open:
            self._open = False
            self._writer.close()


def scenario_yaml_of(path: str | Path | None, overrides: Sequence[str] = ()) -> str:
    """The scenario text to store with a bag.

    Parameters
    ----------
    path : str or Path, optional
        Scenario file of the run; None for the defaults.
    overrides : sequence of str
        ``section.name=value`` items of the run.

    Returns
    -------
    str
        The file itself, verbatim (node keys of several namespaces, e.g. the ``/cins`` and
        ``/rins`` stacks of ``rins run``, are kept), after checking that it is a valid
        scenario; with overrides (or without a file), the complete resolved scenario as
        :func:`rins_sim.world.scenario.scenario_to_yaml` writes it.

    Raises
    ------
    ConfigError
        If the file cannot be read or the scenario is invalid.
    """
    from rins_sim.world.scenario import load_scenario, scenario_to_yaml

    scenario = load_scenario(path, overrides)
    if path is not None and not overrides:
        return Path(path).read_text(encoding="utf-8")
    header = f"Scenario recorded with the bag (from {path or 'the defaults'}"
    header += f", overrides: {' '.join(overrides)})" if overrides else ")"
    return scenario_to_yaml(scenario, header)
