"""What every rins node shares: QoS, the process main loop, diagnostics, rejection counters.

:func:`main` runs a node in its own process: ``rclpy.init`` with the command line (so
``--ros-args --params-file FILE -r __ns:=/rins -p mode:=cins`` work as with ``ros2 run``),
an executor, and a clean end on Ctrl-C / SIGTERM (exit 0) or an invalid parameter (one
error line naming the parameter, exit 2, see :mod:`rins_sim.ros.params`).

The executor is rclpy's ``EventsExecutor`` (in ``rclpy.experimental``: it dispatches each
message with far less Python overhead than the wait-set executors, about 60 us against
170 us per message measured here); ``RINS_EXECUTOR=single`` or ``multi`` selects rclpy's
``SingleThreadedExecutor`` or ``MultiThreadedExecutor`` instead. Nodes are spun with
:func:`spin` (a ``spin_once`` loop).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from rins_sim.errors import ConfigError
from rins_sim.world.scenario import param

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_CONFIG = 2
"""Exit statuses: clean stop, run-time failure, invalid parameter."""

EXECUTOR_ENV = "RINS_EXECUTOR"
"""Environment variable choosing the executor: ``events`` (default), ``single``, ``multi``."""

DIAGNOSTICS_TOPIC = "/diagnostics"
DIAGNOSTICS_PERIOD_S = 1.0
"""Wall-clock period of the diagnostics of every node [s]."""


def data_qos(best_effort: bool = False, transient_local: bool = False,
             keep_last: int | None = None) -> QoSProfile:
    """QoS of the sample streams (IMU, encoder, truth, navigation outputs): the one place.

    Reliable and keep-all: nothing may be dropped, the live run must equal the offline one.
    A publisher whose history is full blocks briefly and then fails; the rins publishers
    keep the sample and retry (back-pressure instead of loss).

    Parameters
    ----------
    best_effort : bool
        Best-effort reliability instead (to match a driver that publishes with the sensor-
        data profile; a reliable subscription does not match a best-effort publisher).
    transient_local : bool
        Transient-local durability (late subscribers get the history; the navigation
        outputs, and the recorder subscribing to them).
    keep_last : int, optional
        Keep the last ``keep_last`` messages instead of all (bounded memory for a
        long-running publisher with transient-local durability: :func:`output_qos`).
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_ALL if keep_last is None
                      else HistoryPolicy.KEEP_LAST, depth=1 if keep_last is None else keep_last,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                      else DurabilityPolicy.VOLATILE)


OUTPUT_HISTORY: int = param("nav", "output_history").default
"""Default of ``nav.output_history``: rows each navigation output keeps (2000: 200 s at
10 Hz)."""


def output_qos(history: int = OUTPUT_HISTORY) -> QoSProfile:
    """QoS of the navigation outputs: reliable, transient local, keep the last rows.

    Late subscribers (a recorder, a viewer) still get the last ``history`` rows
    (``nav.output_history`` for a navigation node's publishers), and a node's memory stays
    bounded however long it runs (keep-all kept every row of the run in the publisher's
    history); until the history is full it grows by the rows it keeps.
    """
    return data_qos(transient_local=True, keep_last=history)


def diagnostics_qos() -> QoSProfile:
    """QoS of ``/diagnostics``: reliable, keep last 10 (latest status wins)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE)


def steady_clock() -> Any:
    """An rclpy steady clock (timers on it tick in wall time, whatever ``use_sim_time``)."""
    from rclpy.clock import Clock, ClockType

    return Clock(clock_type=ClockType.STEADY_TIME)


def make_executor(context: Any = None) -> Any:
    """The executor chosen by ``$RINS_EXECUTOR`` (module docstring)."""
    kind = os.environ.get(EXECUTOR_ENV, "events").strip().lower() or "events"
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    if kind == "multi":
        from rclpy.executors import MultiThreadedExecutor

        return MultiThreadedExecutor(context=context)
    raise ConfigError(f"${EXECUTOR_ENV}={kind!r}: allowed events, single, multi")


class RejectCounter:
    """Counts rejected messages by kind; logs the first of each kind once.

    Parameters
    ----------
    logger : rclpy logger
    kinds : sequence of str
        Kinds reported (with zero counts) from the start.
    """

    def __init__(self, logger: Any, kinds: Sequence[str] = ()) -> None:
        self.logger = logger
        self.counts: dict[str, int] = {k: 0 for k in kinds}

    def reject(self, kind: str, detail: str) -> None:
        """Count one rejection; log it when it is the first of its kind."""
        n = self.counts.get(kind, 0) + 1
        self.counts[kind] = n
        if n == 1:
            self.logger.warning(f"rejected a message ({kind}): {detail}; further rejections "
                                f"of this kind are only counted (diagnostics)")

    @property
    def total(self) -> int:
        """All rejections."""
        return sum(self.counts.values())


class Diagnostics:
    """Publishes one ``DiagnosticStatus`` of a node on ``/diagnostics``.

    Parameters
    ----------
    node : rclpy.node.Node
    values : Callable[[], Mapping[str, Any]]
        Returns the key/values to report (numbers and strings).
    state : Callable[[], tuple[int, str]]
        Returns ``(level, message)``, level a ``DiagnosticStatus`` constant.
    period_s : float
        Wall-clock period [s].
    """

    def __init__(self, node: Node, values: Callable[[], Mapping[str, Any]],
                 state: Callable[[], tuple[int, str]],
                 period_s: float = DIAGNOSTICS_PERIOD_S) -> None:
        self.node = node
        self._values = values
        self._state = state
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, diagnostics_qos())
        self.name = node.get_fully_qualified_name()
        self.timer = node.create_timer(period_s, self.publish, clock=steady_clock())

    def publish_final(self, timeout_s: float = 1.0) -> None:
        """Publish the status once more and wait (bounded) until it is delivered."""
        from rclpy.duration import Duration

        try:
            self.publish()
            self.pub.wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9)))
        except Exception:  # noqa: BLE001 - best effort while shutting down
            pass

    def publish(self) -> None:
        """Publish the current status now."""
        level, message = self._state()
        status = DiagnosticStatus(level=bytes([level]) if isinstance(level, int) else level,
                                  name=self.name, message=message, hardware_id="rins")
        status.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in self._values().items()]
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(arr)


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def diagnostic_values(status: DiagnosticStatus) -> dict[str, str]:
    """``key -> value`` of a received ``DiagnosticStatus``."""
    return {kv.key: kv.value for kv in status.values}


def main(factory: Callable[..., Node], name: str, args: Sequence[str] | None = None) -> int:
    """Run one node in this process until Ctrl-C, SIGTERM or the node stops itself.

    Parameters
    ----------
    factory : Callable[[], Node]
        Creates the node (after ``rclpy.init``); may raise :class:`ConfigError`.
    name : str
        Logger name for errors before the node exists.
    args : sequence of str, optional
        Command line (default ``sys.argv``), ROS arguments after ``--ros-args``.

    Returns
    -------
    int
        :data:`EXIT_OK`, :data:`EXIT_CONFIG` for an invalid parameter, or the status the node
        asked for (attribute ``exit_status``). After SIGINT / SIGTERM the process ends here
        with that status (``os._exit``, after the node is destroyed and output flushed).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv if args is None else args)
    try:
        check_params_files(argv)
    except ConfigError as exc:
        print(f"[ERROR] [{name}]: {exc}", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    stop = install_stop_handlers()
    node = executor = None
    status = EXIT_OK
    try:
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except RuntimeError as exc:  # RCLError: rcl refused the command line
            raise ConfigError("the ROS arguments were refused: "
                              + str(exc).split(", at /")[0].replace("\n", " ")) from None
        watch_parent()
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        spin(executor, node.context, stop)
    except ConfigError as exc:
        rclpy.logging.get_logger(name).error(str(exc))
        status = EXIT_CONFIG
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.spinning = True  # from here a signal only sets the flag
        if node is not None:
            status = getattr(node, "exit_status", None) or status
            final = getattr(node, "diagnostics", None)
            if final is not None and node.context.ok():
                final.publish_final()
            if executor is not None:  # before the context: see rins_nav.live.pipeline
                executor.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    if stop:
        # Stopped by a signal: end now. The interpreter's teardown frees every object one by
        # one, which for a node holding large per-run tables took tens of seconds (0.8 GB:
        # about 40 s), long after its pipeline was gone.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


def check_params_files(argv: Sequence[str]) -> None:
    """Refuse each ``--params-file`` of the ROS arguments that rcl could not read.

    rcl would raise its own error from ``rclpy.init`` (a traceback: ``RCLError ... Couldn't
    parse params file``). Here each file must be readable UTF-8 YAML whose top level is a
    mapping (node names to ``ros__parameters``), read with the scenario loader (line and
    column of a syntax error; an alias bomb is refused before it expands). What the
    parameters mean is checked by the node as before.

    Raises
    ------
    ConfigError
        Naming the option, the file and what is wrong.
    """
    from pathlib import Path

    from rins_sim.world.scenario import decode_text, parse_yaml

    in_ros = False
    for i, arg in enumerate(argv):
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--":
            in_ros = False
        elif in_ros and arg == "--params-file":
            if i + 1 >= len(argv):
                raise ConfigError("--params-file: expected a file after it")
            path = Path(argv[i + 1])
            try:
                data = path.read_bytes()
            except OSError as exc:
                raise ConfigError(f"--params-file {path}: cannot read it: "
                                  f"{exc.strerror or exc}") from None
            doc = parse_yaml(decode_text(data, str(path)), str(path))
            if doc is not None and not isinstance(doc, dict):
                raise ConfigError(f"--params-file {path}: expected a mapping of node names "
                                  f"to ros__parameters, got {type(doc).__name__}")


PARENT_PID_ENV = "RINS_PARENT_PID"
"""Environment variable: the pid of the process a node must not outlive (``rins run`` sets
it for its children, see :func:`watch_parent`)."""
PIPELINE_ENV = "RINS_PIPELINE"
"""Environment variable: the id of the ``rins run`` a process belongs to (a marker in every
child's environment, so that all processes of one pipeline can be found)."""
STOP_GRACE_S = 10.0
"""After SIGINT / SIGTERM (or the parent's death), the longest a node may take to stop
cleanly before it exits hard [s]."""


class StopFlag:
    """Set by SIGINT / SIGTERM; the spin loop ends at its next turn.

    Before the spin loop starts (``spinning`` false: the node is still being built, which
    can take long: waiting for its peers, compiling kernels, building per-run tables), the
    signal raises :class:`KeyboardInterrupt` instead, which ends the construction at once.
    """

    def __init__(self) -> None:
        self.signal: int | None = None
        self.spinning = False

    def __bool__(self) -> bool:
        return self.signal is not None


def install_stop_handlers(grace_s: float | None = STOP_GRACE_S) -> StopFlag:
    """Make SIGINT and SIGTERM stop the node: a flag between callbacks, bounded in time.

    rclpy's own handlers would raise ``KeyboardInterrupt`` inside whatever callback runs,
    which the events executor reports as a fatal callback error; a flag checked between
    callbacks gives a clean stop (no half-published sample, exit status 0). A flag alone is
    not enough: a node still in its constructor, or in a long callback, would not look at it
    (a SIGTERM used to leave such a node running for minutes, see :class:`StopFlag`), so the
    signal interrupts the construction, and a watchdog thread ends the process with status
    :data:`EXIT_FAILURE` when it has not stopped ``grace_s`` seconds after the signal
    (None: no watchdog).
    """
    import signal

    flag = StopFlag()

    def handler(signum: int, _frame: Any) -> None:
        first = flag.signal is None
        flag.signal = signum
        if first and grace_s is not None:
            _hard_exit_after(grace_s, signal.Signals(signum).name)
        if not flag.spinning:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return flag


def _hard_exit_after(grace_s: float, why: str) -> None:
    """Start a daemon thread that ends the process ``grace_s`` seconds from now."""
    import threading

    def run() -> None:
        time.sleep(grace_s)  # a deadline in a thread of its own: nothing to spin on
        sys.stderr.write(f"[{os.getpid()}] not stopped {grace_s:g} s after {why}: exiting\n")
        sys.stderr.flush()
        os._exit(EXIT_FAILURE)

    threading.Thread(target=run, name="rins-stop-deadline", daemon=True).start()


def watch_parent(environ: Mapping[str, str] | None = None) -> int | None:
    """Send this process SIGTERM when the process named by ``$RINS_PARENT_PID`` ends.

    ``rins run`` also asks the kernel for a SIGTERM at its death (``PR_SET_PDEATHSIG``);
    this covers what that cannot: a parent that died before the child got that far (the
    signal is then never sent), and processes the parent did not start itself. With the
    handlers of :func:`install_stop_handlers` the process then stops within their grace.
    A daemon thread waits on a pidfd of the parent (no polling), or, where pidfds are not
    available, checks ``getppid()`` twice a second.

    Returns
    -------
    int or None
        The parent pid watched, or None when the variable is not set.
    """
    import signal
    import threading

    raw = (os.environ if environ is None else environ).get(PARENT_PID_ENV, "")
    try:
        parent = int(raw)
    except ValueError:
        return None
    if parent <= 1:
        return None
    me = os.getpid()
    if os.getppid() != parent:  # already gone (or not our parent)
        os.kill(me, signal.SIGTERM)
        return parent
    pidfd = None
    try:
        pidfd = os.pidfd_open(parent)
        if os.getppid() != parent:  # died in between: the pidfd may name another process
            os.close(pidfd)
            pidfd = None
            os.kill(me, signal.SIGTERM)
            return parent
    except (AttributeError, OSError):
        pidfd = None

    def run() -> None:
        if pidfd is not None:
            import select

            poller = select.poll()
            poller.register(pidfd, select.POLLIN)
            while not poller.poll():  # readable when the process has ended
                pass
        else:
            while os.getppid() == parent:
                time.sleep(0.5)  # no pidfd: nothing to wait on but the clock
        os.kill(me, signal.SIGTERM)

    threading.Thread(target=run, name="rins-parent-watch", daemon=True).start()
    return parent


UNKNOWN_NODE = "(a node not yet named)"
"""How :func:`foreign_publishers` names a publisher whose node is not discovered yet."""


def foreign_publishers(node: Any, topic: str, expected: int = 1) -> list[str]:
    """Publishers on ``topic`` beyond the ``expected`` ones, by node name (empty if none).

    A stack's input topics have one publisher each; more means that another pipeline (or
    any other process) in the same ROS domain publishes there and would mix its samples in.
    The graph is the node's discovery cache, so a publisher is seen once discovered; its
    node's name can come later than its endpoint, and until then it is :data:`UNKNOWN_NODE`.
    """
    infos = node.get_publishers_info_by_topic(topic)
    if len(infos) <= expected:
        return []
    return [UNKNOWN_NODE if i.node_name == "_NODE_NAME_UNKNOWN_"
            else f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos]


def spin(executor: Any, context: Any, stop: StopFlag | None = None) -> None:
    """Spin until the context is shut down or ``stop`` is set.

    A loop of ``spin_once``: ``EventsExecutor.spin()`` of this rclpy neither runs timers nor
    returns at shut-down, while its ``spin_once`` does both.
    """
    if stop is not None:
        stop.spinning = True
    while context.ok() and not stop:
        executor.spin_once(timeout_sec=0.1)


def stop_node(node: Any, status: int, message: str) -> None:
    """Log ``message`` as an error and end the process's spin with ``status``."""
    node.get_logger().error(message)
    node.exit_status = status
    node.context.try_shutdown()


def monotonic_ns() -> int:
    """Steady clock [ns] (for latencies and wall-clock waits)."""
    return time.monotonic_ns()
