"""``rins run``: the live pipeline, one process per node, CINS and RINS side by side.

::

    rins run [--params FILE] [--set SECTION.NAME=VALUE ...] [--duration S]
             [--rate R | --wall-clock] [--mode both|cins|rins] [--record DIR]

For each mode a stack of three processes is started from the installed executables (like
``ros2 run``), all with the scenario file as ``--params-file``: ``nav_node``,
``turntable_node`` and ``imu_node`` in the namespace ``/<mode>``. The CINS stack fixes the
IMU to the body (``turntable.scheme: none``, ``start_angle_deg: 0.0``, ``nav.mode: cins``);
the RINS stack keeps the file's rotation scheme (``nav.mode: rins``). Both stacks run the
same IMU error model and seed, so one run shows what the rotation changes. The IMU nodes
publish the truth at the output rows only (:func:`truth_every`) unless the run is recorded.

Time: by default every node runs on ``/clock`` (``use_sim_time``) from ``clock_node``, which
is started once every simulator is matched with its navigator and runs at ``--rate`` times
real time; ``--wall-clock`` runs without ``/clock``, each simulator paced by wall time from
its own start. The numbers do not depend on either: stamps are ``epoch_s + k / rate``.

The command prints a live one-line status (rewritten in place on a terminal, a line every
few seconds otherwise), and at the end the final errors of each mode, as received from the
navigation nodes over DDS. It ends when every navigator has published its last sample, on
Ctrl-C / SIGTERM, or when a child fails; children are stopped with SIGINT, then SIGTERM,
then SIGKILL, each after a bounded wait. Exit status 0 after a complete or interrupted run,
1 when a child failed or a foreign publisher was found, 2 for a bad option or scenario.
Child output goes to ``log/run/<date>-<time>-<pid>/``.

Isolation: each pipeline runs in a ROS domain of its own. Without ``--domain-id`` (or an
inherited ``$ROS_DOMAIN_ID``) a domain that no other pipeline holds is picked
(:func:`rins_sim.ros.env.claim_domain`: an flock'd file per domain id, held by this process
and every child, so a domain is free again only when the last process of its pipeline has
ended); a domain given explicitly and held by another pipeline is refused. As a second line
of defence the watcher checks, before the clock starts and then every second, that each
stack topic has exactly its own publisher, and stops the run naming any other
(:func:`rins_sim.ros.node.foreign_publishers`).

No orphans: a normal end, Ctrl-C or SIGTERM stops the children as above. If this process
dies without doing so (SIGKILL, a crash), the kernel sends every child a signal
(``PR_SET_PDEATHSIG``, :data:`DEATH_SIGNAL`): SIGKILL to the nodes and the clock (a node
busy in C or compiled code does not run its Python signal handler until that returns,
which took minutes in a node building its per-run tables), SIGTERM to the recorder, which
also watches this process's pid itself (``$RINS_PARENT_PID``,
:func:`rins_sim.ros.node.watch_parent`) and drains and closes its bag. Every child carries
``$RINS_PIPELINE`` (this run's id) in its environment.

``--record DIR`` also starts ``rins record`` (issue 5) on the run's topics, before the
simulators publish, and stops it first at the end so that it drains everything.

The picture: the error rows the command receives from each navigator (``/<mode>/nav/error``)
go, as they come, to ``errors_<mode>.csv`` in the log folder (the columns of ``rins sim``'s
``errors.csv``, :class:`ReceivedRows`), and at the end into ``errors.png``
(:func:`rins_nav.report.run_plots.errors_figure`, CINS and RINS on the same axes), written
into the ``--record`` directory beside the bag, else into the log folder, and named in the
final lines (after Ctrl-C too, with the rows that came; not after SIGTERM, which asks for
a prompt end); ``plot=False`` (``--no-plot``) writes neither. The figure is drawn in this
process (it holds DDS threads, which must not be forked), matplotlib imported by a
background thread once every navigator publishes.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import IO, Any

import numpy as np

from rins_sim.errors import ConfigError
from rins_sim.ros import env as ros_env
from rins_sim.ros import node as ros_node
from rins_sim.world.scenario import (
    Scenario,
    format_value,
    load_scenario,
    params_file,
    row_step,
)

DEFAULT_PARAMS = "config/default.yaml"
"""Scenario used without ``--params`` (relative to the working directory, then the repo)."""

DOMAIN_ENV = "ROS_DOMAIN_ID"
FOREIGN_CHECK_PERIOD_S = 1.0
"""Wall-clock period of the foreign-publisher check [s]."""
FOREIGN_NAME_WAIT_S = 5.0
"""Bound on the wait for a foreign publisher's node name, discovered after its endpoint [s]."""

START_TIMEOUT_S = 90.0
"""Bound on the start-up of every child (configuration, discovery, matching) [s]."""
STOP_WAIT_S = (8.0, 3.0)
"""Waits after SIGINT and after SIGTERM before the next signal [s]."""
RECORD_STOP_WAIT_S = 120.0
"""Wait for the recorder to drain after SIGINT [s]."""
ACK_WAIT_S = 15.0
"""Longest wait, at the end of a recorded run, for every message to be acknowledged [s]."""
STALL_S = 30.0
"""A stack whose navigation rows have not advanced for this long [s, wall clock] while the
run is not done (once the clock runs; before its first row :data:`START_TIMEOUT_S`) stops
the run with an error naming it (a navigator
stopped by SIGSTOP, or spinning in a loop, made ``rins run`` wait forever). ``--stall-s``."""
RECENT_ROWS = 4096
"""Error rows each stack keeps, newest, so that the final table compares the stacks at one
time when they stopped at different ones."""
STATUS_PERIOD_TTY_S = 0.25
STATUS_PERIOD_LOG_S = 5.0

MODES = ("cins", "rins")

DEATH_SIGNAL = {"node": signal.SIGKILL, "clock": signal.SIGKILL, "recorder": signal.SIGTERM}
"""Signal a child gets from the kernel when this process dies without stopping it (module
docstring): the nodes have nothing left to finish then, and a node busy in compiled code
(holding the GIL) could act on no other signal; the recorder drains and closes its bag."""


@dataclass
class Child:
    """A started child process."""

    name: str
    argv: list[str]
    proc: subprocess.Popen
    log_path: Path
    log: IO[bytes]
    role: str = "node"

    def tail(self, n: int = 12) -> str:
        """The last lines of the child's output."""
        self.log.flush()
        try:
            lines = self.log_path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])


class ReceivedRows:
    """The error rows received from one navigator: to a CSV as they come, kept for the figure.

    Parameters
    ----------
    path : Path
        ``errors_<mode>.csv`` (the header of ``errors.csv``).
    expected_rows : int
        Output rows of the stack (sets the figure's bins).
    """

    FLUSH = 256
    """Rows buffered before they are written."""

    def __init__(self, path: Path, expected_rows: int) -> None:
        from rins_nav.core.offline import ErrorsCsv
        from rins_nav.report.run_rows import RunRows

        self.csv = ErrorsCsv(path)
        self.rows = RunRows(expected_rows)
        self.count = 0
        self._buf: list[tuple[float, ...]] = []

    def add(self, msg: Any) -> None:
        """One ``rins_msgs/NavError`` (its stamp, attitude, velocity and position errors)."""
        a, v, p = msg.attitude_error_ned, msg.velocity_error_ned, msg.position_error_ned
        self._buf.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
                          a.x, a.y, a.z, v.x, v.y, v.z, p.x, p.y, p.z))
        self.count += 1
        if len(self._buf) >= self.FLUSH:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows."""
        if not self._buf:
            return
        from rins_nav.core.nav_errors import NavErrors

        d = np.asarray(self._buf, dtype=float)
        self._buf = []
        e = NavErrors(d[:, 0], d[:, 1:4], d[:, 4:7], d[:, 7:10])
        self.csv.write(e)
        self.rows.on_rows(e)

    def close(self) -> None:
        """Write what is left and close the CSV."""
        self.flush()
        self.csv.close()


@dataclass
class StackState:
    """What the pipeline knows about one mode's stack."""

    mode: str
    ns: str
    n_imu: int
    dt: float
    last_error: Any = None
    final_error: Any = None
    diag: dict[str, dict[str, str]] = field(default_factory=dict)
    recent: dict[int, Any] = field(default_factory=dict)
    """The newest error rows by sample index (at most :data:`RECENT_ROWS`)."""
    advanced_at: float | None = None
    """When the last new row came [s, time.monotonic]."""
    received: ReceivedRows | None = None


# ---------------------------------------------------------------------------------------------
# the verb


def claim_run_domain(domain_id: int | None) -> ros_env.DomainLock:
    """The ROS domain of a run: ``--domain-id``, else ``$ROS_DOMAIN_ID``, else a free one.

    Raises
    ------
    ConfigError
        If the id is not an integer in range, or another pipeline holds it.
    """
    source = "--domain-id"
    if domain_id is None and os.environ.get(DOMAIN_ENV, "").strip():
        raw, source = os.environ[DOMAIN_ENV].strip(), f"${DOMAIN_ENV}"
        try:
            domain_id = int(raw)
        except ValueError:
            raise ConfigError(f"{source}={raw!r}: expected an integer in "
                              f"[0, {ros_env.DOMAIN_MAX}]") from None
    if domain_id is not None and not 0 <= domain_id <= ros_env.DOMAIN_MAX:
        raise ConfigError(f"{source}: {domain_id} is not a ROS domain id in "
                          f"[0, {ros_env.DOMAIN_MAX}]")
    owner = (f"rins run, pid {os.getpid()}, started {datetime.now():%Y-%m-%d %H:%M:%S}, "
             f"in {os.getcwd()}")
    try:
        return ros_env.claim_domain(domain_id, owner)
    except ros_env.DomainBusy as exc:
        if domain_id is None:
            raise ConfigError(f"no free ROS domain: {exc.holder}; give one with "
                              f"--domain-id N") from None
        raise ConfigError(f"{source}: ROS domain {domain_id} is held by another rins pipeline "
                          f"({exc.holder}), whose samples this run would take; unset "
                          f"${DOMAIN_ENV} and omit --domain-id to get a free domain") from None
    except OSError as exc:
        raise ConfigError(f"cannot lock a ROS domain: {exc}") from None


def stack_overrides(mode: str) -> dict[str, list[str]]:
    """``section -> ['name=value', ...]`` that make a mode's stack (module docstring)."""
    if mode == "cins":
        return {"turntable": ["scheme=none", "start_angle_deg=0.0"], "nav": ["mode=cins"]}
    return {"nav": ["mode=rins"]}


def stack_scenario(scenario: Scenario, mode: str, params: Path, overrides: list[str]
                   ) -> Scenario:
    """The scenario one stack runs (validated, so a bad combination fails before start-up).

    Raises
    ------
    ConfigError
    """
    extra = [f"{s}.{item}" for s, items in stack_overrides(mode).items() for item in items]
    sc = load_scenario(params, [*overrides, *extra])
    from rins_nav.core.offline import check_scenario

    check_scenario(sc)
    return sc


def truth_every(scenario: Scenario, recording: bool) -> int:
    """``imu.truth_every`` of a stack's IMU node.

    The scenario's value; when that is the default 1 and nothing is recorded, the step of
    the output rows (:func:`rins_sim.world.scenario.row_step`, 1 when it is not a whole
    number): the navigation nodes measure their errors at the rows only, and a truth
    message per IMU sample was a third of a RINS stack's traffic. A recorded run keeps the
    truth at every stamp, so that a replay may choose other rows.
    """
    if recording or scenario.imu.truth_every != 1:
        return scenario.imu.truth_every
    return row_step(scenario) or 1


def executable(package: str, name: str) -> str:
    """Path of an installed executable, found like ``ros2 run`` (``<prefix>/lib/<pkg>``).

    Raises
    ------
    ConfigError
        If the package or the executable is not installed.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise ConfigError(f"package {package!r} is not installed (build the workspace and "
                          f"source it)") from None
    path = Path(prefix) / "lib" / package / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise ConfigError(f"executable {name!r} of {package!r} not found at {path}")
    return str(path)


NODE_SECTIONS: dict[str, tuple[str, str]] = {
    "nav": ("rins_nav", "nav_node"), "turntable": ("rins_sim", "turntable_node"),
    "imu": ("rins_sim", "imu_node"),
}
"""Node (= its table section) -> (package, executable)."""


def overlay_yaml(mode: str, scenario: Scenario, overrides: list[str],
                 runtime: dict[str, dict[str, Any]]) -> str:
    """Second parameter file of a stack: the run's overrides, by fully qualified node name.

    rcl gives a node-specific key precedence over the scenario file's ``/**`` and
    ``/**/<node>`` keys, and over ``-p`` (which is global), so the stack's values are
    written as ``/<mode>/<node>`` entries, typed from the validated stack scenario.

    Parameters
    ----------
    mode : str
    scenario : Scenario
        The stack's scenario (:func:`stack_scenario`).
    overrides : list of str
        ``section.name=value`` items of the run (qualified).
    runtime : dict
        ``node -> {name: value}`` of run-time parameters (``use_sim_time`` ...).
    """
    keys = [o.partition("=")[0].strip() for o in overrides]
    keys += [f"{sec}.{item.partition('=')[0]}" for sec, items in stack_overrides(mode).items()
             for item in items]
    entries = []
    for node in NODE_SECTIONS:
        values: dict[str, Any] = {}
        for key in keys:
            sec, _, name = key.partition(".")
            sec = "shared" if sec == "/**" else sec
            if sec in ("shared", node):
                values[name] = scenario.get(f"{sec}.{name}")
        values.update(runtime.get(node, {}))
        if values:
            entries.append((f"/{mode}/{node}", values))
    return params_file(entries, f"rins run: overrides of the /{mode} stack (written by the "
                       "pipeline)")


def qualify_overrides(overrides: list[str]) -> list[str]:
    """Write every override as ``section.name=value`` (bare unique names resolved)."""
    from rins_sim.world.scenario import PARAMS

    out = []
    for item in overrides:
        key, eq, value = item.partition("=")
        key = key.strip()
        if "." not in key:
            found = [p for p in PARAMS if p.name == key]
            if len(found) == 1:
                key = found[0].key
        out.append(f"{key}={value}")
    return out


_PR_SET_PDEATHSIG = 1
try:
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl  # loaded here: no dlopen after fork
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _PRCTL = None


def _die_with_parent(parent: int, sig: int) -> Any:
    """Child pre-exec: signal ``sig`` from the kernel when ``parent`` dies (PR_SET_PDEATHSIG).

    If the parent died before the call (the kernel would then never send it), the child
    ends itself at once.
    """
    def preexec() -> None:  # pragma: no cover - runs in the child
        if _PRCTL is not None:
            _PRCTL(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
        if os.getppid() != parent:
            os.kill(os.getpid(), signal.SIGKILL)

    return preexec


class Pipeline:
    """Starts, watches and stops the processes of one ``rins run`` (module docstring)."""

    def __init__(self, params: Path, overrides: list[str], scenario: Scenario,
                 stacks: dict[str, Scenario], rate: float | None, record: str | None,
                 log_dir: str | None, quiet: bool, domain: ros_env.DomainLock,
                 stall_s: float = STALL_S, plot: bool = True) -> None:
        self.params = params
        self.plot = plot
        self.domain = domain
        self.run_id = f"{os.getpid()}-{time.time_ns()}"
        self.overrides = qualify_overrides(overrides)
        self.scenario = scenario
        self.stacks = stacks
        self.rate = rate
        self.sim_time = rate is not None
        self.record = record
        self.quiet = quiet
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        base = Path(os.environ.get("ROS_LOG_DIR") or "log").parent if os.environ.get(
            "ROS_LOG_DIR") else Path("log")
        self.log_dir = Path(log_dir) if log_dir else base / "run" / f"{stamp}-{os.getpid()}"
        self.children: list[Child] = []
        self.clock: Child | None = None
        self.recorder: Child | None = None
        self.state = {m: StackState(m, f"/{m}", sc.n_imu_samples, 1.0 / sc.imu.rate_hz)
                      for m, sc in stacks.items()}
        self.stop_signal: int | None = None
        self.tty = sys.stdout.isatty()
        self._status_len = 0
        self._last_status = 0.0
        self.t_start = time.monotonic()
        self._last_foreign_check = 0.0
        self._foreign_seen: float | None = None
        self.foreign: str | None = None
        self.stall_s = stall_s
        self._running_since: float | None = None  # the clock started (or the nodes, wall)
        self._plotter: Any = None

    # -- processes -----------------------------------------------------------------------
    def _env(self) -> dict[str, str]:
        env = dict(os.environ)
        ros_env.apply(env)
        env["PYTHONUNBUFFERED"] = "1"
        env[DOMAIN_ENV] = str(self.domain.domain_id)
        env[ros_node.PARENT_PID_ENV] = str(os.getpid())
        env[ros_node.PIPELINE_ENV] = self.run_id
        env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
        return env

    def _spawn(self, name: str, argv: list[str], role: str = "node") -> Child:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log_path = self.log_dir / f"{name.strip('/').replace('/', '_')}.log"
        log = open(log_path, "wb")  # noqa: SIM115 - closed in _close_logs
        proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log,
                                stderr=subprocess.STDOUT, env=self._env(),
                                start_new_session=True, pass_fds=(self.domain.fd,),
                                preexec_fn=_die_with_parent(os.getpid(), DEATH_SIGNAL[role]))
        child = Child(name, argv, proc, log_path, log, role)
        self.children.append(child)
        return child

    def _node_argv(self, node: str, mode: str, overlay: Path) -> list[str]:
        package, exe = NODE_SECTIONS[node]
        return [executable(package, exe), "--ros-args", "--params-file", str(self.params),
                "--params-file", str(overlay), "-r", f"__ns:=/{mode}"]

    def start(self) -> None:
        """Start the recorder (if any) and every stack's three nodes."""
        subscribers = 1
        if self.record is not None:
            self._start_recorder()
            subscribers = 2
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for mode, sc in self.stacks.items():
            # a CINS navigator does not read the encoder
            tt_subs = subscribers - (1 if sc.nav.mode == "cins" else 0)
            runtime: dict[str, dict[str, Any]] = {
                "turntable": {"wait_for_subscribers": tt_subs},
                "imu": {"wait_for_subscribers": subscribers,
                        "truth_every": truth_every(sc, self.record is not None)}}
            if self.sim_time:
                for node in NODE_SECTIONS:
                    runtime.setdefault(node, {})["use_sim_time"] = True
            overlay = self.log_dir / f"overlay_{mode}.yaml"
            overlay.write_text(overlay_yaml(mode, sc, self.overrides, runtime), encoding="utf-8")
            for node in ("nav", "turntable", "imu"):
                self._spawn(f"{mode}/{node}", self._node_argv(node, mode, overlay))

    def _start_recorder(self) -> None:
        ready = self.log_dir / "record.ready"
        self.log_dir.mkdir(parents=True, exist_ok=True)
        if ready.exists():
            ready.unlink()
        # --nav-first: the recorder subscribes to a stack's world topics once it is matched
        # with the stack's nav outputs; the simulators wait for it, so the first outputs
        # (a CINS publishes row k = 0 as soon as the truth comes) are not missed.
        argv = [executable("rins_nav", "rins"), "record", "--out", str(self.record),
                "--params", str(self.params), "--ready-file", str(ready),
                "--nav-first", format_value(START_TIMEOUT_S / 3)]
        for item in self.overrides:
            argv += ["--set", item]
        self.recorder = self._spawn("record", argv, role="recorder")
        deadline = time.monotonic() + START_TIMEOUT_S
        while not ready.exists():
            if self.recorder.proc.poll() is not None:
                raise ChildFailed(self.recorder)
            if time.monotonic() > deadline:
                raise StartTimeout("the recorder did not get ready")
            if self.stop_signal is not None:
                return
            time.sleep(0.05)  # a file appearing: nothing to spin on

    def start_clock(self) -> None:
        """Start ``/clock`` once every simulator is matched (sim-time runs)."""
        n_sub = 3 * len(self.stacks) + (1 if self.record is not None else 0)
        argv = [executable("rins_sim", "clock_node"), "--ros-args", "--params-file",
                str(self.params), "-p", f"real_time_factor:={format_value(float(self.rate))}",
                "-p", f"wait_for_subscribers:={n_sub}"]
        if any(o.startswith("shared.epoch_s=") for o in self.overrides):
            argv += ["-p", f"epoch_s:={format_value(self.scenario.world.epoch_s)}"]
        self.clock = self._spawn("clock", argv, role="clock")

    def stop(self) -> None:
        """Stop every child: recorder first (it drains), then the nodes, then the clock."""
        if self.recorder is not None:
            _terminate([self.recorder], (RECORD_STOP_WAIT_S, STOP_WAIT_S[1]))
        _terminate([c for c in self.children if c.role == "node"], STOP_WAIT_S)
        if self.clock is not None:
            _terminate([self.clock], STOP_WAIT_S)
        for c in self.children:
            c.log.close()

    # -- watching --------------------------------------------------------------------------
    def run(self) -> int:
        """Run the pipeline to its end; return the exit status."""
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def on_signal(signum: int, _frame: Any) -> None:
            self.stop_signal = signum

        for s in previous:
            signal.signal(s, on_signal)
        if self.plot:
            self._open_received()
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=self.domain.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        status = 0
        node = executor = None
        try:
            node, executor = self._make_watcher(context)
            self._header()
            self.start()
            status = self._watch(executor)
        except ChildFailed as exc:
            self._clear_status()
            print(f"rins run: error: {exc.child.name} exited with status "
                  f"{exc.child.proc.returncode}:\n{exc.child.tail()}", file=sys.stderr)
            status = 1
        except (StartTimeout, ForeignPublisher, Stalled) as exc:
            self._clear_status()
            print(f"rins run: error: {exc}", file=sys.stderr)
            status = 1
        finally:
            self.stop()
            # the executor first: left to the garbage collector after the context is gone,
            # its __del__ prints a traceback at exit (InvalidHandle)
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
            context.try_shutdown()
            for s, h in previous.items():
                signal.signal(s, h)
        self._clear_status()
        self._print_final()
        if self.stop_signal is not None:
            print(f"rins run: stopped by {signal.Signals(self.stop_signal).name} after "
                  f"{time.monotonic() - self.t_start:.1f} s", file=sys.stderr)
        self._draw()
        print(f"rins run: node output in {self.log_dir}", file=sys.stderr)
        return status

    # -- the picture -----------------------------------------------------------------------
    def figure_path(self) -> Path:
        """Where ``errors.png`` goes: beside the bag when recording, else the log folder."""
        from rins_nav.report.run_plots import ERRORS_FIGURE

        return (Path(self.record) if self.record is not None else self.log_dir) / ERRORS_FIGURE

    def _open_received(self) -> None:
        from rins_nav.report.run_rows import expected_rows

        self.log_dir.mkdir(parents=True, exist_ok=True)
        for st in self.state.values():
            st.received = ReceivedRows(self.log_dir / f"errors_{st.mode}.csv",
                                       expected_rows(self.stacks[st.mode]))

    def _draw(self) -> None:
        """Close the CSVs of the received rows and draw them (the final lines name both).

        Not after SIGTERM (a prompt end is asked for; the CSVs hold the rows).
        """
        if not self.plot:
            return
        from rins_nav.report import run_plots
        from rins_nav.report.plotter import Plotter

        got = [(st.mode, st.received) for st in self.state.values() if st.received is not None]
        for _, rec in got:
            rec.close()
        csvs = ", ".join(f"{rec.csv.path.name} ({rec.count} rows)" for _, rec in got)
        with_rows = [(mode, rec) for mode, rec in got if rec.count]
        try:
            if not with_rows or self.stop_signal == signal.SIGTERM:
                why = "stopped by SIGTERM" if with_rows else "no error row received"
                print(f"rins run: {why}: no {run_plots.ERRORS_FIGURE} ({csvs} in "
                      f"{self.log_dir})", file=sys.stderr)
                return
            if self._plotter is None:
                self._plotter = Plotter(fork=False)
            source = str(self.params) + "".join(f" --set {o}" for o in self.overrides)
            sub = run_plots.describe(self.stacks[with_rows[-1][0]])
            if len(with_rows) > 1:
                sub += " (CINS: the IMU fixed to the body)"
            drawn = self._plotter.errors(
                [rec.rows.stack(mode.upper()) for mode, rec in with_rows], self.figure_path(),
                title=run_plots.errors_title("rins run", source),
                subtitle=sub + "; the rows received over DDS")
        except Exception as exc:  # noqa: BLE001 - a figure never fails the run it shows
            print(f"rins run: warning: {run_plots.ERRORS_FIGURE} not drawn: "
                  f"{type(exc).__name__}: {exc}", file=sys.stderr)
            return
        finally:
            if self._plotter is not None:
                self._plotter.close()
        run_s = time.monotonic() - self.t_start
        print(f"rins run: {run_plots.cost_line(drawn, run_s)}; drawn from {csvs} in "
              f"{self.log_dir}", file=sys.stderr)

    def _make_watcher(self, context: Any) -> tuple[Any, Any]:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        from rins_msgs.msg import NavError
        from rins_sim.ros.node import DIAGNOSTICS_TOPIC, diagnostic_values, output_qos

        node = rclpy.create_node("rins_run", context=context)
        self._watcher = node
        for st in self.state.values():
            def on_error(msg: Any, st: StackState = st) -> None:
                st.last_error = msg
                if msg.imu_samples not in st.recent:
                    st.advanced_at = time.monotonic()
                st.recent[msg.imu_samples] = msg
                if len(st.recent) > RECENT_ROWS:
                    del st.recent[next(iter(st.recent))]
                if st.received is not None:
                    st.received.add(msg)
                if msg.imu_samples == st.n_imu:
                    st.final_error = msg

            node.create_subscription(NavError, f"{st.ns}/nav/error", on_error, output_qos())

        def on_diag(arr: Any) -> None:
            for s in arr.status:
                for st in self.state.values():
                    if s.name.startswith(st.ns + "/"):
                        st.diag[s.name[len(st.ns) + 1:]] = diagnostic_values(s)

        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diag, 50)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        return node, executor

    def _sims_ready(self) -> bool:
        """Every navigator spinning, every simulator matched, the recorder (if any) matched.

        A navigator publishes diagnostics only once it is built and spinning; the clock
        waits for it, so that no sample piles up while a navigator is still starting.
        """
        for st in self.state.values():
            if "nav" not in st.diag:
                return False
            if self.recorder is not None:
                d = st.diag.get("nav", {})
                if (int(d.get("state_subscribers", 0)) < 1
                        or int(d.get("error_subscribers", 0)) < 2):
                    return False
            for name in ("turntable", "imu"):
                d = st.diag.get(name)
                if d is None or d.get("state") not in ("running", "done"):
                    return False
        return True

    def _watch(self, executor: Any) -> int:
        deadline = time.monotonic() + START_TIMEOUT_S
        while self.stop_signal is None:
            executor.spin_once(timeout_sec=0.05)
            for c in self.children:
                if c.proc.poll() is not None:
                    raise ChildFailed(c)
            self._check_foreign(self._watcher)
            if self.sim_time and self.clock is None:
                if self._sims_ready() and self._check_foreign(self._watcher, now=True):
                    self.start_clock()
                elif time.monotonic() > deadline:
                    raise StartTimeout(self._startup_report())
            if self.plot and self._plotter is None and all(
                    st.last_error is not None for st in self.state.values()):
                # matplotlib is imported in the background once the nodes run, not while
                # they start (in this process: its DDS threads must not be forked)
                from rins_nav.report.plotter import Plotter

                self._plotter = Plotter(fork=False)
            if all(st.final_error is not None for st in self.state.values()):
                if self.recorder is not None:
                    self._wait_delivered(executor)
                return 0
            self._check_stalled()
            self._status()
        return 0

    def _check_stalled(self) -> None:
        """Raise :class:`Stalled` for a stack whose rows stopped coming (:data:`STALL_S`)."""
        if self._running_since is None:
            if self.sim_time and self.clock is None:
                return
            self._running_since = time.monotonic()
        now = time.monotonic()
        for st in self.state.values():
            if st.final_error is not None:
                continue
            # the first row may take a while after the clock starts on a loaded machine
            limit = self.stall_s if st.advanced_at is not None else max(self.stall_s,
                                                                          START_TIMEOUT_S)
            since = max(self._running_since, st.advanced_at or 0.0)
            if now - since < limit:
                continue
            nav = next((c for c in self.children if c.name == f"{st.mode}/nav"), None)
            t = (f"its last row at t = {st.last_error.imu_samples * st.dt:.1f} s"
                 if st.last_error is not None else "no row yet")
            how = ""
            if nav is not None:
                state = _process_state(nav.proc.pid)
                how = f"; its navigation node (pid {nav.proc.pid}) is " + {
                    "T": "stopped (SIGSTOP or a debugger): SIGCONT resumes it",
                    "t": "stopped by a tracer", "D": "waiting on the disk",
                    "R": "running but publishing nothing",
                    "S": "asleep, publishing nothing"}.get(state, f"in state {state!r}")
                if state in ("T", "t"):
                    os.kill(nav.proc.pid, signal.SIGCONT)  # so that it can stop cleanly
            raise Stalled(f"the {st.mode.upper()} stack stopped advancing: no navigation row "
                          f"for {limit:g} s ({t}){how}")

    def stack_topics(self) -> dict[str, int]:
        """Topic -> number of publishers the run itself has on it."""
        topics = {f"{st.ns}/{t}": 1 for st in self.state.values()
                  for t in ("imu/data", "truth", "encoder", "nav/state", "nav/error")}
        if self.sim_time:
            topics["/clock"] = 1
        return topics

    def _check_foreign(self, node: Any, now: bool = False) -> bool:
        """Stop the run if a stack topic has a publisher that is not the run's own.

        A publisher's endpoint can be discovered before its node's name; while a name is
        unknown the refusal waits (at most :data:`FOREIGN_NAME_WAIT_S`) so that it can name
        the node.

        Returns
        -------
        bool
            True if no stack topic has more publishers than the run's own.

        Raises
        ------
        ForeignPublisher
        """
        t = time.monotonic()
        if not now and t - self._last_foreign_check < FOREIGN_CHECK_PERIOD_S:
            return self._foreign_seen is None
        self._last_foreign_check = t
        from rins_sim.ros.node import UNKNOWN_NODE, foreign_publishers

        found, unnamed = [], False
        for topic, expected in self.stack_topics().items():
            names = foreign_publishers(node, topic, expected)
            if names:
                unnamed |= UNKNOWN_NODE in names
                found.append(f"{topic} has {len(names)} publishers ({', '.join(names)}), "
                             f"{expected} expected")
        if not found:
            self._foreign_seen = None
            return True
        if self._foreign_seen is None:
            self._foreign_seen = t
        if unnamed and t - self._foreign_seen < FOREIGN_NAME_WAIT_S:
            self._last_foreign_check = 0.0  # look again at the next spin
            return False
        raise ForeignPublisher(
            f"another process in ROS domain {self.domain.domain_id} publishes on this "
            f"run's topics, and its samples would be mixed in: " + "; ".join(found)
            + " (run each pipeline in its own domain: omit --domain-id and "
            f"${DOMAIN_ENV})")

    def _wait_delivered(self, executor: Any) -> None:
        """Wait (bounded) until every publisher reports all its messages acknowledged.

        Called before the recorder is stopped, so that everything is in its queues.
        """
        deadline = time.monotonic() + ACK_WAIT_S

        def delivered() -> bool:
            return all(st.diag.get(n, {}).get("all_acked") == "true"
                       for st in self.state.values() for n in ("turntable", "imu", "nav"))

        while not delivered() and time.monotonic() < deadline and self.stop_signal is None:
            executor.spin_once(timeout_sec=0.1)

    def _startup_report(self) -> str:
        parts = []
        for st in self.state.values():
            for name in ("nav", "turntable", "imu"):
                d = st.diag.get(name)
                parts.append(f"{st.ns}/{name}: {d.get('state') if d else 'no diagnostics'}")
        return (f"the nodes did not start within {START_TIMEOUT_S:g} s ("
                + "; ".join(parts) + ")")

    # -- output ----------------------------------------------------------------------------
    def _header(self) -> None:
        w, sc = self.scenario.world, self.scenario
        speed = (f"{self.rate:g} x real time on /clock" if self.sim_time
                 else "wall clock")
        how = "picked" if self.domain.picked else "given"
        print(f"rins run: {self.params}, {w.duration_s:g} s at {sc.imu.rate_hz:g} Hz, "
              f"stacks {', '.join('/' + m for m in self.stacks)}, {speed}, ROS domain "
              f"{self.domain.domain_id} ({how})", flush=True)

    def _status(self) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        period = STATUS_PERIOD_TTY_S if self.tty else STATUS_PERIOD_LOG_S
        if now - self._last_status < period:
            return
        self._last_status = now
        parts = [f"{now - self.t_start:6.1f} s"]
        for st in self.state.values():
            e = st.last_error
            if e is None:
                d = st.diag.get("nav", {})
                parts.append(f"{st.mode}: {d.get('state', 'starting')}")
                continue
            t = e.imu_samples * st.dt
            p = e.position_error_ned
            a = e.attitude_error_ned
            rej = sum(int(v) for k, v in st.diag.get("nav", {}).items()
                      if k.startswith("rejected_"))
            parts.append(f"{st.mode}: t {t:7.1f} s pos {math.hypot(p.x, p.y, p.z):9.3e} m "
                         f"att {math.hypot(a.x, a.y, a.z):9.3e} rad"
                         + (f" rej {rej}" if rej else ""))
        line = " | ".join(parts)
        if self.tty:
            pad = max(0, self._status_len - len(line))
            sys.stdout.write("\r" + line + " " * pad)
            sys.stdout.flush()
            self._status_len = len(line)
        else:
            print(line, flush=True)

    def _clear_status(self) -> None:
        if self.tty and self._status_len:
            sys.stdout.write("\r" + " " * self._status_len + "\r")
            sys.stdout.flush()
            self._status_len = 0

    def _print_final(self) -> None:
        rows = []
        missing = []
        for st in self.state.values():
            e = st.final_error or st.last_error
            if e is None:
                missing.append(st.mode.upper())
                continue
            tag = "final" if st.final_error is not None else "last"
            rows.append((st.mode.upper(), tag, e.imu_samples * st.dt, e))
        if missing:
            print(f"no navigation error received from {', '.join(missing)}")
        if not rows:
            return
        print("\nerrors (estimate - truth, NED) received from the navigation nodes:")
        print(f"{'mode':<5} {'':<5} {'t [s]':>8}  {'attitude N, E, D [rad]':<36} "
              f"{'velocity N, E, D [m/s]':<36} {'position N, E, D [m]':<36}")
        for mode, tag, t, e in rows:
            def vec(v: Any) -> str:
                return " ".join(f"{x:+.3e}" for x in (v.x, v.y, v.z))

            print(f"{mode:<5} {tag:<5} {t:8.1f}  {vec(e.attitude_error_ned):<36} "
                  f"{vec(e.velocity_error_ned):<36} {vec(e.position_error_ned):<36}")
        if len(rows) == 2:
            self._print_ratio(rows)
        sys.stdout.flush()

    def _print_ratio(self, rows: list[tuple[str, str, float, Any]]) -> None:
        """RINS/CINS position error at one time.

        The end, else the latest time both stacks reached (a stopped run), else it says that
        it does not compare them.
        """
        def norm(v: Any) -> float:
            return float(np.linalg.norm([v.x, v.y, v.z]))

        (_, _, tc, c), (_, _, tr, r) = rows
        at = ""
        if c.imu_samples != r.imu_samples:
            cins, rins = (self.state[m] for m in ("cins", "rins"))
            common = set(cins.recent) & set(rins.recent)
            if not common:
                print(f"position error: not compared: the stacks stopped at different times "
                      f"(CINS {tc:.1f} s, RINS {tr:.1f} s) with no row in common")
                return
            k = max(common)
            c, r = cins.recent[k], rins.recent[k]
            if k == 0:
                print(f"position error: not compared: the stacks stopped at different times "
                      f"(CINS {tc:.1f} s, RINS {tr:.1f} s) and share only the start")
                return
            at = (f" at t = {k * cins.dt:.1f} s, the latest time both reached (CINS stopped "
                  f"at {tc:.1f} s, RINS at {tr:.1f} s)")
        pc, pr = norm(c.position_error_ned), norm(r.position_error_ned)
        if pr > 0.0:
            print(f"position error{at}: CINS {pc:.3e} m, RINS {pr:.3e} m "
                  f"(RINS/CINS = {pr / pc if pc else math.inf:.3g})")


def _process_state(pid: int) -> str:
    """The state letter of ``/proc/<pid>/stat`` (R, S, D, T, t, Z), or ``?``."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return "?"
    return stat[stat.rindex(")") + 2]


def _terminate(children: list[Child], waits: tuple[float, float]) -> None:
    """:func:`terminate` of the children's processes, SIGTERM first.

    A child handles SIGTERM as it handles SIGINT once its handlers are installed; before
    that (still importing, a second into the run) SIGTERM ends it quietly, where SIGINT left
    a ``KeyboardInterrupt`` traceback from inside an import in every node's log.
    """
    terminate([c.proc for c in children], waits, first=signal.SIGTERM)


def terminate(procs: list[subprocess.Popen], waits: tuple[float, float],
              first: int = signal.SIGINT) -> None:
    """SIGINT (or ``first``), then SIGTERM, then SIGKILL, each after a bounded wait.

    Parameters
    ----------
    procs : list of subprocess.Popen
        Those still running get the signals.
    waits : (float, float)
        Waits after the first signal and after SIGTERM [s] (5 s after SIGKILL).
    first : int
        The first signal (SIGINT; the pipeline's own children get SIGTERM).
    """
    live = [p for p in procs if p.poll() is None]
    for sig, wait in ((first, waits[0]), (signal.SIGTERM, waits[1]),
                      (signal.SIGKILL, 5.0)):
        if not live:
            return
        for p in live:
            try:
                p.send_signal(sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for p in live:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        live = [p for p in live if p.poll() is None]


class ChildFailed(Exception):
    """A child process exited before the end of the run."""

    def __init__(self, child: Child) -> None:
        super().__init__(child.name)
        self.child = child


class ForeignPublisher(Exception):
    """A stack topic has a publisher that does not belong to the run."""


class StartTimeout(Exception):
    """The run did not get going within :data:`START_TIMEOUT_S`."""


class Stalled(Exception):
    """A stack stopped advancing for :data:`STALL_S` (the run's ``stall_s``)."""
