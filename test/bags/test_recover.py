"""``rins bag recover`` and bounded loss: a SIGKILLed recorder, truncated files, refusals."""

from __future__ import annotations

import shutil
import signal
import time

import pytest
from rclpy.serialization import deserialize_message

from rins_nav.bag import integrity, reader
from rins_nav.bag.writer import BagWriter
from rins_nav.live.record import FLUSH_PERIOD_S
from rins_testing import bagfuzz

TOPICS = ["/imu/data", "/encoder", "/truth"]
#: Delivery and scheduling latency allowed on top of the flush period [s].
MARGIN_S = 1.0
RATE = 200  # rounds per second (one message per topic each)


def test_sigkilled_recorder_loses_at_most_the_flush_period(tmp_path, children, tools, peer):
    out = tmp_path / "killed"
    ready = tmp_path / "killed.ready"
    rec = children(tools.rins_args("record", "--out", str(out), "--ready-file", str(ready),
                                   "--topics", *TOPICS))
    tools.wait_for_file(ready, 30.0, rec.proc)
    pub = children(tools.peer_args("--count", "0", "--report-every", "10",
                                   "--rate", str(RATE)))
    pub.wait_for(lambda line: line == "MATCHED", 30.0)
    seen: list[tuple[float, int]] = []  # (when the test read it, rounds published by then)
    pub.wait_for(lambda line: line.startswith("PUBLISHED")
                 and bool(seen.append((time.monotonic(), int(line.split()[1]))))
                 or seen[-1][0] - seen[0][0] > 3.0 + FLUSH_PERIOD_S + MARGIN_S, 90.0)
    rec.proc.send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    assert rec.proc.wait(timeout=10) == -signal.SIGKILL
    pub.close()
    assert not (out / "metadata.yaml").exists()
    # Every round published (read by the test) this long before the kill must be there.
    old_enough = max(k for t, k in seen if t <= killed_at - FLUSH_PERIOD_S - MARGIN_S)
    assert old_enough >= RATE  # at least a second's worth, or the test proves nothing

    status, stdout, err = bagfuzz.run_cli(["bag", "recover", str(out)])
    assert status == 0, err
    assert "kept" in stdout and "Traceback" not in err
    with reader.open_bag(out) as bag:
        kept = {}
        for topic in TOPICS:
            _, datas = bag.raw(topic)
            cls = type(peer.message(topic, 0))
            for k, data in enumerate(datas):
                assert deserialize_message(data, cls) == peer.message(topic, k), (topic, k)
            kept[topic] = len(datas)
    assert min(kept.values()) >= old_enough, (kept, old_enough)
    published = seen[-1][1]
    print(f"published about {published} rounds before the kill, {old_enough} of them more "
          f"than {FLUSH_PERIOD_S + MARGIN_S:g} s before; recovered {kept}; lost about "
          f"{(published - min(kept.values())) / RATE:.2f} s")


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    path = tmp_path_factory.mktemp("recover") / "clean"
    return bagfuzz.make_clean_bag(path, duration_s=4.0, chunk_size=1 << 14)


def _cut_inside_a_chunk(data: bytes, fraction: float) -> int:
    """A cut in the middle of the chunk record nearest ``fraction`` of the file (a writer
    killed while writing a chunk), whatever the bag's exact sizes."""
    chunks = [r for r in integrity.scan(data, integrity.ScanEnd()) if r.opcode == 0x06]
    target = fraction * len(data)
    rec = min(chunks, key=lambda r: abs((r.offset + r.end) / 2 - target))
    return (rec.offset + rec.end) // 2


def _killed_copy(clean, dest, cut):
    dest.mkdir()
    data = (clean / "clean.mcap").read_bytes()
    (dest / f"{dest.name}.mcap").write_bytes(data[:cut])
    shutil.copy(clean / "scenario.yaml", dest / "scenario.yaml")
    return dest


@pytest.mark.parametrize("fraction", [0.3, 0.55, 0.8])
def test_recover_keeps_every_complete_chunk_of_a_cut_file(clean, tmp_path, fraction):
    cut = _cut_inside_a_chunk((clean / "clean.mcap").read_bytes(), fraction)
    bag = _killed_copy(clean, tmp_path / "cut", cut)
    status, stdout, err = bagfuzz.run_cli(["bag", "recover", str(bag)])
    assert status == 0, err
    assert "lost  chunk" in stdout and "truncated" in stdout
    assert (bag / "cut.mcap.orig").is_file()
    status, _, err = bagfuzz.run_cli(["bag", "info", str(bag)])
    assert status == 0, err
    with reader.open_bag(clean) as full, reader.open_bag(bag) as got:
        assert got.scenario_yaml == full.scenario_yaml
        assert got.checks["cut.mcap"].complete
        total = 0
        for topic in got.topics:
            t_full, d_full = full.raw(topic)
            t_got, d_got = got.raw(topic)
            assert d_got == d_full[:len(d_got)]  # a prefix, message for message
            assert list(t_got) == list(t_full[:len(t_got)])
            total += len(d_got)
        assert 0 < total < full.message_count


def test_recover_to_another_directory_leaves_the_original(clean, tmp_path):
    size = (clean / "clean.mcap").stat().st_size
    bag = _killed_copy(clean, tmp_path / "cut", size // 2)
    before = (bag / "cut.mcap").read_bytes()
    status, _, err = bagfuzz.run_cli(["bag", "recover", str(bag), "--out",
                                      str(tmp_path / "new")])
    assert status == 0, err
    assert (bag / "cut.mcap").read_bytes() == before
    with reader.open_bag(tmp_path / "new") as got:
        assert got.message_count > 0


def test_recover_refuses_when_nothing_is_recoverable(clean, tmp_path):
    bag = _killed_copy(clean, tmp_path / "stub", 200)
    status, _, err = bagfuzz.run_cli(["bag", "recover", str(bag)])
    assert status == 2
    assert err.count("\n") == 1 and "nothing is recoverable" in err
    status, _, err = bagfuzz.run_cli(["bag", "recover", str(clean)])
    assert status == 2 and "complete and intact; nothing to recover" in err


def test_a_timed_flush_puts_each_chunk_in_the_file_before_close(tmp_path):
    from rins_nav.bag.recover import scan_file

    w = BagWriter(tmp_path / "open", flush_period_s=0.0).open()
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    for k in range(5):
        w.write("/clock", k, b"\x00\x01\x00\x00" + k.to_bytes(4, "little") + bytes(4))
    w.flush_due()  # what the recorder's loop calls: the last message's chunk is due too
    found = scan_file(tmp_path / "open" / "open.mcap")  # the writer is still open
    assert [t for _, t, _ in found.messages] == [0, 1, 2, 3, 4]
    assert found.chunks_kept == 3 and not found.lost  # (0, 1), (2, 3), (4)
    w.close()


def _unfinished(clean) -> tuple[bytes, list]:
    """The clean file cut after its last chunk (a killed writer's, every chunk complete)."""
    data = (clean / "clean.mcap").read_bytes()
    chunks = [r for r in integrity.scan(data, integrity.ScanEnd()) if r.opcode == 0x06]
    assert len(chunks) >= 5
    return data[:chunks[-1].end], chunks


def _recovered(clean, tmp_path, data: bytes):
    bag = tmp_path / "bad"
    bag.mkdir()
    (bag / "bad.mcap").write_bytes(data)
    shutil.copy(clean / "scenario.yaml", bag / "scenario.yaml")
    status, stdout, err = bagfuzz.run_cli(["bag", "recover", str(bag)])
    assert status == 0 and "Traceback" not in err, err
    return bag, stdout


def _messages(path) -> dict[str, list[tuple[int, bytes]]]:
    with reader.open_bag(path) as bag:
        out = {}
        for topic in bag.topics:
            times, datas = bag.raw(topic)
            out[topic] = list(zip(times.tolist(), datas, strict=True))
        return out


@pytest.mark.parametrize("damage", ["past the file", "short by 100 bytes"])
def test_a_damaged_chunk_length_loses_that_chunk_only_and_says_so(clean, tmp_path, damage):
    """A chunk's length field damaged (issue 25: 14 of 18,378 messages kept, the 13 intact
    chunks after it dropped unsaid): the walk resumes at the next intact chunk; everything
    but the damaged chunk is kept, and the report names the damaged bytes."""
    data, chunks = _unfinished(clean)
    k = len(chunks) // 2
    bad = bytearray(data)
    length = integrity.u64(data, chunks[k].offset + 1)
    new = (1 << 40) if damage == "past the file" else length - 100
    bad[chunks[k].offset + 1:chunks[k].offset + 9] = new.to_bytes(8, "little")
    whole = tmp_path / "whole"
    whole.mkdir()
    (whole / "whole.mcap").write_bytes(data)
    shutil.copy(clean / "scenario.yaml", whole / "scenario.yaml")
    assert bagfuzz.run_cli(["bag", "recover", str(whole)])[0] == 0
    bag, stdout = _recovered(clean, tmp_path, bytes(bad))
    assert "damaged record" in stdout and "the walk resumed at the next intact chunk" in stdout
    assert f"lost  chunk {k} " in stdout, stdout
    full, got = _messages(whole), _messages(bag)
    missing = sum(len(full[t]) - len(got.get(t, [])) for t in full)
    assert 0 < missing < sum(len(v) for v in full.values()) / 4  # one chunk's worth
    for topic, msgs in full.items():  # the chunks after the damaged one are all there
        assert got[topic][-1] == msgs[-1], topic
        assert set(got[topic]) <= set(msgs)


def test_a_chunk_duplicated_in_place_is_kept_once_and_said(clean, tmp_path):
    data, chunks = _unfinished(clean)
    k = len(chunks) // 3
    rec = chunks[k]
    doubled = data[:rec.end] + data[rec.offset:rec.end] + data[rec.end:]
    whole = tmp_path / "whole"
    whole.mkdir()
    (whole / "whole.mcap").write_bytes(data)
    shutil.copy(clean / "scenario.yaml", whole / "scenario.yaml")
    assert bagfuzz.run_cli(["bag", "recover", str(whole)])[0] == 0
    bag, stdout = _recovered(clean, tmp_path, doubled)
    assert f"a duplicate of chunk {k} (the same time span, size and CRC)" in stdout, stdout
    assert _messages(bag) == _messages(whole)  # no message twice, none lost


def test_a_stack_the_scenario_names_but_nothing_kept_holds_is_said(clean, tmp_path):
    """A recorder killed 2.5 s in kept nothing of /rins, and neither recover nor replay said
    so (issue 25): a stack that the stored scenario names and no kept topic belongs to is a
    'lost stack' line of the report."""
    from collections import Counter

    from rins_nav.bag import recover as rec
    from rins_testing import REPO_ROOT

    two = (REPO_ROOT / "bags" / "default" / "scenario.yaml").read_text()
    assert rec.stacks_of_scenario(two) == ["/cins", "/rins"]
    data, _ = _unfinished(clean)
    path = tmp_path / "one.mcap"
    path.write_bytes(data)
    found = rec.scan_file(path)
    names = {cid: "/cins" + ch[0] for cid, ch in found.channels.items()}  # as if /cins only
    counts = Counter(names[cid] for cid, _, _ in found.messages)
    text = rec._report(path, found, found.messages, dict(counts), Counter(), names, tmp_path,
                       two)
    assert "lost  stack /rins: none of its messages is in what was kept" in text, text
    assert "lost  stack /cins" not in text
