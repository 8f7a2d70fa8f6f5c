"""``rins bag info BAG``: what a bag holds: topics, types, counts, time span, scenario.

::

    rins bag info bags/default              # summary
    rins bag info bags/default --scenario   # and the stored scenario file, verbatim
    rins bag info bags/default --json       # machine-readable

No DDS; no message is decoded. What it reports is verified first: every CRC of the MCAP
(data section, summary, each chunk decompressed) and metadata.yaml against the copy the MCAP
stores; a damaged bag is a one-line error naming the file, the chunk and its topics, exit
status 2. A bag whose MCAP stores no CRCs (older writers) is described, and said to be
unverifiable.
"""

from __future__ import annotations

import datetime as _dt
from typing import Any

from rins_nav.bag import fastmcap
from rins_nav.bag.reader import Bag, stack_namespaces
from rins_sim.errors import BagError, ConfigError


def _iso(t_ns: int) -> str:
    t = _dt.datetime.fromtimestamp(t_ns / 1e9, tz=_dt.UTC)
    return t.isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _size(bag: Bag) -> int:
    return sum(p.stat().st_size for p in bag.files if p.exists())


def _scenario_summary(bag: Bag) -> dict[str, Any] | None:
    """Headline values of the stored scenario, per stack (``"/"`` for the root), or None."""
    if bag.scenario_yaml is None:
        return None
    stacks = sorted(stack_namespaces(bag)) or [""]
    out: dict[str, Any] = {}
    for ns in stacks:
        try:
            sc = bag.scenario(namespace=ns)
        except (BagError, ConfigError) as exc:
            return {"error": str(exc)}
        tt = sc.turntable
        out[ns or "/"] = {
            "duration_s": sc.world.duration_s, "epoch_s": sc.world.epoch_s,
            "trajectory": sc.world.trajectory, "earth_rotation": sc.world.earth_rotation,
            "latitude_deg": sc.world.latitude_deg, "scheme": tt.scheme, "axis": tt.axis,
            "rate_dps": tt.rate_dps, "imu_rate_hz": sc.imu.rate_hz,
            "imu_output": sc.imu.output, "encoder_rate_hz": tt.encoder_rate_hz,
            "nav_mode": sc.nav.mode, "output_rate_hz": sc.nav.output_rate_hz,
            "earth_model": sc.nav.earth_model,
        }
    return out


SIDE_TOPICS = ("/clock", "/diagnostics", "/rosout", "/parameter_events")
"""Topics that carry no run data: the time base and the nodes' health and logs."""


def describe(bag: Bag) -> dict[str, Any]:
    """The information ``rins bag info`` shows, as plain JSON types.

    A topic's rate is its message count over its own time span (from the MCAP message
    indexes; the bag's span when the file has none). The duration is the span of the data
    topics (not :data:`SIDE_TOPICS`); ``bag_span_s`` is the whole bag's.
    """
    span = bag.duration_s
    spans = None
    if bag.storage == "mcap" and all(p.suffix == ".mcap" for p in bag.files):
        spans = fastmcap.topic_spans(bag.files)
    topics = []
    for t in bag.topics.values():
        first, last = (spans or {}).get(t.name, (bag.start_ns, bag.end_ns))
        t_span = (last - first) * 1e-9
        rate = (t.count - 1) / t_span if t.count > 1 and t_span > 0 else None
        topics.append({"name": t.name, "type": t.msgtype, "count": t.count,
                       "rate_hz": rate, "first_ns": first, "last_ns": last,
                       "definition_stored": bool(t.definition), "known": t.known})
    # The run is its data: /clock and /diagnostics go on while a pipeline stops (a 10 s run
    # showed as 151 s), so they do not set the duration; the bag's whole span is kept too.
    data = [t for t in topics if t["name"] not in SIDE_TOPICS and t["count"]]
    side_after = sorted(t["name"] for t in topics if t["name"] in SIDE_TOPICS and data
                        and t["count"] and t["last_ns"] > max(d["last_ns"] for d in data))
    start_ns, end_ns = bag.start_ns, bag.end_ns
    if data and spans is not None:
        start_ns = min(t["first_ns"] for t in data)
        end_ns = max(t["last_ns"] for t in data)
        span = (end_ns - start_ns) * 1e-9
    checks = {name: {"data_crc": c.data_crc, "summary_crc": c.summary_crc,
                     "chunks": c.chunks, "chunks_with_crc": c.chunks_with_crc,
                     "verified": c.complete}
              for name, c in bag.checks.items()}
    return {
        "path": str(bag.path), "storage": bag.storage, "integrity": checks, "version": bag.version,
        "files": [p.name for p in bag.files], "size_bytes": _size(bag),
        "messages": bag.message_count, "start_ns": start_ns, "end_ns": end_ns,
        "duration_s": span, "bag_start_ns": bag.start_ns, "bag_end_ns": bag.end_ns,
        "bag_span_s": bag.duration_s, "after_the_data": side_after,
        "topics": topics, "scenario_source": bag.scenario_source,
        "scenario": _scenario_summary(bag),
    }


def format_text(info: dict[str, Any]) -> str:
    """Human-readable form of :func:`describe`."""
    lines = [
        f"bag:       {info['path']}",
        f"storage:   {info['storage']} (rosbag2 metadata version {info['version']}), "
        f"{', '.join(info['files'])}, {info['size_bytes'] / 1e6:.2f} MB",
        f"messages:  {info['messages']}",
    ]
    for name, c in info["integrity"].items():
        if c["verified"]:
            lines.append(f"integrity: {name}: every CRC verified (data section, summary, "
                         f"{c['chunks']} chunks)")
        else:
            lines.append(f"integrity: {name}: NOT verifiable: stores no CRC for "
                         + ", ".join(w for w, ok in (
                             ("the data section", c["data_crc"]),
                             ("the summary", c["summary_crc"]),
                             (f"{c['chunks'] - c['chunks_with_crc']} of {c['chunks']} chunks",
                              c["chunks_with_crc"] == c["chunks"])) if not ok)
                         + " (written by an older writer)")
    if info["messages"]:
        lines.append(f"duration:  {info['duration_s']:.3f} s  ({_iso(info['start_ns'])} .. "
                     f"{_iso(info['end_ns'])})")
        if info["after_the_data"]:
            lines.append(f"           {', '.join(info['after_the_data'])} recorded after the "
                         f"data's end: the bag spans {info['bag_span_s']:.3f} s (to "
                         f"{_iso(info['bag_end_ns'])})")
    lines.append("topics:")
    width = max([len(t["name"]) for t in info["topics"]] + [5])
    twidth = max([len(t["type"]) for t in info["topics"]] + [4])
    for t in sorted(info["topics"], key=lambda t: t["name"]):
        rate = f"{t['rate_hz']:9.2f} Hz" if t["rate_hz"] is not None else " " * 12
        flags = "" if t["known"] else "  (unknown type: no usable definition)"
        lines.append(f"  {t['name']:<{width}}  {t['type']:<{twidth}}  {t['count']:>8} msgs"
                     f"  {rate}{flags}")
    if not info["topics"]:
        lines.append("  (none)")
    stacks = info["scenario"]
    if stacks is None:
        lines.append("scenario:  none stored")
    elif "error" in stacks:
        lines.append(f"scenario:  {info['scenario_source']}: invalid: {stacks['error']}")
    else:
        lines.append(f"scenario:  {info['scenario_source']}")
        first = next(iter(stacks.values()))
        rotation = "on" if first["earth_rotation"] else "off"
        lines.append(
            f"  {first['duration_s']:g} s from epoch {first['epoch_s']:g} s, "
            f"{first['trajectory']} at {first['latitude_deg']:g} deg, Earth rotation {rotation}")
        for ns, sc in stacks.items():
            table = ("no table (IMU fixed to the body)" if sc["scheme"] == "none" else
                     f"table {sc['scheme']} about {sc['axis']} at {sc['rate_dps']:g} deg/s")
            lines.append(
                f"  {ns}: {table}, encoder {sc['encoder_rate_hz']:g} Hz; IMU "
                f"{sc['imu_rate_hz']:g} Hz ({sc['imu_output']}); nav {sc['nav_mode']}, output "
                f"{sc['output_rate_hz']:g} Hz, Earth model {sc['earth_model']}")
    return "\n".join(lines)


