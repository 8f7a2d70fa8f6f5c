"""Session-wide test setup for rins.

Every test process runs with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a
``ROS_DOMAIN_ID`` of its own, set here before anything creates a ROS context: derived from
the process id (1..200), or ``RINS_TEST_DOMAIN_ID``; worker K of a parallel run
(pytest-xdist, as ``./run-tests`` starts it) adds K * 40, and each process holds its domain
with a lock for its lifetime, so neither two workers nor two concurrent runs share one
(:func:`rins_sim.ros.env.claim_test_domain`). Child processes started with
:func:`rins_testing.child_env` inherit both.

Fixtures: ``ros_context`` (a private, initialised ``rclpy.Context``) and ``ros_node`` (a node
in it). Helpers to import in tests: ``from rins_testing import spin_until, child_env``.
"""

from __future__ import annotations

import os

import pytest

from rins_sim.ros import env as ros_env

ros_env.apply_test()  # provisional; pytest_configure holds the final one
_DOMAIN_LOCK: ros_env.DomainLock | None = None


def _is_xdist_controller(config: pytest.Config) -> bool:
    return bool(getattr(config.option, "numprocesses", None)) and not hasattr(
        config, "workerinput")


def pytest_configure(config: pytest.Config) -> None:
    """Hold this process's test domain (the controller of a parallel run runs no test)."""
    global _DOMAIN_LOCK
    if _is_xdist_controller(config) or _DOMAIN_LOCK is not None:
        return
    try:
        _DOMAIN_LOCK = ros_env.claim_test_domain()
    except ros_env.DomainBusy as exc:
        pytest.exit(f"rins: ROS_DOMAIN_ID {exc.domain_id} (from {ros_env.TEST_DOMAIN_ENV}) is "
                    f"held by another test run ({exc.holder}); choose another id", returncode=2)
    except ValueError as exc:
        pytest.exit(f"rins: {exc}", returncode=2)


def pytest_report_header(config: pytest.Config) -> str:
    if _is_xdist_controller(config):
        given = os.environ.get(ros_env.TEST_DOMAIN_ENV)
        return (f"rins: parallel run; worker K holds ROS_DOMAIN_ID "
                f"{given or 'derived from the run'} + K * {ros_env.TEST_WORKER_STRIDE} "
                f"(in {ros_env.TEST_DOMAIN_MIN}..{ros_env.TEST_DOMAIN_MAX}), "
                f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")
    return (
        f"rins: ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}"
    )


@pytest.fixture
def ros_context():
    """An initialised private ``rclpy.Context``, shut down after the test."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def ros_node(ros_context, request):
    """A node in the test's private context, destroyed after the test."""
    import rclpy

    name = "rins_test_" + "".join(c if c.isalnum() else "_" for c in request.node.name)[:60]
    node = rclpy.create_node(name, context=ros_context)
    try:
        yield node
    finally:
        node.destroy_node()


@pytest.fixture
def spawn():
    """Start child processes (``subprocess.Popen`` arguments) that end with the test.

    On teardown each one still running gets SIGINT, then SIGTERM, then SIGKILL after
    bounded waits, so a failing test leaves no process behind.
    """
    import signal
    import subprocess

    procs: list[subprocess.Popen] = []

    def start(*args, **kwargs) -> subprocess.Popen:
        proc = subprocess.Popen(*args, **kwargs)
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        for sig, wait_s in ((signal.SIGINT, 20.0), (signal.SIGTERM, 10.0), (signal.SIGKILL, 10.0)):
            if proc.poll() is not None:
                break
            proc.send_signal(sig)
            try:
                proc.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
