"""Every process rins starts runs with LOCALHOST discovery; tests get their own domain."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from rins_sim.ros import env as ros_env
from rins_testing import child_env


def test_test_session_has_isolated_domain_and_localhost():
    domain = int(os.environ["ROS_DOMAIN_ID"])
    assert ros_env.TEST_DOMAIN_MIN <= domain <= ros_env.TEST_DOMAIN_MAX
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


@pytest.mark.parametrize("package", ["rins_sim.ros", "rins_nav.nodes.nav_node",
                                     "rins_nav.live.pipeline", "rins_nav.live.record"])
def test_importing_a_ros_layer_forces_localhost(package):
    """Every module that speaks DDS goes through the ROS layer, which forces loopback."""
    env = child_env(ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
    code = f"import {package}, os; print(os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "LOCALHOST"


def test_rcl_context_sees_the_forced_settings(ros_context):
    """rcl reads the variables at init: the context is on the test domain."""
    assert ros_context.get_domain_id() == int(os.environ["ROS_DOMAIN_ID"])


def test_test_domain_id_derivation(monkeypatch):
    monkeypatch.delenv(ros_env.TEST_DOMAIN_ENV, raising=False)
    ids = {ros_env.test_domain_id(pid) for pid in range(1000, 1400)}
    assert min(ids) == ros_env.TEST_DOMAIN_MIN and max(ids) == ros_env.TEST_DOMAIN_MAX
    monkeypatch.setenv(ros_env.TEST_DOMAIN_ENV, "42")
    assert ros_env.test_domain_id(worker=0) == 42
    # the parallel workers of one run: distinct ids, apart from other people's ids
    assert [ros_env.test_domain_id(worker=k) for k in range(5)] == [42, 82, 122, 162, 2]
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    assert ros_env.test_domain_id() == 82
    monkeypatch.setenv(ros_env.TEST_DOMAIN_ENV, "0")
    with pytest.raises(ValueError, match="RINS_TEST_DOMAIN_ID"):
        ros_env.test_domain_id()


def test_apply_overrides_a_given_mapping():
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert ros_env.apply(env) is env
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_a_test_domain_is_held_and_a_given_one_held_elsewhere_is_refused(monkeypatch):
    """Two test processes never share a domain: a derived id moves on, a given one is refused.

    (flock locks belong to an open file, so a second claim in this process meets the first
    as another process's would.)"""
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    monkeypatch.delenv("PYTEST_XDIST_TESTRUNUID", raising=False)
    monkeypatch.delenv(ros_env.TEST_DOMAIN_ENV, raising=False)
    env: dict[str, str] = {}
    first = ros_env.claim_test_domain(env)
    try:
        assert env["ROS_DOMAIN_ID"] == str(first.domain_id) and first.picked
        monkeypatch.setenv(ros_env.TEST_DOMAIN_ENV, str(first.domain_id))
        with pytest.raises(ros_env.DomainBusy) as busy:
            ros_env.claim_test_domain({})
        assert f"pid {os.getpid()}" in busy.value.holder
        # a derived id that is held moves on to a free one
        monkeypatch.delenv(ros_env.TEST_DOMAIN_ENV)
        span = ros_env.TEST_DOMAIN_MAX - ros_env.TEST_DOMAIN_MIN + 1
        monkeypatch.setattr(ros_env.os, "getpid",
                            lambda: (first.domain_id - ros_env.TEST_DOMAIN_MIN) % span + span)
        assert ros_env.test_domain_id() == first.domain_id
        second = ros_env.claim_test_domain({})
        assert second.domain_id != first.domain_id
        second.release()
    finally:
        first.release()
