"""``rins record`` between real processes over DDS: exact counts, equal messages, signals."""

from __future__ import annotations

import signal

import pytest
from rclpy.serialization import deserialize_message

from rins_nav.bag import reader
from rins_sim.world.scenario import load_scenario
from rins_testing import REPO_ROOT

TOPICS = ["/imu/data", "/encoder", "/truth"]


def start_recorder(children, tools, out, *extra):
    ready = out.parent / f"{out.name}.ready"
    rec = children(tools.rins_args("record", "--out", str(out), "--ready-file", str(ready),
                                   "--topics", *TOPICS, *extra))
    tools.wait_for_file(ready, 30.0, rec.proc)
    return rec


def stop(rec, sig, timeout_s=30.0):
    rec.proc.send_signal(sig)
    status = rec.proc.wait(timeout=timeout_s)
    err = rec.proc.stderr.read()
    assert status == 0, err
    assert "Traceback" not in err
    return err


def check_prefix(bag, peer, topic, n_min):
    """Every message of a topic is peer message k = 0, 1, ... in order; at least n_min."""
    _, datas = bag.raw(topic)
    assert len(datas) >= n_min, f"{topic}: {len(datas)} < {n_min}"
    cls = type(peer.message(topic, 0))
    for k, data in enumerate(datas):
        assert deserialize_message(data, cls) == peer.message(topic, k), (topic, k)
    return len(datas)


def test_recorded_run_has_exact_counts_and_equal_messages(tmp_path, children, tools, peer):
    out = tmp_path / "run"
    rec = start_recorder(children, tools, out, "--params", str(REPO_ROOT / "config" /
                                                                "default.yaml"),
                         "--set", "nav.mode=rins")
    pub = children(tools.peer_args("--count", "300", "--report-every", "100"))
    pub.wait_for(lambda line: line.startswith("DONE"), 60.0)
    err = stop(rec, signal.SIGINT)
    assert "stopped by SIGINT" in err and "900 messages" in err
    with reader.open_bag(out) as bag:
        assert {t: i.count for t, i in bag.topics.items()} == {t: 300 for t in TOPICS}
        for topic in TOPICS:
            assert check_prefix(bag, peer, topic, 300) == 300
        assert bag.scenario() == load_scenario(REPO_ROOT / "config" / "default.yaml")
        # Log times are the header stamps (simulation time).
        assert bag.start_ns == 1_000_000_000_000
        assert bag.end_ns == 1_000_000_000_000 + 299 * 5_000_000


@pytest.mark.parametrize("sig", [signal.SIGTERM])
def test_recorder_stopped_mid_run_keeps_everything_published_before(
        tmp_path, children, tools, peer, sig):
    out = tmp_path / "cut"
    rec = start_recorder(children, tools, out)
    pub = children(tools.peer_args("--count", "0", "--report-every", "25", "--rate", "1000"))
    pub.wait_for(lambda line: line == "MATCHED", 30.0)
    line = pub.wait_for(lambda line: line.startswith("PUBLISHED") and
                        int(line.split()[1]) >= 400, 60.0)
    published_before = int(line.split()[1])  # a lower bound: publishing goes on meanwhile
    stop(rec, sig)
    with reader.open_bag(out) as bag:
        counts = {t: check_prefix(bag, peer, t, published_before) for t in TOPICS}
    # The three topics are cut at about the same round: each topic's reader holds what DDS
    # had delivered to it when the signal came, independently of the others (a spread of
    # 2 rounds at 1000 rounds/s was seen in CI on two busy cores); 5 rounds is 5 ms.
    assert max(counts.values()) - min(counts.values()) <= 5, counts
    pub.close()


def test_record_refuses_an_existing_bag(tmp_path, children, tools):
    out = tmp_path / "exists"
    out.mkdir()
    rec = children(tools.rins_args("record", "--out", str(out), "--duration", "1"))
    assert rec.proc.wait(timeout=30) == 2
    err = rec.proc.stderr.read()
    assert err.strip() == (f"rins record: error: {out}: exists already; a bag is never "
                           "overwritten (choose a new --out directory)")
