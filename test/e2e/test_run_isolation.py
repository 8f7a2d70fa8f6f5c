"""Two pipelines on one machine never see each other's data (issue 10).

``rins run`` holds a ROS domain of its own (an flock'd file per domain id, inherited by its
children) and refuses a stack topic with a publisher that is not its own.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from rins_msgs.msg import NavError
from rins_nav.core.offline import run_offline
from rins_nav.live.pipeline import stack_scenario
from rins_sim.ros import env as ros_env
from rins_sim.ros.node import output_qos
from rins_sim.world.scenario import load_scenario
from rins_testing import INSTALL, REPO_ROOT, child_env
from rins_testing.pipeline import compare_rows, wait_until

RINS = str(INSTALL / "rins_nav" / "lib" / "rins_nav" / "rins")
PAPER = REPO_ROOT / "config" / "paper"


def _env_without_domain() -> dict[str, str]:
    env = child_env()
    env.pop("ROS_DOMAIN_ID", None)
    return env


def test_a_picked_domain_is_held_until_every_holder_has_ended(tmp_path):
    a = ros_env.claim_domain(None, "test a")
    b = ros_env.claim_domain(None, "test b")
    assert ros_env.RUN_DOMAIN_MIN <= a.domain_id <= ros_env.RUN_DOMAIN_MAX
    assert a.domain_id != b.domain_id and a.picked
    with pytest.raises(ros_env.DomainBusy, match="test a"):
        ros_env.claim_domain(a.domain_id, "test c")
    # a child that inherits the lock keeps the domain held after this process lets go
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE, pass_fds=(a.fd,))
    try:
        a.release()
        with pytest.raises(ros_env.DomainBusy):
            ros_env.claim_domain(a.domain_id, "test c")
    finally:
        child.communicate(b"", timeout=30)
    c = ros_env.claim_domain(a.domain_id, "test c")
    assert c.domain_id == a.domain_id and not c.picked
    c.release()
    b.release()


def test_an_explicit_domain_held_by_another_pipeline_is_refused(tmp_path):
    held = ros_env.claim_domain(None, "rins run, pid 4242 (the test)")
    try:
        for args, env in (([f"--domain-id={held.domain_id}"], _env_without_domain()),
                          ([], {**_env_without_domain(), "ROS_DOMAIN_ID": str(held.domain_id)})):
            proc = subprocess.run([RINS, "run", "--log-dir", str(tmp_path / "log"), *args],
                                  capture_output=True, text=True, env=env, cwd=REPO_ROOT,
                                  timeout=60)
            assert proc.returncode == 2, proc.stderr
            lines = proc.stderr.strip().splitlines()
            assert len(lines) == 1, proc.stderr
            assert f"ROS domain {held.domain_id} is held by another rins pipeline" in lines[0]
            assert "pid 4242 (the test)" in lines[0]
        proc = subprocess.run([RINS, "run", "--domain-id", "233"], capture_output=True,
                              text=True, env=_env_without_domain(), cwd=REPO_ROOT, timeout=60)
        assert proc.returncode == 2 and "not a ROS domain id in [0, 232]" in proc.stderr
    finally:
        held.release()
    assert not (tmp_path / "log").exists()  # refused before anything started


class _DomainListener:
    """The navigation errors of both stacks, in one ROS domain (a private context)."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f"rins_test_listener_{domain_id}", context=self.context)
        self.errors: dict[str, dict[int, NavError]] = {"cins": {}, "rins": {}}
        for m in self.errors:
            self.node.create_subscription(
                NavError, f"/{m}/nav/error",
                lambda msg, m=m: self.errors[m].__setitem__(msg.imu_samples, msg), output_qos())
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def test_two_concurrent_runs_each_equal_their_own_rins_sim(tmp_path):
    """Two ``rins run`` at once, default domain choice, different scenarios (gyro bias and
    accelerometer bias): each picks its own domain, and every error row of each stack equals
    that scenario's ``rins sim`` to 1e-9 relative."""
    duration = 4.0
    cases = [PAPER / "gyro_bias_rins.yaml", PAPER / "accel_bias_rins.yaml"]
    procs, listeners = [], []
    try:
        for i, case in enumerate(cases):
            procs.append(subprocess.Popen(
                [RINS, "run", "--params", str(case), "--duration", repr(duration), "--rate",
                 "5", "--quiet", "--log-dir", str(tmp_path / f"log{i}")],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                env=_env_without_domain(), cwd=REPO_ROOT))
        domains = []
        for p in procs:
            header = p.stdout.readline()
            m = re.search(r"ROS domain (\d+) \(picked\)", header)
            assert m, header
            domains.append(int(m.group(1)))
            listeners.append(_DomainListener(domains[-1]))
        assert domains[0] != domains[1]
        outs = []
        for p in procs:
            def ended(p=p) -> bool:
                for lis in listeners:
                    lis.executor.spin_once(timeout_sec=0.02)
                return p.poll() is not None

            wait_until(ended, 180.0, "rins run to end", poll_s=0.0)
            outs.append(p.stdout.read())
        for p, out in zip(procs, outs, strict=True):
            assert p.returncode == 0, out
            assert "rej" not in out
        overrides = [f"shared.duration_s={duration!r}"]
        finals = []
        for case, lis in zip(cases, listeners, strict=True):
            for mode in ("cins", "rins"):
                sc = stack_scenario(load_scenario(case, overrides), mode, case, overrides)
                off = run_offline(sc)
                rows = len({*off.k.tolist(), sc.n_imu_samples})

                def complete(lis=lis, mode=mode, rows=rows) -> bool:
                    lis.executor.spin_once(timeout_sec=0.05)
                    return len(lis.errors[mode]) == rows

                wait_until(complete, 20.0, f"{rows} rows of {mode} from {case.name}",
                           poll_s=0.0)
                assert compare_rows(lis.errors[mode], off) <= 1e-9
                finals.append(off.final.position_m[0])
        # the two scenarios' results differ: a mixed run could not match both
        assert abs(finals[1][0] - finals[3][0]) > 1e-6
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
        for lis in listeners:
            lis.close()


class _Graph:
    """A node's discovery cache as ``foreign_publishers`` reads it."""

    def __init__(self, names):
        self.names = names

    def get_publishers_info_by_topic(self, topic):
        from types import SimpleNamespace

        return [SimpleNamespace(node_namespace=ns, node_name=n)
                for ns, n in self.names.get(topic, [])]


def _bare_pipeline():
    from types import SimpleNamespace

    from rins_nav.live.pipeline import Pipeline

    p = Pipeline.__new__(Pipeline)  # only the check's state
    p.state = {"rins": SimpleNamespace(ns="/rins")}
    p.sim_time = False
    p.domain = SimpleNamespace(domain_id=7)
    p._last_foreign_check = 0.0
    p._foreign_seen = None
    return p


def test_the_foreign_check_waits_for_a_node_name_then_names_what_it_knows(monkeypatch):
    """An endpoint discovered before its node's name: no refusal within the wait (so that
    it can name the node), then a refusal all the same; a named one is refused at once."""
    from rins_nav.live import pipeline as pl
    from rins_sim.ros.node import UNKNOWN_NODE

    own = ("/rins", "imu")
    unknown = ("_NODE_NAMESPACE_UNKNOWN_", "_NODE_NAME_UNKNOWN_")
    p = _bare_pipeline()
    assert p._check_foreign(_Graph({"/rins/imu/data": [own]}), now=True)
    graph = _Graph({"/rins/imu/data": [own, unknown]})
    assert not p._check_foreign(graph, now=True)
    assert not p._check_foreign(graph)  # looked at again on the next spin, still waiting
    monkeypatch.setattr(pl, "FOREIGN_NAME_WAIT_S", 0.0)
    with pytest.raises(pl.ForeignPublisher) as e:
        p._check_foreign(graph)
    assert f"/rins/imu/data has 2 publishers (/rins/imu, {UNKNOWN_NODE})" in str(e.value)
    assert "domain 7" in str(e.value)
    monkeypatch.setattr(pl, "FOREIGN_NAME_WAIT_S", 60.0)
    p = _bare_pipeline()
    with pytest.raises(pl.ForeignPublisher, match="/other/talker"):
        p._check_foreign(_Graph({"/rins/truth": [("/rins", "imu"), ("/other", "talker")]}),
                         now=True)


def test_a_foreign_publisher_on_a_stack_topic_stops_the_run(ros_node, tmp_path):
    """A process of the same domain publishing on ``/rins/imu/data``: the run stops before
    the clock starts, exit 1, one line naming the topic and the publishers."""
    from sensor_msgs.msg import Imu

    pub = ros_node.create_publisher(Imu, "/rins/imu/data", 10)
    try:
        proc = subprocess.Popen(
            [RINS, "run", "--params", str(PAPER / "gyro_bias_rins.yaml"), "--duration", "2",
             "--rate", "5", "--quiet", "--log-dir", str(tmp_path / "log")],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_env(),
            cwd=REPO_ROOT)
        try:
            out, err = proc.communicate(timeout=180)
        finally:
            if proc.poll() is None:
                proc.kill()  # its nodes die with it
                proc.wait(timeout=30)
    finally:
        ros_node.destroy_publisher(pub)
    assert proc.returncode == 1, out + err
    line = [ln for ln in err.splitlines() if ln.startswith("rins run: error:")]
    assert len(line) == 1, err
    assert "/rins/imu/data has 2 publishers" in line[0]
    assert ros_node.get_name() in line[0]
    assert "final" not in out
