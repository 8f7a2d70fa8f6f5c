"""Offline re-navigation of a bag: ``rins replay BAG --offline --out DIR``.

Each stack of the bag is navigated straight from its recorded streams, without DDS, by the
steps of :func:`rins_nav.core.offline.run_offline` with the bag in place of the simulation:

1. The stack's scenario is the one stored with the bag (or ``--params``), with ``nav.*``
   overrides (``--set nav.output_rate_hz=50.0``, ``--set nav.earth_model=wgs84``): the
   recorded world cannot change, the navigation can.
2. Stamps become sample indices with the integer-nanosecond grids of
   :class:`rins_sim.world.grid.SampleGrid` (``k`` of IMU sample, ``j`` of encoder reading);
   a stream with a stamp off its grid, a gap or a duplicate is refused. The times given to
   the core are rebuilt from the indices, ``k * dt`` and ``j * dt_enc``, as the world and
   the nav node compute them, so the core sees the very floats of the live run.
3. The navigator starts from the scenario's true state at ``k = 0`` (as the nav node and
   ``rins sim``) and integrates the recorded samples (the encoder unwrapped and
   interpolated to the IMU stamps for a RINS).
4. Errors against the recorded truth messages at the output stamps and at the last sample,
   as the nav node measures them; the open-loop and closed-form views from the stored
   scenario's world, as ``rins sim``.

Output: ``summary.json`` and ``errors.csv`` (:class:`rins_nav.core.offline.OfflineResult`), in
``DIR`` for a bag with one stack, else in ``DIR/<namespace>`` per stack; the summary has an
extra ``source`` entry naming the bag and the stack.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rins_nav.bag.reader import (
    Bag,
    BagStreams,
    EncoderColumns,
    choose_stacks,
    open_bag,
    read_streams,
    stack_namespaces,
    topic_in,
)
from rins_nav.core import offline
from rins_nav.core.offline import OfflineResult
from rins_nav.core.stream import StreamConfig
from rins_sim.errors import BagError, ConfigError
from rins_sim.world import frames
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import Scenario, format_value, load_scenario
from rins_sim.world.simulate import ImuStream, World

FloatArray = NDArray[np.float64]
Int64Array = NDArray[np.int64]

#: Sections whose parameters an offline replay may change.
RENAV_SECTIONS = ("nav",)


def _on_grid(t_ns: Int64Array, grid: SampleGrid, topic: str) -> Int64Array:
    """Sample indices of stamps; :class:`BagError` naming the first stamp off the grid."""
    k = grid.indices(t_ns)
    off = np.nonzero(k < 0)[0]
    if off.size:
        i = int(off[0])
        raise BagError(f"{topic}: message {i} is stamped {int(t_ns[i])} ns, not on the grid "
                       f"{grid.epoch_ns} ns + k / {grid.rate_hz:g} Hz of the scenario")
    return k


def indices(t_ns: Int64Array, grid: SampleGrid, topic: str, first: int) -> Int64Array:
    """Sample indices of stamps on a grid; they must run ``first, first + 1, ...``.

    Raises
    ------
    BagError
        For a stamp off the grid, a gap, a duplicate or a wrong first index.
    """
    k = _on_grid(t_ns, grid, topic)
    expected = np.arange(first, first + k.shape[0], dtype=np.int64)
    bad = np.nonzero(k != expected)[0]
    if bad.size:
        i = int(bad[0])
        what = "duplicate" if i and k[i] == k[i - 1] else "gap or reordering"
        raise BagError(f"{topic}: sample {int(expected[i])} expected as message {i}, found "
                       f"{int(k[i])} ({what}); a replay needs every sample from {first} on")
    return k


def truth_indices(t_ns: Int64Array, grid: SampleGrid, topic: str) -> Int64Array:
    """Sample indices of the recorded truth: on the IMU grid, ascending from 0.

    A live IMU node publishes the truth at every IMU stamp, or at every
    ``imu.truth_every``-th and the last; a replay needs it at its output rows only
    (checked by :func:`stack_data`).

    Raises
    ------
    BagError
        For a stamp off the grid, a duplicate, a reordering or a first index other than 0.
    """
    k = _on_grid(t_ns, grid, topic)
    if k.shape[0] == 0 or k[0] != 0:
        raise BagError(f"{topic}: the first truth is sample "
                       f"{int(k[0]) if k.shape[0] else 'none'}; a replay starts from the "
                       "truth at sample 0")
    bad = np.nonzero(np.diff(k) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        what = "duplicate" if k[i] == k[i - 1] else "reordering"
        raise BagError(f"{topic}: message {i} is sample {int(k[i])} after sample "
                       f"{int(k[i - 1])} ({what})")
    return k


@dataclass(frozen=True, eq=False)
class StackData:
    """One stack's recorded streams on the core's time base.

    Attributes
    ----------
    namespace : str
    scenario : Scenario
        The stack's scenario, duration cut to the recorded samples.
    k : ndarray of int64, shape (n,)
        IMU sample indices ``1 .. n``.
    omega_is_s, f_s : ndarray, shape (n, 3)
    enc_t_rel : ndarray, shape (m,)
        Encoder times since the start, ``j * dt_enc`` [s].
    enc_angles_rad, enc_rates_rps : ndarray, shape (m, n_axes)
    axis_units : ndarray, shape (n_axes, 3)
    truth_k : ndarray of int64, shape (m,)
        Sample indices of the recorded truth, ascending from 0 to ``n`` (every index, or
        every ``imu.truth_every``-th and ``n``); every output row has its truth.
    truth_C_nb : ndarray, shape (m, 3, 3)
        Recorded truth at ``truth_k`` (from the quaternions).
    truth_v_n : ndarray, shape (m, 3)
    truth_lat_rad, truth_lon_rad, truth_h_m : ndarray, shape (m,)
    """

    namespace: str
    scenario: Scenario
    k: Int64Array
    omega_is_s: FloatArray
    f_s: FloatArray
    enc_t_rel: FloatArray
    enc_angles_rad: FloatArray
    enc_rates_rps: FloatArray
    axis_units: FloatArray
    truth_k: Int64Array
    truth_C_nb: FloatArray
    truth_v_n: FloatArray
    truth_lat_rad: FloatArray
    truth_lon_rad: FloatArray
    truth_h_m: FloatArray

    @property
    def n(self) -> int:
        """IMU samples."""
        return int(self.k.shape[0])


def stack_data(streams: BagStreams, scenario: Scenario, namespace: str = "") -> StackData:
    """Check a stack's streams against its scenario and put them on the core's time base.

    Raises
    ------
    BagError
        For streams that do not fit the scenario's sample grids, or a bag without truth.
    """
    sc = scenario
    epoch = sc.world.epoch_s
    imu, enc, truth = streams.imu, streams.encoder, streams.truth
    if truth is None:
        raise BagError(f"{topic_in(namespace, 'truth')}: missing; the errors are measured "
                       "against the recorded truth")
    grid = SampleGrid(epoch, sc.imu.rate_hz)
    k = indices(imu.t_ns, grid, topic_in(namespace, "imu/data"), 1)
    egrid = SampleGrid(epoch, sc.turntable.encoder_rate_hz)
    j = indices(enc.t_ns, egrid, topic_in(namespace, "encoder"), 0)
    kt = truth_indices(truth.t_ns, grid, topic_in(namespace, "truth"))
    n = int(k.shape[0])
    if n > sc.n_imu_samples:
        raise BagError(f"{topic_in(namespace, 'imu/data')}: {n} samples, more than the "
                       f"scenario's {sc.n_imu_samples}; is the stored scenario the run's?")
    # A recording stopped early holds a prefix of each stream: navigate the samples that
    # have their truth and (RINS) an encoder reading at or after them, as the node would.
    n = min(n, int(kt[-1]))
    if sc.nav.mode == "rins" and j.shape[0]:
        n = min(n, grid.last_index_at_or_before(egrid.offset_ns(int(j[-1]))))
    if n < 1:
        raise BagError(f"{topic_in(namespace, 'imu/data')}: no IMU sample with its truth and "
                       "encoder readings recorded")
    if n < sc.n_imu_samples:
        sc = sc.with_overrides([f"shared.duration_s={format_value(n / sc.imu.rate_hz)}"])
        if sc.n_imu_samples != n:  # pragma: no cover - n / rate * rate rounds back to n
            raise BagError(f"cannot cut the scenario to {n} samples")
        k = k[:n]
    m = int(np.searchsorted(kt, n, side="right"))
    kt = kt[:m]
    rows = np.union1d(offline.output_indices(sc), [n])
    missing = rows[~np.isin(rows, kt)]
    if missing.size:
        raise BagError(f"{topic_in(namespace, 'truth')}: no recorded truth at output row "
                       f"{int(missing[0])} ({missing.size} rows without); the truth was "
                       f"recorded at {m} of the {n + 1} IMU stamps, so the rows of "
                       f"nav.output_rate_hz = {sc.nav.output_rate_hz:g} Hz need other "
                       "stamps; choose an output rate whose rows were recorded")
    q = truth.q_xyzw[:m]
    C = frames.quat_to_dcm(np.stack([q[:, 3], q[:, 0], q[:, 1], q[:, 2]], axis=1))
    _check_encoder(enc, namespace)
    return StackData(
        namespace=namespace, scenario=sc, k=k, omega_is_s=imu.omega_is_s[:n], f_s=imu.f_s[:n],
        enc_t_rel=j * egrid.dt_s, enc_angles_rad=enc.angles_rad, enc_rates_rps=enc.rates_rps,
        axis_units=enc.axis_units, truth_k=kt, truth_C_nb=C, truth_v_n=truth.v_ned[:m],
        truth_lat_rad=truth.lat_rad[:m], truth_lon_rad=truth.lon_rad[:m],
        truth_h_m=truth.h_m[:m])


def _check_encoder(enc: EncoderColumns, namespace: str) -> None:
    if enc.t_ns.shape[0] < 2:
        raise BagError(f"{topic_in(namespace, 'encoder')}: {enc.t_ns.shape[0]} reading(s); "
                       "the interpolation needs two at least")


@dataclass
class _TrueSamples:
    """Measured samples from the bag with the world's error-free values (open loop)."""

    k: Int64Array
    omega_is_s: FloatArray
    omega_true_s: FloatArray
    f_s: FloatArray
    f_true_s: FloatArray


class _BagSamples:
    """The recorded IMU samples chunk by chunk, with the world's error-free values."""

    def __init__(self, data: StackData, world_stream: ImuStream | None) -> None:
        self._data = data
        self._world = world_stream  # None: no open-loop view, no error-free values
        self._done = 0

    def next(self, m: int) -> _TrueSamples:
        sl = slice(self._done, self._done + m)
        self._done += m
        d = self._data
        if self._world is None:
            return _TrueSamples(d.k[sl], d.omega_is_s[sl], d.omega_is_s[sl], d.f_s[sl],
                                d.f_s[sl])
        true = self._world.next(m)
        return _TrueSamples(d.k[sl], d.omega_is_s[sl], true.omega_true_s, d.f_s[sl],
                            true.f_true_s)


def renavigate(data: StackData, *, source: str = "", overrides: Sequence[str] = (),
               chunk: int = offline.CHUNK, open_loop: bool | None = None) -> OfflineResult:
    """Navigate one stack's recorded streams; errors against the recorded truth.

    Parameters
    ----------
    data : StackData
    source : str
        Recorded in the result as the scenario path (e.g. the bag).
    overrides : sequence of str
        Recorded in the result (already applied to ``data.scenario``).
    chunk : int
        IMU samples per navigator call (the result does not depend on it).
    open_loop : bool, optional
        Compute the open-loop view; by default as ``rins sim`` does
        (:func:`rins_nav.core.offline.wants_open_loop`).

    Returns
    -------
    OfflineResult
        As :func:`rins_nav.core.offline.run_offline` makes it.

    Raises
    ------
    ConfigError
        For a scenario the navigation cannot run.
    """
    sc = data.scenario
    offline.check_offline(sc)
    world = World.from_scenario(sc)
    encoder = None
    if sc.nav.mode == "rins":
        want = StreamConfig.from_scenario(sc).axis_units
        got = np.asarray(data.axis_units, dtype=float).reshape(-1, 3)
        if got.shape != want.shape or np.any(np.abs(got - want) > 1e-9):
            raise BagError(f"{topic_in(data.namespace, 'encoder')}: recorded table axes "
                           f"{got.tolist()}, but the scenario's are {want.tolist()}")
        encoder = offline.ArrayEncoder(data.enc_t_rel, data.enc_angles_rad, data.enc_rates_rps)

    def truth_at(k: Int64Array) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                         FloatArray]:
        i = np.searchsorted(data.truth_k, k)  # every row has its truth (stack_data)
        return (data.truth_C_nb[i], data.truth_v_n[i], data.truth_lat_rad[i],
                data.truth_lon_rad[i], data.truth_h_m[i])

    with_ol = offline.wants_open_loop(sc) if open_loop is None else open_loop
    samples = _BagSamples(data, ImuStream(sc, world) if with_ol else None)
    return offline.navigate(sc, world, data.n, samples, encoder, truth_at,
                            scenario_path=source or None, overrides=tuple(overrides),
                            chunk=chunk, open_loop=with_ol)


def check_overrides(overrides: Sequence[str]) -> None:
    """Refuse overrides outside :data:`RENAV_SECTIONS` (the recorded world is fixed).

    Raises
    ------
    ConfigError
    """
    for item in overrides:
        key = item.partition("=")[0].strip()
        section = key.partition(".")[0] if "." in key else ""
        if section not in RENAV_SECTIONS:
            raise ConfigError(
                f"--set {item!r}: only navigation parameters (nav.*) can change when "
                "re-navigating a bag; the recorded data were made with the stored world, "
                "turntable and IMU")


def stack_scenario(bag: Bag, namespace: str, overrides: Sequence[str],
                   params: Path | None) -> Scenario:
    """The scenario of one stack: ``--params`` or the stored one, with the overrides."""
    if params is not None:
        return load_scenario(params, overrides, namespace=namespace.strip("/") or None)
    return bag.scenario(overrides, namespace)


@dataclass(frozen=True)
class RecordingOptions:
    """What ``rins replay --offline`` reads of a recording (:mod:`rins_nav.bag.recording`).

    Attributes
    ----------
    imu, encoder, fix, reference : str or None
        ``--imu-topic``, ``--encoder-topic``, ``--fix-topic``, ``--reference``.
    reference_origin : (lat_deg, lon_deg, h_m) or None
        ``--reference-origin``.
    bag_out : callable or None
        ``bag_out(bag, scenario)`` -> a sink with ``rows(rows)`` and ``close()`` (``--bag-out``,
        :class:`rins_nav.live.bag_out.SolutionBag`).
    """

    imu: str | None = None
    encoder: str | None = None
    fix: str | None = None
    reference: str | None = None
    reference_origin: tuple[float, float, float] | None = None
    bag_out: Any = None

    @property
    def given(self) -> list[str]:
        """The options given (named for a refusal on a bag of rins runs)."""
        names = (("--imu-topic", self.imu), ("--encoder-topic", self.encoder),
                 ("--fix-topic", self.fix), ("--reference", self.reference),
                 ("--reference-origin", self.reference_origin), ("--bag-out", self.bag_out))
        return [n for n, v in names if v is not None]


def _root_scenario(bag: Bag, overrides: Sequence[str], params: Path | None
                   ) -> Scenario | None:
    """The scenario of a whole bag (``--params`` or the stored one).

    None if it has none, or it is a file of several stacks (the stacks of a rins run).
    """
    try:
        if params is not None:
            return load_scenario(params, overrides)
        if bag.scenario_yaml is None:
            return None
        return bag.scenario(overrides)
    except ConfigError:
        if stack_namespaces(bag) and any(n for n in stack_namespaces(bag)):
            return None  # per-stack keys: the stacks' own scenarios decide
        raise


def renavigate_bag(path: str | Path, out: str | Path, *, overrides: Sequence[str] = (),
                   params: Path | None = None, stacks: list[str] | None = None,
                   quiet: bool = False, recording: RecordingOptions | None = None
                   ) -> dict[str, Any]:
    """``rins replay --offline``: navigate a bag; write the files.

    A bag whose parameters navigate measured stamps (``nav.time_base: stamps``: a recording
    of a driver, any rosbag2 bag) goes to :func:`renavigate_recording`; a bag of rins runs
    (its stored scenario, or ``--params``, on the sample grid) is re-navigated stack by
    stack against its recorded truth.

    Returns
    -------
    dict of str to OfflineResult or RecordingResult
        By namespace (``""`` for a recording).

    Raises
    ------
    BagError, ConfigError
    """
    from rins_nav.bag import recording as rec_mod

    check_overrides(overrides)
    results: dict[str, Any] = {}
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    t0 = time.perf_counter()
    opts = recording or RecordingOptions()
    with open_bag(path) as bag:
        root = _root_scenario(bag, overrides, params)
        if root is not None and rec_mod.is_recording_scenario(root):
            if stacks:
                raise ConfigError("--ns is for bags of rins runs (stacks in namespaces); a "
                                  "recording is chosen by --imu-topic")
            results[""] = renavigate_recording(bag, root, out, opts, params=params,
                                               quiet=quiet)
            return results
        if opts.given:
            raise ConfigError(f"{opts.given[0]} is for recordings navigated with the hardware "
                              "parameters (nav.time_base 'stamps'); this bag is re-navigated "
                              "as a rins run on its sample grid")
        if root is None and bag.scenario_yaml is None and params is None:
            raise BagError(f"{bag.path}: no scenario stored with the bag, so it is not a "
                           "recording of a rins run: navigate it with the hardware parameters "
                           "(--params FILE with nav.time_base 'stamps', nav.config_source "
                           "'parameters', nav.initial_state 'parameters'; docs/hardware.md)")
        chosen = choose_stacks(bag, stacks)
        for ns in chosen:
            scenario = stack_scenario(bag, ns, overrides, params)
            t1 = time.perf_counter()
            streams = read_streams(bag, ns)
            t_read = time.perf_counter() - t1
            data = stack_data(streams, scenario, ns)
            result = renavigate(data, source=str(bag.path), overrides=overrides)
            result.timing_s["reading"] = t_read
            target = out / ns.strip("/") if len(chosen) > 1 and ns else out
            source = {"bag": str(bag.path), "namespace": ns or "/",
                      "params": str(params) if params else None}
            p_sum, p_csv = result.write(target, extra={"source": source})
            results[ns] = result
            if not quiet:
                fe = result.final
                span = data.n / data.scenario.imu.rate_hz
                print(f"rins replay: {ns or '/'}: {result.mode}, {data.n} IMU samples "
                      f"({span:g} s) in {time.perf_counter() - t1:.2f} s; final attitude "
                      f"error {np.linalg.norm(fe.attitude_rad[-1]):.3e} rad, position error "
                      f"{np.linalg.norm(fe.position_m[-1]):.3e} m; wrote {p_sum} and {p_csv}",
                      file=sys.stderr)
    if not quiet and len(results) > 1:
        print(f"rins replay: {len(results)} stacks in {time.perf_counter() - t0:.2f} s",
              file=sys.stderr)
    return results


def renavigate_recording(bag: Bag, scenario: Scenario, out: Path, opts: RecordingOptions, *,
                         params: Path | None = None, quiet: bool = False) -> Any:
    """Navigate a recording with the hardware parameters; write the files into ``out``.

    :mod:`rins_nav.bag.recording`: ``solution.csv``, ``summary.json`` (and ``filter.csv``,
    ``errors.csv``, the ``--bag-out`` bag).

    Returns
    -------
    RecordingResult

    Raises
    ------
    BagError, ConfigError
    """
    from rins_nav.bag import recording as rec_mod

    rec_mod.check_recording_scenario(scenario)
    t1 = time.perf_counter()
    topics = rec_mod.choose_topics(bag, scenario, imu=opts.imu, encoder=opts.encoder,
                                   fix=opts.fix, reference=opts.reference)
    data = rec_mod.read_recording(bag, scenario, topics, opts.reference_origin)
    t_read = time.perf_counter() - t1
    say = (lambda m: None) if quiet else (
        lambda m: print(f"rins replay: {m}", file=sys.stderr, flush=True))
    if topics.other_imu:
        say(f"navigating {topics.imu}; the bag's other IMU topics are not: "
            f"{', '.join(topics.other_imu)}")
    sink = opts.bag_out(bag, scenario) if opts.bag_out is not None else None
    files = rec_mod.RecordingOutputs(out, scenario, data)

    def on_rows(rows: Any) -> None:
        files.rows(rows)
        if sink is not None:
            sink.rows(rows)

    try:
        res = rec_mod.navigate_recording(scenario, data, on_rows, files.error_rows)
    finally:
        bag_path = sink.close() if sink is not None else None
    res.timing_s["reading"] = t_read
    for w in res.warnings:
        say(f"warning: {w}")
    source = {"bag": str(bag.path), "storage": bag.storage, "imu_topic": topics.imu,
              "encoder_topic": topics.encoder, "fix_topic": topics.fix,
              "reference": topics.reference, "params": str(params) if params else None,
              "bag_out": str(bag_path) if bag_path else None}
    p_sum = files.close(res, source)
    c = res.core.counters
    fin = res.final
    where = ""
    if fin is not None and len(fin):
        where = (f"; final {np.rad2deg(fin.lat_rad[0]):.7f} deg, "
                 f"{np.rad2deg(fin.lon_rad[0]):.7f} deg, {fin.h_m[0]:.2f} m")
    rej = sum(c.rejected.values())
    say(f"{topics.imu}: {scenario.nav.mode}, {c.integrated} of {data.imu.t_ns.shape[0]} IMU "
        f"samples integrated ({rej} rejected, {c.gaps['imu']} missing) in "
        f"{time.perf_counter() - t1:.2f} s{where}; wrote {res.rows} rows to "
        f"{out / rec_mod.SOLUTION_FILE} and {p_sum}"
        + (f", the bag {bag_path}" if bag_path else ""))
    return res
