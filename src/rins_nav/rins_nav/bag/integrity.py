"""MCAP integrity: the file's CRCs checked, chunks decoded only when intact, records scanned.

An MCAP file written by :class:`rins_nav.bag.writer.BagWriter` (and by rosbag2) carries
three kinds of CRC-32:

* each chunk's ``uncompressed_crc``, over its decompressed records;
* the DataEnd record's ``data_section_crc``, over every byte from the start of the file to
  the DataEnd record (header, chunks, message indexes, metadata);
* the footer's ``summary_crc``, over the summary section and the footer's first fields.

A CRC of 0 means "not computed" (rosbags' own writer, older rins bags); such a part is not
verifiable and is reported as unverified, never refused. :func:`check_file` checks the
file-level CRCs and, when asked, every chunk's; :func:`chunk_records` decodes one chunk and
checks its CRC (the fast reader of :mod:`rins_nav.bag.fastmcap` reads every chunk through
it); :func:`scan` walks the records of a file from the start, for a file whose summary is
missing (``rins bag recover``). Every damage is a one-line :class:`BagError` naming the
file, the part (chunk number and byte offset, topics) and what was wrong.
"""

from __future__ import annotations

import mmap
import zlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

from rins_sim.errors import BagError

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_METADATA = 0x0C
OP_DATA_END = 0x0F
#: Footer record: opcode, length, summary start, summary offset start, summary CRC.
FOOTER_SIZE = 1 + 8 + 8 + 8 + 4
#: DataEnd record: opcode, length, data section CRC.
DATA_END_SIZE = 1 + 8 + 4
#: Chunk record fields before the compression string: start, end time, size, CRC.
_CHUNK_FIXED = 8 + 8 + 8 + 4

Buffer = bytes | mmap.mmap


def u64(buf: Buffer, off: int) -> int:
    """Little-endian uint64 at ``off``."""
    return int.from_bytes(buf[off:off + 8], "little")


def u32(buf: Buffer, off: int) -> int:
    """Little-endian uint32 at ``off``."""
    return int.from_bytes(buf[off:off + 4], "little")


def crc_of(buf: Buffer, start: int, stop: int) -> int:
    """CRC-32 of ``buf[start:stop]``, without copying an mmap's bytes."""
    if isinstance(buf, mmap.mmap):
        with memoryview(buf) as view, view[start:stop] as part:
            return zlib.crc32(part)
    return zlib.crc32(buf[start:stop])


@dataclass
class FileCheck:
    """What :func:`check_file` verified in one MCAP file.

    Attributes
    ----------
    data_crc, summary_crc : bool
        The file stores (and so was checked against) a data-section / summary CRC.
    chunks : int
        Chunks whose records were decoded and checked.
    chunks_with_crc : int
        Of those, chunks that store a CRC (the others are unverifiable).
    """

    data_crc: bool = False
    summary_crc: bool = False
    chunks: int = 0
    chunks_with_crc: int = 0

    @property
    def complete(self) -> bool:
        """Every part of the file was verified by a CRC."""
        return self.data_crc and self.summary_crc and self.chunks_with_crc == self.chunks


def damaged(path: object, what: str) -> BagError:
    """The one-line error of a damaged MCAP file."""
    return BagError(f"{path}: damaged MCAP: {what}")


@dataclass
class Chunk:
    """One chunk record's header fields.

    Attributes
    ----------
    offset : int
        Byte offset of the record (its opcode) in the file.
    end : int
        Byte offset just past the record.
    start_ns, end_ns : int
        Log times of its first and last message [ns].
    uncompressed_size, crc : int
    compression : str
    data_start, data_len : int
        Where the (compressed) records are in the file.
    """

    offset: int
    end: int
    start_ns: int
    end_ns: int
    uncompressed_size: int
    crc: int
    compression: str
    data_start: int
    data_len: int


def chunk_at(buf: Buffer, offset: int, where: Callable[[], str]) -> Chunk:
    """Parse the header of the chunk record at ``offset``.

    Raises
    ------
    BagError
        If there is no well-formed chunk record there (named by ``where()``).
    """
    size = len(buf)
    if offset + 9 + _CHUNK_FIXED + 4 > size or buf[offset] != OP_CHUNK:
        raise BagError(f"{where()}: no chunk record at this offset")
    end = offset + 9 + u64(buf, offset + 1)
    p = offset + 9
    start_ns, end_ns, usize = u64(buf, p), u64(buf, p + 8), u64(buf, p + 16)
    crc = u32(buf, p + 24)
    p += _CHUNK_FIXED
    clen = u32(buf, p)
    if end > size or p + 4 + clen + 8 > end:
        raise BagError(f"{where()}: chunk record runs past its end or the file's")
    try:
        compression = bytes(buf[p + 4:p + 4 + clen]).decode("utf-8")
    except UnicodeDecodeError:
        raise BagError(f"{where()}: unreadable compression name") from None
    p += 4 + clen
    dlen = u64(buf, p)
    if p + 8 + dlen != end:
        raise BagError(f"{where()}: chunk data length {dlen} disagrees with the record "
                       f"length")
    return Chunk(offset, end, start_ns, end_ns, usize, crc, compression, p + 8, dlen)


def decode_chunk(buf: Buffer, chunk: Chunk, where: Callable[[], str], check_crc: bool = True
                 ) -> bytes:
    """The records of a chunk, decompressed, size and CRC checked (unless ``check_crc``).

    Returns
    -------
    bytes
        A copy (never a view of ``buf``, so that an mmap can be closed at any time).

    Raises
    ------
    BagError
        If the data does not decompress, has another size, or fails its CRC.
    """
    raw = bytes(buf[chunk.data_start:chunk.data_start + chunk.data_len])
    try:
        if chunk.compression == "":
            records = raw
        elif chunk.compression == "zstd":
            import zstandard

            records = zstandard.ZstdDecompressor().decompress(
                raw, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            import lz4.frame

            records = lz4.frame.decompress(raw)
        else:
            raise BagError(f"{where()}: unsupported chunk compression {chunk.compression!r} "
                           "(expected zstd, lz4 or none)")
    except BagError:
        raise
    except Exception as exc:  # noqa: BLE001  (ZstdError, lz4's RuntimeError: damaged data)
        text = str(exc).strip() or type(exc).__name__
        raise BagError(f"{where()}: {chunk.compression} data does not decompress "
                       f"({text})") from None
    if len(records) != chunk.uncompressed_size:
        raise BagError(f"{where()}: decompressed to {len(records)} bytes, the chunk says "
                       f"{chunk.uncompressed_size}")
    if chunk.crc and check_crc:
        crc = zlib.crc32(records)
        if crc != chunk.crc:
            raise BagError(f"{where()}: CRC mismatch (stored 0x{chunk.crc:08x}, computed "
                           f"0x{crc:08x})")
    return records


def chunk_records(buf: Buffer, offset: int, where: Callable[[], str], check_crc: bool = True
                  ) -> bytes:
    """Parse, decompress and check the chunk record at ``offset``; its records."""
    return decode_chunk(buf, chunk_at(buf, offset, where), where, check_crc)


def describe_chunk(path: object, number: int, offset: int, topics: list[str]) -> str:
    """How a chunk is named in messages: file, chunk number, byte offset, topics."""
    shown = ", ".join(sorted(topics)) if topics else "no known topic"
    return f"{path}: damaged MCAP: chunk {number} at byte {offset} ({shown})"


def check_file(path: object, buf: Buffer,
               chunks: Callable[[], Mapping[int, list[str]]] | None = None,
               decode_chunks: bool = False,
               locate: Callable[[], None] | None = None) -> FileCheck:
    """Check an MCAP file's summary and data-section CRCs, and optionally its chunks.

    Parameters
    ----------
    path : object
        The file, for messages.
    buf : bytes or mmap
        The whole file.
    chunks : callable, optional
        Returns chunk offset -> topics in it, in file order (from the summary's chunk
        indexes); called once the summary is known intact.
    decode_chunks : bool
        Decode every chunk and check its CRC. Done anyway when the data-section CRC fails,
        to name the damaged chunk.
    locate : callable, optional
        Called when the data-section CRC fails but every chunk is intact, to name the
        damaged part (it raises ``BagError``, e.g. for a chunk's message index).

    Returns
    -------
    FileCheck

    Raises
    ------
    BagError
        On any damage: a missing footer, a CRC mismatch, a chunk that does not decode.
    """
    out = FileCheck()
    size = len(buf)
    if size < 2 * len(MAGIC) + FOOTER_SIZE or bytes(buf[:len(MAGIC)]) != MAGIC \
            or bytes(buf[size - len(MAGIC):]) != MAGIC:
        raise damaged(path, f"{size} bytes without the MCAP magic at both ends")
    foot = size - len(MAGIC) - FOOTER_SIZE
    if buf[foot] != OP_FOOTER or u64(buf, foot + 1) != FOOTER_SIZE - 9:
        raise damaged(path, f"no footer record at byte {foot}")
    summary_start, offsets_start = u64(buf, foot + 9), u64(buf, foot + 17)
    summary_crc = u32(buf, foot + 25)
    if summary_start > foot or offsets_start > foot or (
            offsets_start and offsets_start < summary_start):
        raise damaged(path, f"footer at byte {foot} points outside the summary")
    begin = summary_start or foot
    if summary_crc:
        crc = crc_of(buf, begin, foot + 25)
        if crc != summary_crc:
            raise damaged(path, f"summary (bytes {begin} to {size}) CRC mismatch (stored "
                                f"0x{summary_crc:08x}, computed 0x{crc:08x})")
        out.summary_crc = True
    data_end = begin - DATA_END_SIZE
    data_failed = None
    if data_end >= len(MAGIC) and buf[data_end] == OP_DATA_END \
            and u64(buf, data_end + 1) == 4:
        data_crc = u32(buf, data_end + 9)
        if data_crc:
            crc = crc_of(buf, 0, data_end)
            out.data_crc = True
            if crc != data_crc:
                data_failed = (f"data section (bytes 0 to {data_end}) CRC mismatch (stored "
                               f"0x{data_crc:08x}, computed 0x{crc:08x})")
    elif summary_crc:
        # The summary is intact, so the byte before it must end a DataEnd record.
        raise damaged(path, f"no DataEnd record at byte {data_end}, before the summary")
    listed = chunks() if chunks is not None and (decode_chunks or data_failed) else {}
    for number, (offset, topics) in enumerate(listed.items()):

        def where(number: int = number, offset: int = offset, topics: list = topics) -> str:
            return describe_chunk(path, number, offset, topics)

        chunk = chunk_at(buf, offset, where)
        decode_chunk(buf, chunk, where)
        out.chunks += 1
        out.chunks_with_crc += bool(chunk.crc)
    if data_failed and locate is not None:
        locate()
    if data_failed:
        raise damaged(path, data_failed + " (every chunk is intact: the damage is in the "
                      "header, the message indexes or the metadata)")
    return out


@dataclass
class Record:
    """One record found by :func:`scan`.

    Attributes
    ----------
    opcode : int
    offset : int
        Byte offset of its opcode.
    end : int
        Byte offset just past it.
    """

    opcode: int
    offset: int
    end: int

    @property
    def body(self) -> slice:
        """Where its fields are."""
        return slice(self.offset + 9, self.end)


@dataclass
class ScanEnd:
    """Why :func:`scan` stopped.

    Attributes
    ----------
    offset : int
        Byte offset where reading stopped.
    reason : str
        ``"footer"``, ``"end of file"``, or what was wrong (a truncated record, ...).
    """

    offset: int = 0
    reason: str = ""
    records: int = field(default=0)


def scan(buf: Buffer, end: ScanEnd, start: int | None = None) -> Iterator[Record]:
    """Records of an MCAP file from the start, until the footer or the first unreadable one.

    ``end`` is filled with where and why the walk stopped. A record whose length runs past
    the end of the file (the last record of a killed writer) ends the walk, and so does a
    record of no MCAP opcode (a damaged length field led the walk into data). ``start``
    resumes a walk at a record's offset (see :func:`next_chunk`).
    """
    size = len(buf)
    if start is None:
        if bytes(buf[:len(MAGIC)]) != MAGIC:
            end.offset, end.reason = 0, "no MCAP magic at the start"
            return
        p = len(MAGIC)
    else:
        p = start
    while True:
        if p == size:
            end.offset, end.reason = p, "end of file"
            return
        if p + 9 > size:
            end.offset, end.reason = p, f"truncated record header ({size - p} bytes)"
            return
        opcode = buf[p]
        if not 0x01 <= opcode <= 0x0F:
            end.offset, end.reason = p, f"no MCAP record here (opcode 0x{opcode:02x})"
            return
        rec_end = p + 9 + u64(buf, p + 1)
        if rec_end > size:
            end.offset = p
            end.reason = (f"truncated record (opcode 0x{opcode:02x}, {rec_end - p} bytes, "
                          f"{size - p} in the file)")
            return
        end.records += 1
        yield Record(opcode, p, rec_end)
        if opcode == OP_FOOTER:
            end.offset, end.reason = p, "footer"
            return
        p = rec_end


COMPRESSIONS = ("", "zstd", "lz4")
"""Chunk compressions of MCAP."""


def next_chunk(buf: Buffer, after: int) -> int | None:
    """Offset of the first well-formed chunk record that starts after ``after``, or None.

    Well-formed: opcode 0x06, a known compression, and the record length, the data length
    and the header fields agreeing to the byte (:func:`chunk_at`), a start time not after
    the end time: what a damaged length field, which ends a walk, cannot tell.
    """
    size = len(buf)
    p = after
    while True:
        p = buf.find(bytes([OP_CHUNK]), p + 1)
        if p < 0 or p + 9 > size:
            return None
        try:
            c = chunk_at(buf, p, lambda: "")
        except BagError:
            continue
        if c.compression in COMPRESSIONS and c.start_ns <= c.end_ns:
            return p
