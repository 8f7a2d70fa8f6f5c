"""``rins bag recover DIR``: a valid bag out of one whose recorder died.

A recorder killed by SIGKILL or a power loss leaves an MCAP file without its summary and
footer, and no ``metadata.yaml``. This command walks the file's records from the start
(:func:`rins_nav.bag.integrity.scan`), keeps every complete chunk whose CRC checks (and
records written outside chunks), and writes them again with
:class:`rins_nav.bag.writer.BagWriter`: a complete MCAP (summary, chunk and message indexes,
CRCs) and ``metadata.yaml`` (rosbag2 version 8), with the bag's ``scenario.yaml`` stored as
usual. It reports what was kept (messages and time span per topic) and what was lost: the
chunks dropped (truncated or failing their CRC) with their time spans and the messages
that could still be counted in them, and the span of log time from the last kept message
of each topic to the end of the last dropped chunk. The recorder (``rins record``) closes a
chunk at least once a second, so a killed recording loses about the last second.

::

    rins bag recover runs/killed              # in place; the old file is kept as .orig
    rins bag recover runs/killed --out runs/recovered

Exit status 0 when something was recovered (even if some was lost), 2 when nothing is
recoverable or the bag is complete already.
"""

from __future__ import annotations

import mmap
import re
import shutil
import tempfile
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from rins_nav.bag import integrity
from rins_nav.bag.writer import SCENARIO_FILE, SCENARIO_KEY, BagWriter
from rins_sim.errors import BagError

#: Suffix given to the damaged MCAP kept beside the recovered one (in place).
ORIG_SUFFIX = ".orig"


@dataclass
class Lost:
    """A chunk (or record) that was dropped.

    Attributes
    ----------
    number : int
        Chunk number in the file (0-based, in file order).
    offset : int
        Byte offset of its record.
    reason : str
    start_ns, end_ns : int or None
        Its log-time span, from its header (None when the header itself is cut).
    counted : Counter
        Topic -> messages still readable in it (a lower bound, for a truncated chunk).
    """

    number: int
    offset: int
    reason: str
    start_ns: int | None = None
    end_ns: int | None = None
    counted: Counter = field(default_factory=Counter)


@dataclass
class Recovered:
    """What a recovery found.

    Attributes
    ----------
    messages : list of (channel id, log time, data)
        Kept messages, in file order.
    schemas : dict of int to (name, encoding, data)
    channels : dict of int to (topic, schema id, message encoding, metadata)
    chunks_kept : int
    lost : list of Lost
    end : integrity.ScanEnd
        Where and why the walk through the file stopped.
    """

    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    schemas: dict[int, tuple[str, str, bytes]] = field(default_factory=dict)
    channels: dict[int, tuple[str, int, str, dict[str, str]]] = field(default_factory=dict)
    chunks_kept: int = 0
    unverified: int = 0
    #: ``custom_data`` of the rosbag2 metadata record, when the file has one (a complete
    #: file; a killed writer never wrote it).
    custom_data: dict[str, str] | None = None
    lost: list[Lost] = field(default_factory=list)
    end: integrity.ScanEnd = field(default_factory=integrity.ScanEnd)


def _str_map(data: bytes, p: int) -> tuple[dict[str, str], int]:
    """An MCAP ``Map<string, string>`` at ``p`` (uint32 byte length, then key/value pairs)."""
    stop = p + 4 + integrity.u32(data, p)
    p += 4
    out: dict[str, str] = {}
    while p < stop:
        key, p = _str(data, p)
        out[key], p = _str(data, p)
    return out, p


def _str(data: bytes, p: int) -> tuple[str, int]:
    n = integrity.u32(data, p)
    if p + 4 + n > len(data):
        raise ValueError("string runs past its record")
    return data[p + 4:p + 4 + n].decode("utf-8"), p + 4 + n


def _parse(data: bytes, out: Recovered, counts: Counter | None = None) -> None:
    """Take the schema, channel and message records of a run of (intact) records.

    With ``counts``, messages are only counted per channel (a truncated chunk).

    Raises
    ------
    ValueError
        If a record does not parse.
    """
    q = 0
    while q < len(data):
        if q + 9 > len(data):
            if counts is not None:
                return
            raise ValueError(f"truncated record at {q}")
        op, end = data[q], q + 9 + integrity.u64(data, q + 1)
        if end > len(data):
            if counts is not None:
                return
            raise ValueError(f"record at {q} runs past the chunk")
        p = q + 9
        if op == integrity.OP_MESSAGE:
            cid = int.from_bytes(data[p:p + 2], "little")
            if counts is not None:
                counts[cid] += 1
            else:
                out.messages.append((cid, integrity.u64(data, p + 6), data[p + 22:end]))
        elif op == integrity.OP_SCHEMA:
            sid = int.from_bytes(data[p:p + 2], "little")
            name, p = _str(data, p + 2)
            encoding, p = _str(data, p)
            n = integrity.u32(data, p)
            out.schemas[sid] = (name, encoding, data[p + 4:p + 4 + n])
        elif op == integrity.OP_CHANNEL:
            cid = int.from_bytes(data[p:p + 2], "little")
            sid = int.from_bytes(data[p + 2:p + 4], "little")
            topic, p = _str(data, p + 4)
            encoding, p = _str(data, p)
            meta, p = _str_map(data, p)
            out.channels[cid] = (topic, sid, encoding, meta)
        elif op == integrity.OP_METADATA and counts is None:
            name, p = _str(data, p)
            meta, p = _str_map(data, p)
            if name == "rosbag2" and "serialized_metadata" in meta:
                import yaml

                info = yaml.safe_load(meta["serialized_metadata"])
                custom = info.get("custom_data") if isinstance(info, dict) else None
                out.custom_data = {str(k): str(v) for k, v in (custom or {}).items()}
        q = end


def _partial_messages(buf: mmap.mmap, offset: int, out: Recovered) -> Lost:
    """A truncated chunk at the end of the file: its span and the messages still readable."""
    lost = Lost(0, offset, "truncated (the writer stopped while writing it)")
    p = offset + 9
    if p + 24 <= len(buf):
        lost.start_ns, lost.end_ns = integrity.u64(buf, p), integrity.u64(buf, p + 8)
    try:
        clen = integrity.u32(buf, p + 28)
        compression = bytes(buf[p + 32:p + 32 + clen]).decode()
        data = bytes(buf[p + 32 + clen + 8:])
        if compression == "zstd":
            import zstandard

            data = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        elif compression != "":
            return lost
        counts: Counter = Counter()
        _parse(data, out, counts)
        lost.counted = counts
    except Exception:  # noqa: BLE001  (a best-effort count of what is lost anyway)
        pass
    return lost


def scan_file(path: Path) -> Recovered:
    """Everything intact in an MCAP file, read from the start.

    Raises
    ------
    BagError
        If the file cannot be read or is not an MCAP file.
    """
    out = Recovered()
    number = 0
    try:
        f = path.open("rb")
    except OSError as exc:
        raise BagError(f"{path}: cannot read: {exc.strerror or exc}") from None
    with f:
        if path.stat().st_size == 0:
            raise BagError(f"{path}: empty file: nothing is recoverable")
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            start: int | None = None
            seen: dict[tuple[int, ...], tuple[int, int]] = {}
            while True:
                number = _walk(path, buf, out, number, start, seen)
                if out.end.reason in ("footer", "end of file", "no MCAP magic at the start"):
                    break
                # a damaged record stopped the walk: resume at the next intact chunk, if any
                # (a bad length field dropped every intact chunk after it, unsaid)
                resume = integrity.next_chunk(buf, out.end.offset)
                if resume is None:
                    _end_of_walk(buf, out, number)
                    break
                out.lost.append(Lost(number, out.end.offset,
                                     f"damaged record ({out.end.reason}): bytes "
                                     f"{out.end.offset}..{resume} skipped, the walk resumed "
                                     f"at the next intact chunk", *_span(buf, out.end.offset)))
                start = resume
    if out.end.reason == "no MCAP magic at the start":
        raise BagError(f"{path}: not an MCAP file (no MCAP magic at the start): nothing is "
                       "recoverable")
    return out


def _walk(path: Path, buf: mmap.mmap, out: Recovered, number: int, start: int | None,
          seen: dict[tuple[int, ...], tuple[int, int]]) -> int:
    """Walk records from ``start`` (the file's first when None) into ``out``.

    Returns the next chunk number. A chunk repeated byte for byte (the same span, size, CRC
    and length as an earlier one: a writer's or a copy's fault) is dropped as a duplicate,
    its messages counted.
    """
    for rec in integrity.scan(buf, out.end, start):
        if rec.opcode == integrity.OP_CHUNK:
            def where(n: int = number, o: int = rec.offset) -> str:
                return integrity.describe_chunk(path, n, o, [])

            try:
                chunk = integrity.chunk_at(buf, rec.offset, where)
                data = integrity.decode_chunk(buf, chunk, where)
                part = Recovered()
                _parse(data, part)
            except BagError as exc:
                reason = str(exc).split("): ", 1)[-1]
                span = _span(buf, rec.offset)
                out.lost.append(Lost(number, rec.offset, reason, *span))
            except Exception as exc:  # noqa: BLE001  (records that do not parse)
                out.lost.append(Lost(number, rec.offset, f"records do not parse "
                                     f"({exc})", *_span(buf, rec.offset)))
            else:
                key = (chunk.start_ns, chunk.end_ns, chunk.uncompressed_size, chunk.crc,
                       chunk.data_len)
                first = seen.get(key) if chunk.crc else None
                if first is not None and bytes(buf[chunk.data_start:chunk.data_start + 64]) \
                        == bytes(buf[first[1]:first[1] + 64]):
                    out.lost.append(Lost(
                        number, rec.offset, f"a duplicate of chunk {first[0]} (the same time "
                        f"span, size and CRC): its messages are kept once",
                        chunk.start_ns, chunk.end_ns,
                        Counter(cid for cid, _, _ in part.messages)))
                else:
                    seen[key] = (number, chunk.data_start)
                    out.schemas.update(part.schemas)
                    out.channels.update(part.channels)
                    out.messages.extend(part.messages)
                    out.chunks_kept += 1
                    out.unverified += chunk.crc == 0
            number += 1
        elif rec.opcode in (integrity.OP_SCHEMA, integrity.OP_CHANNEL,
                            integrity.OP_MESSAGE, integrity.OP_METADATA):
            try:
                _parse(bytes(buf[rec.offset:rec.end]), out)
            except Exception:  # noqa: BLE001  (ValueError, bad UTF-8 or YAML)
                out.lost.append(Lost(number, rec.offset, "record does not parse"))
    return number


def _end_of_walk(buf: mmap.mmap, out: Recovered, number: int) -> None:
    """What the end of an unfinished file lost (a killed writer's last record)."""
    if out.end.reason.startswith("truncated record (opcode 0x06"):
        lost = _partial_messages(buf, out.end.offset, out)
        lost.number = number
        out.lost.append(lost)
    elif not out.end.reason.startswith("truncated record (opcode 0x07"):
        # (a cut message index loses nothing: its chunk is complete)
        out.lost.append(Lost(number, out.end.offset, out.end.reason))


def _span(buf: mmap.mmap, offset: int) -> tuple[int | None, int | None]:
    if offset + 9 + 16 > len(buf):
        return None, None
    return integrity.u64(buf, offset + 9), integrity.u64(buf, offset + 17)


def _qos(metadata: dict[str, str]) -> list:
    from rosbags.rosbag2.metadata import parse_qos

    text = metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text) if text else []
    except Exception:  # noqa: BLE001  (rosbags' ReaderError: keep the default)
        return []


def recover(bag_dir: Path, out_dir: Path | None = None) -> tuple[Path, str]:
    """Recover a bag directory; return the recovered bag and the report.

    Parameters
    ----------
    bag_dir : Path
        A bag directory whose recorder died (an ``.mcap`` without footer, perhaps no
        ``metadata.yaml``).
    out_dir : Path, optional
        Write the recovered bag there (a new directory); default: in place, the damaged
        file kept as ``<name>.mcap.orig``.

    Raises
    ------
    BagError
        If there is no MCAP file, the bag is complete, or nothing is recoverable.
    """
    from rins_nav.bag.reader import open_bag, read_text

    if not bag_dir.is_dir():
        raise BagError(f"{bag_dir}: no such bag directory")
    mcaps = sorted(bag_dir.glob("*.mcap"))
    if len(mcaps) != 1:
        found = ", ".join(p.name for p in mcaps) or "none"
        raise BagError(f"{bag_dir}: expected one .mcap file to recover, found {found}")
    mcap_path = mcaps[0]
    if (bag_dir / "metadata.yaml").is_file():
        try:
            with open_bag(bag_dir, verify_chunks=True):
                pass
        except BagError:
            pass
        else:
            raise BagError(f"{bag_dir}: the bag is complete and intact; nothing to recover")
    found = scan_file(mcap_path)
    custom = dict(found.custom_data or {})
    # The scenario the MCAP stores (CRC-covered) wins over the file beside it.
    scenario = custom.pop(SCENARIO_KEY, None)
    if scenario is None and (bag_dir / SCENARIO_FILE).is_file():
        scenario = read_text(bag_dir / SCENARIO_FILE)
    names = {cid: ch[0] for cid, ch in found.channels.items()}
    defined = {cid for cid, ch in found.channels.items() if ch[1] in found.schemas}
    keep = [m for m in found.messages if m[0] in defined]
    orphans = Counter(m[0] for m in found.messages if m[0] not in defined)
    if not keep:
        why = "; ".join(f"chunk {lost.number} at byte {lost.offset}: {lost.reason}"
                        for lost in found.lost[:3]) or found.end.reason
        raise BagError(f"{mcap_path}: nothing is recoverable: no complete, intact chunk "
                       f"with messages ({why})")

    target = out_dir if out_dir is not None else bag_dir
    if out_dir is not None and out_dir.exists():
        raise BagError(f"{out_dir}: exists already; a bag is never overwritten (choose a "
                       "new --out directory)")
    tmp_root = Path(tempfile.mkdtemp(prefix=".recover-", dir=target.parent))
    try:
        written = tmp_root / (target.name if out_dir is not None else bag_dir.name)
        with BagWriter(written, scenario_yaml=scenario, custom_data=custom,
                       compress=True) as writer:
            topic_of = {}
            for cid, (topic, schema_id, _enc, meta) in sorted(found.channels.items()):
                msgtype = found.schemas[schema_id][0] if schema_id in found.schemas else None
                if msgtype is None:
                    continue
                try:
                    qos = _qos(meta)
                    if qos:
                        writer.add_topic(topic, msgtype, qos=qos)
                    else:
                        writer.add_topic(topic, msgtype)
                except BagError:
                    continue
                topic_of[cid] = topic
            for cid, t_ns, data in keep:
                if cid in topic_of:
                    writer.write(topic_of[cid], t_ns, data)
                else:
                    orphans[cid] += 1
            counts = dict(writer.counts)
        if out_dir is not None:
            written.rename(out_dir)
        else:
            mcap_path.rename(mcap_path.with_name(mcap_path.name + ORIG_SUFFIX))
            for p in written.iterdir():
                p.replace(bag_dir / p.name)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return target, _report(mcap_path, found, keep, counts, orphans, names, target,
                           scenario)


def stacks_of_scenario(text: str | None) -> list[str]:
    """The stacks (``/cins``, ``/rins``) a bag's stored scenario names, in order."""
    if not text:
        return []
    found = re.findall(r"^(/[A-Za-z0-9_]+)/(?:nav|imu|turntable):\s*$", text, re.M)
    return list(dict.fromkeys(found))


def _report(path: Path, found: Recovered, keep: list, counts: dict[str, int],
            orphans: Counter, names: dict[int, str], target: Path,
            scenario: str | None = None) -> str:
    span: dict[str, tuple[int, int]] = {}
    for cid, t_ns, _ in keep:
        topic = names.get(cid)
        if topic is None:
            continue
        lo, hi = span.get(topic, (t_ns, t_ns))
        span[topic] = (min(lo, t_ns), max(hi, t_ns))
    lines = [f"rins bag recover: {path}: kept {sum(counts.values())} messages from "
             f"{found.chunks_kept} intact chunks"
             + (f" ({found.unverified} without a CRC, unverifiable)" if found.unverified
                else "") + f"; wrote {target}"]
    for topic in sorted(counts):
        lo, hi = span.get(topic, (0, 0))
        lines.append(f"  kept  {topic}: {counts[topic]} messages, log time "
                     f"{lo * 1e-9:.3f} .. {hi * 1e-9:.3f} s")
    if not found.lost and not orphans:
        lines.append(f"  lost: nothing in the file ({found.end.reason}); messages the "
                     "recorder still held in memory are not in the file")
    last_kept = max((hi for _, hi in span.values()), default=0)
    lost_end = None
    for lost in found.lost:
        when = (f"log time {lost.start_ns * 1e-9:.3f} .. {lost.end_ns * 1e-9:.3f} s "
                f"({(lost.end_ns - lost.start_ns) * 1e-9:.3f} s)"
                if lost.start_ns is not None and lost.end_ns is not None else "span unknown")
        counted = ", ".join(f"{names.get(c, f'channel {c}')} {n}"
                            for c, n in sorted(lost.counted.items()))
        lines.append(f"  lost  chunk {lost.number} at byte {lost.offset}: {lost.reason}; "
                     f"{when}" + (f"; at least {counted} messages" if counted else ""))
        if lost.end_ns is not None:
            lost_end = max(lost_end or 0, lost.end_ns)
    for cid, n in sorted(orphans.items()):
        lines.append(f"  lost  {n} messages of channel {cid} ({names.get(cid, 'unknown')}): "
                     "its definition (schema or channel) was in a lost chunk")
    for ns in stacks_of_scenario(scenario):  # a stack recorded, none of it kept: said
        if not any(t.startswith(ns + "/") for t in counts):
            lines.append(f"  lost  stack {ns}: none of its messages is in what was kept (the "
                         "scenario names it; its data were in the lost part, or the "
                         "recorder had written none of it yet)")
    if lost_end is not None and lost_end > last_kept:
        lines.append(f"  time span lost: {(lost_end - last_kept) * 1e-9:.3f} s of log time "
                     "after the last kept message")
    return "\n".join(lines)


