"""``rins replay BAG``: navigate again from a recorded bag, live or offline.

Live (default)::

    rins replay bags/default --rate 5

publishes the recorded world streams of every stack in the bag (``imu/data``, ``encoder``,
``truth`` and, when recorded, ``joint_states`` in the root, ``/cins`` or ``/rins``
namespace; only the first three wait for subscribers), byte for byte as recorded, in
log-time order with their original timing scaled by ``--rate`` (``--rate 0``: as fast as
the subscribers take them), and ``/clock`` with the recorded time. It also stands in for the
world's ``imu`` and ``turntable`` nodes of each stack: nodes of those names serve the
recorded scenario's parameters, which a navigation node asks them for at start-up. So a
``nav_node`` started with any parameters (another ``nav.mode``, output rate or Earth model)
navigates the recorded data. Publishing starts once every data topic has
``--wait-subscribers`` matched subscriptions (reliable, keep-all: nothing is dropped).

Offline::

    rins replay bags/default --offline --out runs/replayed [--set nav.output_rate_hz=50.0]

re-navigates each stack straight from the bag through the same core functions as the nav
node, without DDS, and writes ``summary.json`` and ``errors.csv`` as ``rins sim`` does (one
subdirectory per stack when the bag has several).
"""

from __future__ import annotations

import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rins_nav import interrupt
from rins_nav.bag.reader import (
    ENCODER_TOPIC,
    IMU_TOPIC,
    STREAM_TYPES,
    TRUTH_TOPIC,
    Bag,
    choose_stacks,
    topic_in,
)
from rins_sim.errors import ConfigError
from rins_sim.ros import env as ros_env  # noqa: F401  (LOCALHOST discovery before rclpy starts)

#: The turntable's joint states (replayed when recorded, for viewers; nobody waits for them).
JOINT_STATES_TOPIC = "joint_states"
#: Wall-clock bound on waiting for publishers' data to be acknowledged at the end [s].
ACK_TIMEOUT_S = 60.0


# --- live ---------------------------------------------------------------------------------

@dataclass
class LiveResult:
    """What a live replay published.

    Attributes
    ----------
    counts : dict of str to int
        Messages per topic (``/clock`` included).
    wall_s : float
        Wall-clock time from the first to the last message published [s].
    span_s : float
        Recorded time span that was replayed [s].
    ack_s : float
        Wall-clock time then spent until the subscribers acknowledged everything [s].
    """

    counts: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0
    span_s: float = 0.0
    ack_s: float = 0.0


def _param_hosts(rclpy: Any, context: Any, bag: Bag, stacks: list[str],
                 params: Path | None) -> tuple[list[Any], tempfile.TemporaryDirectory | None]:
    """Nodes ``<ns>/turntable`` and ``<ns>/imu`` serving the scenario's parameters."""
    from rins_sim.ros import params as ros_params

    if params is None and bag.scenario_yaml is None:
        return [], None
    tmp = None
    if params is None:
        tmp = tempfile.TemporaryDirectory()
        params = Path(tmp.name) / "scenario.yaml"
        params.write_text(bag.scenario_yaml or "", encoding="utf-8")
    nodes = []
    for ns in stacks:
        for name, section in (("turntable", "turntable"), ("imu", "imu")):
            node = rclpy.create_node(name, namespace=ns or "/", context=context,
                                     cli_args=["--ros-args", "--params-file", str(params)])
            try:
                ros_params.declare_sections(node, {"shared": None, section: None})
            except ConfigError as exc:
                node.destroy_node()
                raise ConfigError(f"{params}: {exc}") from None
            nodes.append(node)
    return nodes, tmp


def replay_live(bag: Bag, *, rate: float = 1.0, stacks: list[str] | None = None,
                clock: bool = True, wait_subscribers: int = 1, wait_timeout_s: float = 60.0,
                params: Path | None = None, host_params: bool = True,
                log: Any = None) -> LiveResult:
    """Publish a bag's world streams with their recorded timing (module docstring).

    Parameters
    ----------
    bag : Bag
    rate : float
        Speed-up of the recorded timing; 0 publishes as fast as possible.
    stacks : list of str, optional
        Namespaces to replay (default every stack).
    clock : bool
        Publish ``/clock`` with the recorded time.
    wait_subscribers : int
        Matched subscriptions every data topic needs before publishing starts.
    wait_timeout_s : float
        Longest wait for them; then publishing starts anyway.
    params : Path, optional
        Scenario file for the parameter hosts, instead of the stored scenario.
    host_params : bool
        Serve the scenario's parameters as the ``imu`` and ``turntable`` nodes.
    log : callable, optional
        Progress messages (default: stderr).

    Returns
    -------
    LiveResult

    Raises
    ------
    BagError
        If the bag lacks a stream or a stack.
    """
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from rins_nav.live.record import STACK_TOPICS, message_class, sample_qos

    say = log or (lambda m: print(f"rins replay: {m}", file=sys.stderr, flush=True))
    chosen = choose_stacks(bag, stacks)
    topics: dict[str, str] = {}
    for ns in chosen:
        for name in (IMU_TOPIC, ENCODER_TOPIC, TRUTH_TOPIC):
            topic = topic_in(ns, name)
            if topic in bag.topics:
                topics[topic] = bag.require(topic, STREAM_TYPES[name]).msgtype
            elif name != TRUTH_TOPIC:
                bag.require(topic, STREAM_TYPES[name])
        joints = topic_in(ns, JOINT_STATES_TOPIC)  # for a 3-D view of the table, not waited for
        if joints in bag.topics:
            topics[joints] = bag.require(joints, STACK_TOPICS[JOINT_STATES_TOPIC]).msgtype
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    result = LiveResult()
    hosts: list[Any] = []
    tmp = None
    executor = None
    spinner = None
    stop = threading.Event()
    node = None
    try:
        node = rclpy.create_node("rins_replay", context=context)
        pubs = {t: node.create_publisher(message_class(m), t, sample_qos())
                for t, m in topics.items()}
        clock_pub = node.create_publisher(Clock, "/clock", 10) if clock else None
        if host_params:
            hosts, tmp = _param_hosts(rclpy, context, bag, chosen, params)
        executor = SingleThreadedExecutor(context=context)
        for n in [node, *hosts]:
            executor.add_node(n)

        def spin() -> None:
            while not stop.is_set() and context.ok():
                executor.spin_once(timeout_sec=0.05)

        spinner = threading.Thread(target=spin, name="rins-replay-spin", daemon=True)
        spinner.start()
        say(f"{bag.path}: {sum(bag.topics[t].count for t in topics)} messages on "
            f"{len(topics)} topics; waiting for {wait_subscribers} subscriber(s) per topic")
        deadline = time.monotonic() + wait_timeout_s
        waited = {t: p for t, p in pubs.items() if not t.endswith("/" + JOINT_STATES_TOPIC)}
        while any(p.get_subscription_count() < wait_subscribers for p in waited.values()):
            if time.monotonic() >= deadline:
                missing = [t for t, p in waited.items()
                           if p.get_subscription_count() < wait_subscribers]
                say(f"no {wait_subscribers} subscriber(s) after {wait_timeout_s:g} s on "
                    f"{', '.join(missing)}; publishing anyway")
                break
            interrupt.check()
            time.sleep(0.01)  # polling the graph; nothing is published yet
        counts = dict.fromkeys(topics, 0)
        clock_msg = Clock()
        last_clock = None
        t_first = None
        wall0 = time.monotonic()
        for topic, t_ns, data in bag.messages(list(topics)):
            if t_first is None:
                t_first = t_ns
            if rate > 0.0:
                lag = wall0 + (t_ns - t_first) * 1e-9 / rate - time.monotonic()
                if lag > 0.0:
                    time.sleep(lag)  # pacing: the recorded timing
            if clock_pub is not None and t_ns != last_clock:
                clock_msg.clock.sec, clock_msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
                clock_pub.publish(clock_msg)
                counts["/clock"] = counts.get("/clock", 0) + 1
                last_clock = t_ns
            pubs[topic].publish(bytes(data))
            counts[topic] += 1
            interrupt.check()  # a stop the signal handler could not raise where it landed
            result.span_s = (t_ns - t_first) * 1e-9
        result.wall_s = time.monotonic() - wall0
        result.counts = counts
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        result.ack_s = time.monotonic() - wall0 - result.wall_s
    finally:
        stop.set()
        if spinner is not None:
            spinner.join(timeout=5.0)
        if executor is not None:
            executor.shutdown()
        for n in hosts:
            n.destroy_node()
        if node is not None:
            node.destroy_node()
        context.try_shutdown()
        if tmp is not None:
            tmp.cleanup()
    return result


# --- the verb --------------------------------------------------------------------------------


