"""Whole topics out of an MCAP file at numpy speed, through the file's own message indexes.

An indexed MCAP file (what rosbag2 and rosbags write) lists in its summary every chunk and,
for each chunk and channel, a message index: the log time and the offset of every message of
the channel inside the chunk. :func:`read_topics` reads each needed chunk once (decompressing
zstd or lz4 chunks), takes the offsets from the message indexes, and cuts the messages out
with array indexing, without a Python step per message. Topics whose messages all have one
size come back as a ``(n, size)`` byte array, ready for :func:`rins_sim.wire.cdr.decode`;
others as a list of ``bytes``.

A file without a summary or chunk indexes gives ``None``; the caller then reads message by
message (rosbags). Every chunk read is decoded by :func:`rins_nav.bag.integrity.chunk_records`
(its CRC checked), and the message indexes, which no chunk CRC covers, are checked against
the records they point at (message opcode, channel, log time, length inside the chunk, no
offset twice): damage is a :class:`BagError` naming the file, the chunk and its topics,
never a fallback to another reader or a different answer.
"""

from __future__ import annotations

import mmap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rins_nav.bag import integrity
from rins_sim.errors import BagError

_OP_MESSAGE_INDEX = integrity.OP_MESSAGE_INDEX
_OP_MESSAGE = integrity.OP_MESSAGE
#: Bytes before a message's data: opcode, record length, channel, sequence, two times.
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8


@dataclass
class TopicData:
    """All messages of one topic, in log-time order.

    Attributes
    ----------
    log_time_ns : ndarray of int64, shape (n,)
    blob : ndarray of uint8, shape (n, size), or None
        The messages as rows, when they all have the same size.
    datas : list of bytes, or None
        The messages, when their sizes differ.
    """

    log_time_ns: NDArray[np.int64]
    blob: NDArray[np.uint8] | None
    datas: list[bytes] | None

    def __len__(self) -> int:
        return int(self.log_time_ns.shape[0])

    def as_bytes(self) -> list[bytes]:
        """The messages as ``bytes`` objects."""
        if self.datas is not None:
            return self.datas
        assert self.blob is not None
        return [row.tobytes() for row in self.blob]


def summary_of(path: Path, f: object) -> object | None:
    """The MCAP summary of an open file (``mcap`` library), or None when it has none.

    Raises
    ------
    BagError
        If the summary does not parse (the file's CRCs are checked before, by
        :func:`rins_nav.bag.integrity.check_file`, so this is a damaged unverified file).
    """
    from mcap.reader import make_reader

    try:
        return make_reader(f).get_summary()
    except Exception as exc:  # noqa: BLE001  (the mcap library's errors of a bad summary)
        text = str(exc).strip() or type(exc).__name__
        raise integrity.damaged(path, f"summary does not parse ({text})") from None


def _message_index(mm: mmap.mmap, off: int, cid: int, where: Callable[[], str]
                   ) -> NDArray[np.uint64]:
    """``(m, 2)`` array of (log time, offset in the chunk records) of a message index.

    Raises
    ------
    BagError
        If ``off`` does not hold the message index of channel ``cid``.
    """
    if off + 15 > len(mm) or mm[off] != _OP_MESSAGE_INDEX \
            or int.from_bytes(mm[off + 9:off + 11], "little") != cid:
        raise BagError(f"{where()}: no message index of channel {cid} at byte {off}")
    n_bytes = int.from_bytes(mm[off + 11:off + 15], "little")
    if n_bytes % 16 or off + 15 + n_bytes > len(mm) \
            or integrity.u64(mm, off + 1) != 6 + n_bytes:
        raise BagError(f"{where()}: message index of channel {cid} at byte {off} has a bad "
                       "length")
    arr = np.frombuffer(mm[off + 15:off + 15 + n_bytes], dtype="<u8")
    return arr.reshape(-1, 2).astype(np.uint64)


def read_topics(files: Sequence[Path], topics: Sequence[str], verify: bool = True
                ) -> dict[str, TopicData] | None:
    """Every message of the given topics, through the MCAP message indexes.

    Parameters
    ----------
    files : sequence of Path
        MCAP files of a bag, in order.
    topics : sequence of str
    verify : bool
        Check each chunk's CRC (default; false only to measure what it costs).

    Returns
    -------
    dict of str to TopicData, or None
        None when a file is not indexed the way the fast path needs.

    Raises
    ------
    BagError
        If a chunk or a message index is damaged.
    """
    parts: dict[str, list[tuple[np.ndarray, np.ndarray, list[bytes] | np.ndarray]]] = {
        t: [] for t in topics}
    for path in files:
        with path.open("rb") as f:
            summary = summary_of(path, f)
            if summary is None or not summary.chunk_indexes:
                return None
            wanted = {cid: ch.topic for cid, ch in summary.channels.items()
                      if ch.topic in parts}
            if not wanted:
                continue
            names = {cid: ch.topic for cid, ch in summary.channels.items()}
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                _read_file(path, mm, summary.chunk_indexes, wanted, names, parts, verify)
    out = {}
    for topic, chunks in parts.items():
        out[topic] = _join(chunks)
    return out


def chunk_where(path: Path, number: int, offset: int, cids: Sequence[int],
                names: dict[int, str]) -> Callable[[], str]:
    """Names a chunk in messages (file, number, byte offset, topics), when asked."""
    return lambda: integrity.describe_chunk(
        path, number, offset, [names.get(c, f"channel {c}") for c in cids])


def _u64_rows(rec: NDArray[np.uint8], offs: NDArray[np.int64]) -> NDArray[np.int64]:
    return rec[offs[:, None] + np.arange(8)].copy().view("<u8")[:, 0].astype(np.int64)


def _read_file(path: Path, mm: mmap.mmap, chunk_indexes: list, wanted: dict[int, str],
               names: dict[int, str], parts: dict[str, list], verify: bool) -> None:
    for number, ci in enumerate(chunk_indexes):
        cids = [c for c in ci.message_index_offsets if c in wanted]
        if not cids:
            continue
        where = chunk_where(path, number, ci.chunk_start_offset,
                            list(ci.message_index_offsets), names)
        records = integrity.chunk_records(mm, ci.chunk_start_offset, where, verify)
        rec = np.frombuffer(records, dtype=np.uint8)
        for cid in cids:
            idx = _message_index(mm, ci.message_index_offsets[cid], cid, where)
            if idx.shape[0] == 0:
                continue
            times = idx[:, 0].astype(np.int64)
            offs = idx[:, 1].astype(np.int64)
            if int(offs.max()) + _MSG_HEAD > rec.shape[0] or int(offs.min()) < 0:
                raise BagError(f"{where()}: a message index of {names[cid]} points beyond "
                               "its chunk")
            lens = _u64_rows(rec, offs + 1)
            chans = rec[offs + 9].astype(np.int64) | (rec[offs + 10].astype(np.int64) << 8)
            if not (np.all(rec[offs] == _OP_MESSAGE) and np.all(chans == cid)
                    and np.array_equal(_u64_rows(rec, offs + 15), times)
                    and np.all(lens >= _MSG_HEAD - 9)
                    and np.all(offs + 9 + lens <= rec.shape[0])
                    and np.unique(offs).shape[0] == offs.shape[0]):
                raise BagError(f"{where()}: the message index of {names[cid]} does not match "
                               "the chunk's messages")
            sizes = lens - (_MSG_HEAD - 9)
            order = np.ones(times.shape[0], dtype=np.int64) * ci.chunk_start_offset + offs
            if np.all(sizes == sizes[0]):
                start = offs + _MSG_HEAD
                blob = rec[start[:, None] + np.arange(int(sizes[0]))]
                parts[wanted[cid]].append((times, order, blob))
            else:
                datas = [bytes(records[o + _MSG_HEAD:o + _MSG_HEAD + s])
                         for o, s in zip(offs.tolist(), sizes.tolist(), strict=True)]
                parts[wanted[cid]].append((times, order, datas))


def _join(chunks: list) -> TopicData:
    if not chunks:
        return TopicData(np.zeros(0, dtype=np.int64), None, [])
    times = np.concatenate([c[0] for c in chunks])
    order = np.concatenate([c[1] for c in chunks])
    sort = np.lexsort((order, times))
    sizes = {c[2].shape[1] for c in chunks if isinstance(c[2], np.ndarray)}
    if all(isinstance(c[2], np.ndarray) for c in chunks) and len(sizes) == 1:
        blob = np.concatenate([c[2] for c in chunks])
        if not np.array_equal(sort, np.arange(sort.shape[0])):
            blob = blob[sort]
        return TopicData(times[sort], blob, None)
    datas: list[bytes] = []
    for c in chunks:
        datas.extend([r.tobytes() for r in c[2]] if isinstance(c[2], np.ndarray) else c[2])
    return TopicData(times[sort], None, [datas[i] for i in sort.tolist()])


def topic_spans(files: Sequence[Path]) -> dict[str, tuple[int, int]] | None:
    """First and last log time [ns] of every topic, from the message indexes only.

    Returns
    -------
    dict of str to (int, int), or None
        None when a file is not indexed (no summary).

    Raises
    ------
    BagError
        If a message index is damaged.
    """
    spans: dict[str, tuple[int, int]] = {}
    for path in files:
        with path.open("rb") as f:
            summary = summary_of(path, f)
            if summary is None:
                return None
            names = {cid: ch.topic for cid, ch in summary.channels.items()}
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                for number, ci in enumerate(summary.chunk_indexes):
                    where = chunk_where(path, number, ci.chunk_start_offset,
                                        list(ci.message_index_offsets), names)
                    for cid, off in ci.message_index_offsets.items():
                        times = _message_index(mm, off, cid, where)[:, 0]
                        if times.shape[0] == 0 or cid not in summary.channels:
                            continue
                        topic = summary.channels[cid].topic
                        lo, hi = int(times.min()), int(times.max())
                        if topic in spans:
                            lo, hi = min(lo, spans[topic][0]), max(hi, spans[topic][1])
                        spans[topic] = (lo, hi)
    return spans
