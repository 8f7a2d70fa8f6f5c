"""``rins record``: record the pipeline's topics into a rins bag (rosbag2, MCAP).

A recorder node subscribes to the topics with reliable, keep-all QoS (best effort only for
a topic whose publishers offer nothing better) and writes each message as it arrives, as
the CDR bytes the middleware delivered (``raw`` subscriptions: no re-serialization). The
log time of a message is its header stamp (simulation time), so that the bag plays back
with the original timing. The scenario (``--params``, ``--set``) is stored with the bag.

The recorder stops on SIGINT or SIGTERM, after ``--duration`` seconds, or after
``--idle-timeout`` seconds without a message. It then keeps taking messages until every
topic's queue has been found empty a little after the stop (:data:`IN_FLIGHT_S`; a backlog
and what was still in flight when the signal came are recorded, bounded by
:data:`DRAIN_MAX_S`), writes the MCAP summary and metadata.yaml, and exits 0.

Bounded loss: the bag's open MCAP chunk is closed and written to disk (``fsync``) at least
every :data:`FLUSH_PERIOD_S` (as well as at 1 MiB), and the stacks' scenario is written to
``scenario.yaml`` as soon as every node has reported its parameters, so a recorder killed by
SIGKILL or a power loss loses about the last second: ``rins bag recover DIR`` makes a valid
bag of the rest.

Starting a recording before the publishers (as ``rins run --record`` does): run
``rins record ... --ready-file F`` and wait for ``F`` to exist; it is written once every
subscription exists. Publishers with volatile durability must still wait until the
recorder's subscriptions are matched before publishing (the rins nodes wait for their
subscribers), and wait for their data to be acknowledged before exiting.
"""

from __future__ import annotations

import datetime as _dt
import importlib
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rins_nav.bag import typestore as types
from rins_nav.bag.writer import SAMPLE_QOS, BagWriter, stamp_ns
from rins_sim.errors import BagError, ConfigError
from rins_sim.ros import env as ros_env  # noqa: F401  (LOCALHOST discovery before rclpy starts)
from rins_sim.ros.node import data_qos

#: Topics of one simulated stack, relative to its namespace (docs/architecture.md).
STACK_TOPICS: dict[str, str] = {
    "imu/data": "sensor_msgs/msg/Imu",
    "encoder": "rins_msgs/msg/EncoderReading",
    "truth": "rins_msgs/msg/NavState",
    "nav/state": "rins_msgs/msg/NavState",
    "nav/error": "rins_msgs/msg/NavError",
    "nav/odometry": "nav_msgs/msg/Odometry",
    "nav/fix": "sensor_msgs/msg/NavSatFix",
    "nav/filter": "rins_msgs/msg/FilterState",
    "joint_states": "sensor_msgs/msg/JointState",
}
#: Namespaces of the stacks: a single-stack run in the root, ``rins run``'s two stacks.
STACK_NAMESPACES: tuple[str, ...] = ("", "/cins", "/rins")
#: Every topic of the live pipeline and its type. A topic nobody publishes on is left out
#: of the bag (topics are added to the bag with their first message).
PIPELINE_TOPICS: dict[str, str] = {
    **{f"{ns}/{name}": t for ns in STACK_NAMESPACES for name, t in STACK_TOPICS.items()},
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/clock": "rosgraph_msgs/msg/Clock",
}

#: After a stop request, a topic is complete once its queue was found empty this long after
#: the request, or it had no message for this long (delivery in flight) [s].
IN_FLIGHT_S = 0.25
#: The open chunk is written to disk at least this often [s] (bounded loss on SIGKILL).
FLUSH_PERIOD_S = 1.0
#: Longest time spent taking queued and in-flight messages after a stop request [s].
DRAIN_MAX_S = 30.0
#: Period of the graph checks (types of discovered topics, publishers' QoS) [s].
GRAPH_PERIOD_S = 0.5
#: Period of the checks while world subscriptions wait for the navigation outputs [s].
NAV_FIRST_PERIOD_S = 0.02
#: World topics of a stack (what the simulator nodes publish, waiting for subscribers), and
#: the navigation outputs (published at once to whoever is matched).
WORLD_TOPICS: tuple[str, ...] = ("/imu/data", "/encoder", "/truth", "/joint_states")
NAV_TOPICS: tuple[str, ...] = ("nav/state", "nav/error", "nav/odometry", "nav/fix")


def default_out_dir() -> Path:
    """``rins_bag_YYYYmmdd-HHMMSS`` in the working directory."""
    return Path(f"rins_bag_{_dt.datetime.now():%Y%m%d-%H%M%S}")


def sample_qos(best_effort: bool = False, transient_local: bool = False) -> Any:
    """The recorder's QoS: the sample streams' own (:func:`rins_sim.ros.node.data_qos`)."""
    return data_qos(best_effort, transient_local)


def is_nav_output(topic: str) -> bool:
    """Whether a topic is a navigation output (``<ns>/nav/state``, ``/error``, ...)."""
    return any(topic == f"/{name}" or topic.endswith(f"/{name}") for name in NAV_TOPICS)


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Type``.

    Raises
    ------
    BagError
        If the package's Python messages are not installed.
    """
    pkg, _, name = msgtype.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise BagError(f"message type {msgtype} is not installed (no Python module "
                       f"{pkg}.msg with {name})") from None


def _has_stamp_first(msgtype: str) -> bool:
    """Whether a type's first field is a std_msgs/Header or a builtin_interfaces/Time."""
    store = types.typestore()
    if msgtype not in store.fielddefs:
        return False
    fields = store.fielddefs[msgtype][1]
    if not fields:
        return False
    _, (kind, spec) = fields[0]
    return kind == 2 and spec in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def qos_to_bag(profile: Any) -> Any:
    """A rosbags ``Qos`` from an rclpy ``QoSProfile`` (as rosbag2 stores offered QoS)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def t(d: Any) -> QosTime:
        ns = int(d.nanoseconds)
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)

    def enum(cls: Any, value: Any, default: Any) -> Any:
        try:
            return cls(int(value))
        except ValueError:
            return default

    return Qos(
        history=enum(QosHistory, profile.history, QosHistory.UNKNOWN),
        depth=int(profile.depth),
        reliability=enum(QosReliability, profile.reliability, QosReliability.UNKNOWN),
        durability=enum(QosDurability, profile.durability, QosDurability.UNKNOWN),
        deadline=t(profile.deadline),
        lifespan=t(profile.lifespan),
        liveliness=enum(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
        liveliness_lease_duration=t(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


@dataclass
class RecordResult:
    """What a recording wrote.

    Attributes
    ----------
    path : Path
    counts : dict of str to int
        Messages per topic.
    stopped_by : str
        ``SIGINT``, ``SIGTERM``, ``duration``, ``idle`` or ``shutdown``.
    stacks : list of str
        Stacks whose nodes' parameters were stored as the scenario (empty: the scenario
        given with ``--params``, if any, was stored).
    """

    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    stopped_by: str = ""
    stacks: list[str] = field(default_factory=list)

    @property
    def total(self) -> int:
        """All messages."""
        return sum(self.counts.values())


#: Node of a stack -> (its section, whether it declares the whole shared section).
STACK_NODES: dict[str, tuple[str, bool]] = {
    "turntable": ("turntable", False), "imu": ("imu", True), "nav": ("nav", True),
}
#: Longest wait for the stack nodes' parameters at the end of a recording [s].
PARAMS_WAIT_S = 3.0


def stack_of(topic: str) -> str | None:
    """Namespace of a stack topic (``/rins/imu/data`` -> ``/rins``, ``/encoder`` -> ``""``)."""
    for name in STACK_TOPICS:
        if topic == "/" + name:
            return ""
        if topic.endswith("/" + name):
            return topic[: -len(name) - 1]
    return None


class StackParameters:
    """The parameters of one stack's nodes, asked for over their parameter services.

    What a run really used, per stack (``rins run`` gives its CINS stack other table and
    navigation values than the file): the recorder stores them as the bag's scenario.

    Parameters
    ----------
    node : rclpy.node.Node
    namespace : str
        The stack's namespace (``""`` for the root).
    """

    def __init__(self, node: Any, namespace: str) -> None:
        from rclpy.parameter_client import AsyncParameterClient

        from rins_sim.world import scenario as sc

        self.namespace = namespace
        self.values: dict[str, dict[str, Any]] = {}
        self._pending: dict[str, tuple[Any, list[str], Any]] = {}
        for name, (section, all_shared) in STACK_NODES.items():
            names = [p.name for p in sc.params_of(section)]
            if all_shared:
                names += [p.name for p in sc.params_of("shared")]
            client = AsyncParameterClient(node, f"{namespace}/{name}")
            self._pending[name] = (client, names, None)

    @property
    def done(self) -> bool:
        """Every node has answered (or cannot)."""
        return not self._pending

    @property
    def asking(self) -> bool:
        """A request is on its way (a node's services are up and it has not answered)."""
        return any(future is not None or client.services_are_ready()
                   for client, _, future in self._pending.values())

    def poll(self) -> None:
        """Ask the nodes whose services are up; collect the answers that came."""
        from rcl_interfaces.msg import ParameterType
        from rclpy.parameter import parameter_value_to_python

        for name, (client, names, future) in list(self._pending.items()):
            if future is None:
                if client.services_are_ready():
                    self._pending[name] = (client, names, client.get_parameters(names))
                continue
            if not future.done():
                continue
            del self._pending[name]
            result = future.result()
            if result is None:
                continue
            self.values[name] = {
                n: _plain(parameter_value_to_python(v))
                for n, v in zip(names, result.values, strict=True)
                if v.type != ParameterType.PARAMETER_NOT_SET}

    def sections(self) -> dict[str, dict[str, Any]]:
        """``section -> {name: value}`` of what was received (shared from imu or nav)."""
        from rins_sim.world import scenario as sc

        out: dict[str, dict[str, Any]] = {}
        shared_names = {p.name for p in sc.params_of("shared")}
        for name, values in self.values.items():
            section = STACK_NODES[name][0]
            out[section] = {k: v for k, v in values.items() if k not in shared_names}
            shared = {k: v for k, v in values.items() if k in shared_names}
            if shared and "shared" not in out:
                out["shared"] = shared
        return out


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [float(x) if isinstance(x, float) else x for x in value]
    return value


def stacks_yaml(stacks: dict[str, StackParameters], header: str) -> str | None:
    """A scenario file holding every stack's parameters as their nodes reported them.

    Shared values under ``/**`` (the stacks of one run share them), each node's section
    under ``/<namespace>/<node>``. None when no stack answered completely.

    Raises
    ------
    ConfigError
        If the stacks disagree on a shared value.
    """
    from rins_sim.world.scenario import params_file

    complete = {ns: st.sections() for ns, st in sorted(stacks.items())}
    complete = {ns: secs for ns, secs in complete.items()
                if {"shared", "turntable", "imu", "nav"} <= set(secs)}
    if not complete:
        return None
    shared: dict[str, Any] = {}
    for ns, secs in complete.items():
        for k, v in secs["shared"].items():
            if k in shared and shared[k] != v:
                raise ConfigError(f"stacks disagree on shared.{k}: {shared[k]!r} and {v!r} "
                                  f"({ns or '/'})")
            shared[k] = v
    entries = [("/**", shared)]
    for ns, secs in complete.items():
        entries += [(f"{ns}/{node}" if ns else f"/{node}", secs[section])
                    for node, (section, _) in STACK_NODES.items()]
    return params_file(entries, header)


class Recorder:
    """A node that records topics into a :class:`BagWriter`.

    Parameters
    ----------
    node : rclpy.node.Node
        The node to subscribe with (the caller owns and spins it).
    writer : BagWriter
        Open bag.
    topics : dict of str to (str or None)
        Topic -> type; None: the type is taken from the graph when the topic appears.
    """

    def __init__(self, node: Any, writer: BagWriter, topics: dict[str, str | None],
                 nav_first_s: float | None = None) -> None:
        self.node = node
        self.writer = writer
        self.pending: dict[str, None] = {}
        self.subscriptions: dict[str, Any] = {}
        self.types: dict[str, str] = {}
        self.best_effort: set[str] = set()
        self.last_message = 0.0
        #: Per topic: monotonic time of the last message, and of the last time its queue was
        #: found empty (the end of a callback, which takes everything queued).
        self.last_message_at: dict[str, float] = {}
        self.caught_up_at: dict[str, float] = {}
        self._last_stamp = 0
        self._offered_qos: dict[str, list[Any]] = {}
        #: Stacks seen (namespace -> their nodes' parameters, being fetched).
        self.stacks: dict[str, StackParameters] = {}
        self.capture_parameters = True
        #: World topics whose subscription waits for the stack's navigation outputs.
        self.deferred: dict[str, str] = {}
        self._nav_first_until = (time.monotonic() + nav_first_s) if nav_first_s else 0.0
        for topic, msgtype in topics.items():
            if msgtype is None:
                self.pending[topic] = None
            elif nav_first_s and self._nav_outputs(topic, topics):
                self.deferred[topic] = msgtype
            else:
                self._subscribe(topic, msgtype)
        self._timer = node.create_timer(NAV_FIRST_PERIOD_S if self.deferred else GRAPH_PERIOD_S,
                                        self.check_graph)

    @staticmethod
    def _nav_outputs(topic: str, topics: dict[str, str | None]) -> list[str]:
        """The recorded nav outputs of a world topic's stack (empty: not a world topic)."""
        ns = stack_of(topic)
        if ns is None or topic[len(ns):] not in WORLD_TOPICS:
            return []
        outs = [f"{ns}/{name}" for name in NAV_TOPICS]
        return outs if all(o in topics for o in outs) else []

    def _subscribe_deferred(self) -> None:
        """Subscribe to the world topics whose stack's nav outputs are matched (or late)."""
        late = time.monotonic() >= self._nav_first_until
        for topic, msgtype in list(self.deferred.items()):
            ns = stack_of(topic)
            outs = [self.subscriptions.get(f"{ns}/{name}") for name in NAV_TOPICS]
            if late or all(o is not None and o.get_publisher_count() >= 1 for o in outs):
                del self.deferred[topic]
                self._subscribe(topic, msgtype)
        if not self.deferred:
            self._timer.timer_period_ns = int(GRAPH_PERIOD_S * 1e9)

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return dict(self.writer.counts)

    def _qos(self, topic: str, best_effort: bool) -> Any:
        # The nav outputs are transient local: what they sent before the match still arrives.
        return sample_qos(best_effort, transient_local=is_nav_output(topic) and not best_effort)

    def _subscribe(self, topic: str, msgtype: str, best_effort: bool = False) -> None:
        cls = message_class(msgtype)
        types.message_definition(msgtype)  # fail now, not with the first message
        write = self.writer.write
        from_stamp = _has_stamp_first(msgtype)
        holder: list[Any] = []

        def on_message(data: bytes) -> None:
            # Take every message already queued for this subscription in one callback: one
            # executor round per message would limit the recorder to a few thousand a second.
            sub = holder[0]
            if topic not in self.writer.counts:
                self.writer.add_topic(topic, msgtype,
                                      qos=self._offered_qos.get(topic, [SAMPLE_QOS]))
            while data is not None:
                t_ns = stamp_ns(data) if from_stamp else None
                if t_ns is None:
                    t_ns = self._last_stamp
                else:
                    self._last_stamp = max(self._last_stamp, t_ns)
                write(topic, t_ns, data)
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, True)
                data = taken[0] if taken is not None else None
            now = time.monotonic()
            self.last_message = self.last_message_at[topic] = self.caught_up_at[topic] = now

        qos = self._qos(topic, best_effort)
        sub = self.node.create_subscription(cls, topic, on_message, qos,
                                            raw=True)
        self.types[topic] = msgtype
        holder.append(sub)
        self.subscriptions[topic] = sub
        if best_effort:
            self.best_effort.add(topic)

    def complete_since(self, stopped_at: float) -> bool:
        """Whether every topic holds all it was sent before ``stopped_at`` (monotonic)."""
        now = time.monotonic()
        if now < stopped_at + IN_FLIGHT_S:
            return False
        return all(self.caught_up_at[t] >= stopped_at + IN_FLIGHT_S
                   or self.last_message_at[t] <= now - IN_FLIGHT_S
                   for t in self.last_message_at)

    def check_graph(self) -> None:
        """Follow the graph: types, QoS and the parameters of newly seen stacks.

        Subscribes to discovered topics, follows publishers that offer only best effort,
        and asks the nodes of newly seen stacks for their parameters.
        """
        from rclpy.qos import ReliabilityPolicy

        if self.deferred:
            self._subscribe_deferred()
        if self.capture_parameters:
            for topic in self.writer.counts:
                ns = stack_of(topic)
                if ns is not None and ns not in self.stacks:
                    self.stacks[ns] = StackParameters(self.node, ns)
            for st in self.stacks.values():
                st.poll()

        if self.pending:
            found = dict(self.node.get_topic_names_and_types())
            for topic in list(self.pending):
                if topic in found and found[topic]:
                    del self.pending[topic]
                    self._subscribe(topic, found[topic][0])
        for topic, sub in list(self.subscriptions.items()):
            pubs = self.node.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            if topic not in self._offered_qos:
                self._offered_qos[topic] = [qos_to_bag(p.qos_profile) for p in pubs]
            if topic in self.best_effort:
                continue
            if all(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in pubs):
                # A reliable subscription never matches a best-effort publisher.
                self.node.destroy_subscription(sub)
                del self.subscriptions[topic]
                self._subscribe(topic, self.types[topic], best_effort=True)


def _store_stacks(writer: BagWriter, recorder: Recorder, result: RecordResult) -> bool:
    """Store the stacks' parameters as the bag's scenario; whether there were any."""
    recorded = stacks_yaml(recorder.stacks, "Scenario of the recorded run: the parameters "
                           "of each stack's nodes, as they reported them\n(rins record, "
                           f"{_dt.datetime.now():%Y-%m-%d %H:%M:%S})")
    if recorded is None:
        return False
    writer.set_scenario(recorded)
    result.stacks = sorted(ns or "/" for ns in recorder.stacks)
    return True


def record(out: str | Path, topics: dict[str, str | None], *,
           duration_s: float | None = None, idle_timeout_s: float | None = None,
           scenario_yaml: str | None = None, compress: bool = True,
           nav_first_s: float | None = None, on_ready: Callable[[], None] | None = None,
           stop_signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM)) -> RecordResult:
    """Record topics until a signal, the duration or an idle timeout; close the bag.

    Parameters
    ----------
    out : str or Path
        Bag directory to create.
    topics : dict of str to (str or None)
        Topic -> type (None: from the graph).
    duration_s : float, optional
        Stop after this wall-clock time [s].
    idle_timeout_s : float, optional
        Stop when no message has arrived for this long [s] (after the first message).
    scenario_yaml : str, optional
        Scenario stored with the bag.
    compress : bool
        zstd-compress the MCAP chunks (default; MCAP-internal, read by every MCAP reader).
    nav_first_s : float, optional
        Subscribe to a stack's world streams only once its navigation outputs are matched
        (at most this long after the start); see ``--nav-first``.
    on_ready : callable, optional
        Called once every subscription exists.
    stop_signals : sequence of int
        Signals that stop the recording (must be called from the main thread).

    Returns
    -------
    RecordResult

    Raises
    ------
    BagError
        If the bag cannot be created or a type is not installed.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop: list[str] = []

    def on_signal(signum: int, _frame: Any) -> None:
        stop.append(signal.Signals(signum).name)

    result = RecordResult(Path(out))
    writer = BagWriter(out, scenario_yaml=scenario_yaml, compress=compress,
                       flush_period_s=FLUSH_PERIOD_S)
    writer.open()
    previous = {s: signal.signal(s, on_signal) for s in stop_signals}
    context = rclpy.Context()
    node = None
    try:
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("rins_recorder", context=context)
        recorder = Recorder(node, writer, topics, nav_first_s=nav_first_s)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        if on_ready is not None:
            on_ready()
        start = time.monotonic()
        stacks_written = 0
        while not stop:
            executor.spin_once(timeout_sec=0.05)
            writer.flush_due()
            if len(recorder.stacks) > stacks_written and all(
                    st.done for st in recorder.stacks.values()):
                # Now, not only at the end, so that a killed recording keeps it.
                if _store_stacks(writer, recorder, result):
                    stacks_written = len(recorder.stacks)
            now = time.monotonic()
            if duration_s is not None and now - start >= duration_s:
                stop.append("duration")
            elif (idle_timeout_s is not None and recorder.last_message
                  and now - recorder.last_message >= idle_timeout_s):
                stop.append("idle")
            if not context.ok():
                stop.append("shutdown")
        result.stopped_by = stop[0]
        # Take what was published before the stop: what is queued, and what is on its way.
        stopped_at = time.monotonic()
        deadline = stopped_at + DRAIN_MAX_S
        while context.ok() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            if recorder.complete_since(stopped_at):
                break
        deadline = time.monotonic() + PARAMS_WAIT_S
        recorder.check_graph()
        while any(st.asking for st in recorder.stacks.values()):
            if time.monotonic() > deadline or not context.ok():
                break
            executor.spin_once(timeout_sec=0.02)
            recorder.check_graph()
        _store_stacks(writer, recorder, result)
        executor.remove_node(node)
        executor.shutdown()
    finally:
        # Ignore further signals while the bag is closed: a second Ctrl-C must not leave a
        # bag without its summary.
        for s in stop_signals:
            signal.signal(s, signal.SIG_IGN)
        try:
            writer.close()
            result.counts = dict(writer.counts)
            if node is not None:
                node.destroy_node()
            context.try_shutdown()
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
    return result


def recorder_command(out: str | Path, *, topics: Sequence[str] | None = None,
                     params: str | Path | None = None, overrides: Sequence[str] = (),
                     ready_file: str | Path | None = None, compress: bool = True,
                     nav_first_s: float | None = 30.0) -> list[str]:
    """Command line of a ``rins record`` child process (for ``rins run --record``).

    Start it before the publishers, wait for ``ready_file`` to exist, count the recorder
    among the subscribers the simulator nodes wait for (``wait_for_subscribers``), and stop
    it with SIGINT or SIGTERM once the run is over; it exits 0 with the bag closed. With
    ``nav_first_s`` the recorder subscribes to a stack's world streams once it is matched
    with the stack's navigation outputs, so that the simulators (which wait for it) start
    only when nothing the navigation publishes can be missed.
    """
    from rins_sim.world.scenario import format_value

    cmd = [sys.executable, "-m", "rins_nav.cli", "record", "--out", str(out)]
    if topics:
        cmd += ["--topics", *topics]
    if params is not None:
        cmd += ["--params", str(params)]
    for item in overrides:
        cmd += ["--set", item]
    if ready_file is not None:
        cmd += ["--ready-file", str(ready_file)]
    if not compress:
        cmd.append("--no-compress")
    if nav_first_s is not None:
        cmd += ["--nav-first", format_value(float(nav_first_s))]
    return cmd


def parse_topics(items: Sequence[str] | None) -> dict[str, str | None]:
    """Topics to record from ``--topics`` items (``NAME`` or ``NAME:pkg/msg/Type``).

    Without items: every pipeline topic. A name of the pipeline gets its contract type.

    Raises
    ------
    BagError
        If an item is malformed.
    """
    if not items:
        return dict(PIPELINE_TOPICS)
    topics: dict[str, str | None] = {}
    for item in items:
        for part in item.split(","):
            part = part.strip()
            if not part:
                continue
            name, _, msgtype = part.partition(":")
            if not name.startswith("/"):
                name = "/" + name
            if msgtype and msgtype.count("/") != 2:
                raise BagError(f"--topics {part!r}: the type must be written pkg/msg/Type")
            topics[name] = msgtype or PIPELINE_TOPICS.get(name)
    return topics


