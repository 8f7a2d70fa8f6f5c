"""The navigation node: CINS or RINS live, from IMU and encoder topics, with its errors.

Node ``nav``; subscribes (relative names, reliable keep-all) to ``imu/data``
(``sensor_msgs/Imu``, sensor frame), ``encoder`` (``rins_msgs/EncoderReading``, RINS only)
and ``truth`` (``rins_msgs/NavState``, optional), and publishes ``nav/state``
(``NavState``) at ``nav.output_rate_hz``, the same states as ``nav/odometry`` and
``nav/fix`` (REP 103/105, :mod:`rins_nav.nodes.std_outputs`), ``nav/error`` (``NavError``)
for the rows whose truth has arrived, and its health and counters on ``/diagnostics``
(:class:`rins_sim.ros.health.InputHealth`: OK, WARN on a low input rate or rejections,
ERROR on stale inputs or a RINS stopped by an encoder drop-out).

The node is a thin adapter: it decodes each message, pushes it into the streaming navigator
(:class:`rins_nav.core.stream.StreamNavigator`, the same code ``rins sim`` and bag replay
feed), polls it, and publishes the rows it emits. Everything about stamps, order, holes,
the encoder and the navigator lives there (its module docstring), so a live run of a
scenario gives ``rins sim``'s numbers, and a node on hardware topics runs the same
navigation.

Configuration: the ``shared`` and ``nav`` sections of the scenario table. With
``nav.config_source: peers`` the ``imu`` and ``turntable`` sections are read at start-up
from the ``imu`` and ``turntable`` nodes of the namespace (their parameter services,
``nav.config_timeout_s``); with ``parameters`` the node needs no peer (``nav.imu_rate_hz``,
``nav.imu_output``, ``nav.table_axes``, ``nav.encoder_rate_hz``). ``nav.time_base: stamps``
takes hardware stamps as measured; ``nav.initial_state: parameters`` starts from
``nav.initial_*`` instead of the simulated world's start.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState, NavSatFix, NavSatStatus

from rins_msgs.msg import EncoderReading, FilterState, NavError, NavState
from rins_nav.core.mechanization import Navigator
from rins_nav.core.stream import REJECT_KINDS, Rows, StreamConfig, StreamNavigator
from rins_nav.nodes.std_outputs import StdMessages, StdOutputs
from rins_sim.errors import ConfigError
from rins_sim.ros import convert as rc
from rins_sim.ros import node as ros_node
from rins_sim.ros import params as ros_params
from rins_sim.ros import std_convert
from rins_sim.ros.health import DropoutWatch, InputHealth
from rins_sim.world.imu_model import NoiseModel

__all__ = ["REJECT_KINDS", "NavNode", "main"]

JOINT_STATES_TOPIC = "joint_states"
"""The table as ``sensor_msgs/JointState`` (``nav.encoder_source: joint_states``)."""
FIX_INPUT_TOPIC = "gnss/fix"
"""Position fixes for the filter (``sensor_msgs/NavSatFix``; ``nav.fix_source: topic``)."""

BATCH_S = 0.005
"""Shortest interval between two integrations [s] (wall clock); samples that arrive in
between are integrated together by a timer of that period. An integration call costs about
0.4 ms of Python whatever its length, so at 10x real time (5000 messages/s) a 1 ms batch
spent 70-100 us per message and a 5 ms one 25-40 us; 5 ms is far below the output period
(100 ms at 10 Hz), and a sample that arrives after a quiet interval is integrated at once."""
BATCH_NS = int(BATCH_S * 1e9)


class NavNode(Node):
    """The navigation node (module docstring).

    Parameters
    ----------
    imu_node, turntable_node : str
        Peers whose parameters describe the IMU and the table (``nav.config_source:
        peers``; relative names resolve in this node's namespace).
    **kwargs
        Passed to ``rclpy.node.Node``.

    Raises
    ------
    ConfigError
        For an invalid parameter, a scenario the navigation cannot run, or peers that do
        not answer in time.
    """

    exit_status: int | None = None

    def __init__(self, imu_node: str = "imu", turntable_node: str = "turntable",
                 **kwargs: Any) -> None:
        super().__init__("nav", **kwargs)
        where = self.get_fully_qualified_name()
        raw = ros_params.declare_sections(self, {"shared": None, "nav": None})
        ros_params.check_stamp_range(raw["shared"], where)
        peers = raw["nav"]["config_source"] == "peers"
        if peers:
            timeout = raw["nav"]["config_timeout_s"]
            raw["imu"] = ros_params.fetch_remote(self, imu_node, "imu", timeout)
            raw["turntable"] = ros_params.fetch_remote(self, turntable_node, "turntable",
                                                       timeout)
        self.scenario = sc = ros_params.scenario_from_sections(raw, where)
        ros_params.check_stamp_range(sc, where)
        try:
            self.cfg = cfg = StreamConfig.from_scenario(sc)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        self.core = StreamNavigator(cfg)
        self.mode = cfg.mode
        self.mode_id = rc.MODES[self.mode]
        self.add_post_set_parameters_callback(self._on_params)
        self.rejects = ros_node.RejectCounter(self.get_logger(), REJECT_KINDS)
        self.published = {"state": 0, "error": 0}
        self.final_error: NavError | None = None
        self._last_poll_ns = 0
        self._hole_note = ""
        self._last_imu_ns: int | None = None
        self.time_jump = ""  # the refusal of a stamp jump (stamps mode), an ERROR
        self.nonfinite = ""  # the first non-finite solution, an ERROR
        self.jump_limit_ns = int(max(10.0 * cfg.max_wait_s, 100.0 / cfg.imu_rate_hz, 1.0)
                                 * rc.NS_PER_S)
        self._start_warned = False

        noise = NoiseModel.from_config(sc.imu) if peers else None
        cov = rc.imu_covariances(noise, 1.0 / cfg.imu_rate_hz) if noise else ([0.0] * 9,) * 2
        self.imu_codec = rc.imu_codec(cfg.sensor_frame_id, *cov)
        if cfg.rins:
            self.enc_codec = rc.encoder_codec(
                cfg.body_frame_id, cfg.sensor_frame_id, cfg.axis_units,
                np.deg2rad(sc.turntable.encoder_resolution_deg) if peers else 0.0)
        self.state_codec = rc.nav_state_codec()
        qos = ros_node.data_qos(best_effort=sc.nav.input_reliability == "best_effort")
        out_qos = ros_node.output_qos(sc.nav.output_history)
        self.pub_state = self.create_publisher(NavState, "nav/state", out_qos)
        self.pub_error = self.create_publisher(NavError, "nav/error", out_qos)
        ini = cfg.initial  # the local ENU frame of nav/odometry sits at the start
        self.std_outputs = StdOutputs(self, StdMessages(
            ini.lat_rad, ini.lon_rad, ini.h_m, sc.nav.odom_frame_id, sc.world.body_frame_id,
            sc.nav.fix_frame_id), out_qos)
        self.create_subscription(Imu, "imu/data", self._on_imu, qos, raw=True)
        if cfg.rins and cfg.encoder_source == "joint_states":
            self.create_subscription(JointState, JOINT_STATES_TOPIC, self._on_joint_state, qos)
        elif cfg.rins:
            self.create_subscription(EncoderReading, "encoder", self._on_encoder, qos,
                                     raw=True)
        self.create_subscription(NavState, "truth", self._on_truth, qos, raw=True)
        if cfg.filter is not None:
            self.pub_filter = self.create_publisher(FilterState, "nav/filter", out_qos)
            if cfg.filter.fix_every and cfg.filter.fix_source == "topic":
                self.create_subscription(NavSatFix, FIX_INPUT_TOPIC, self._on_fix, qos)
        expected = {"imu/data": cfg.imu_rate_hz}
        self._enc_name = JOINT_STATES_TOPIC if cfg.encoder_source == "joint_states" \
            else "encoder"
        if cfg.rins:
            expected[self._enc_name] = cfg.encoder_rate_hz
        if self.core.grid:  # a simulation: the truth at every imu.truth_every-th IMU stamp
            expected["truth"] = cfg.imu_rate_hz / (sc.imu.truth_every if peers else 1)
        self.health = InputHealth(expected, sc.nav.health_window_s,
                                  sc.nav.health_min_rate_fraction, sc.nav.health_stale_s)
        self.dropout = DropoutWatch()
        self.diagnostics = ros_node.Diagnostics(self, self._diag_values, self._diag_state)
        self.create_timer(0.05, self._poll, clock=ros_node.steady_clock())
        self.create_timer(BATCH_S, self._poll, clock=ros_node.steady_clock())
        _warm_up()
        self._publish()  # a CINS on the grid has its initial row already
        self.get_logger().info(
            f"{self.mode.upper()} ({cfg.time_base} time base, {cfg.samples} samples): "
            + (f"{cfg.n_imu} IMU samples" if cfg.n_imu is not None else "until stopped")
            + f" at {cfg.imu_rate_hz:g} Hz"
            + (f", encoder at {cfg.encoder_rate_hz:g} Hz" if cfg.rins else "")
            + f", outputs at {cfg.output_rate_hz:g} Hz")

    # -- the core's state, for diagnostics and tests ----------------------------------------
    @property
    def navigator(self) -> Navigator | None:
        """The core's navigator (None until the encoder brackets the start)."""
        return self.core.navigator

    @property
    def k_done(self) -> int:
        """Last integrated sample (grid index, or stamp [ns])."""
        return self.core.last_key

    @property
    def state(self) -> str:
        """``waiting for data``, ``running`` or ``done``."""
        return self.core.status

    @property
    def integrated(self) -> int:
        """IMU samples integrated."""
        return self.core.counters.integrated

    @property
    def gave_up(self) -> dict[str, int]:
        """Messages given up after ``nav.max_wait_s``, by kind."""
        return self.core.counters.gave_up

    # -- parameters ----------------------------------------------------------------------
    def _on_params(self, params: list[Any]) -> None:
        import dataclasses

        change = {p.name: p.value for p in params
                  if p.name in ("max_wait_s", "max_encoder_gap_s")}
        if change:
            self.core.cfg = self.cfg = dataclasses.replace(self.cfg, **change)

    # -- input: decode and push ------------------------------------------------------------
    # Subscriptions take the serialized bytes: the fixed-layout codecs read the few varying
    # fields directly (microseconds); bytes of another layout (another frame_id, other axes,
    # a foreign driver's covariances) are deserialized and pushed with what the core checks.
    def _on_imu(self, data: bytes) -> None:
        recv = ros_node.monotonic_ns()
        v = self.imu_codec.decode(data)
        if v is not None:
            stamp = v[0] * rc.NS_PER_S + v[1]
            if self._jumped(stamp):
                return
            r = self.core.push_imu(stamp, v[2:5], v[5:8], recv)
        else:
            msg = self.imu_codec.deserialize(data)
            stamp, w, f = rc.imu_from_msg(msg)
            if self._jumped(stamp):
                return
            r = self.core.push_imu(stamp, w, f, recv, frame_id=msg.header.frame_id)
        self._after_push(r, recv)

    def _jumped(self, stamp_ns: int) -> bool:
        """Refuse an IMU stamp far past the last one (stamps mode).

        A driver whose clock jumped from 0..2 s to the wall clock navigated into NaN while
        the node said OK. Far: more than ``jump_limit_ns`` (10 x nav.max_wait_s, 100 sample
        intervals, 1 s, whichever is longest). From then on the node refuses every IMU
        message (counted as ``rejected_time_jump``) and reports ERROR; a new time base needs
        a restart.
        """
        if self.core.grid:
            return False
        counts = self.rejects.counts
        if self.time_jump:
            counts["time_jump"] = counts.get("time_jump", 0) + 1  # said once, counted
            return True
        last = self._last_imu_ns
        if last is not None and stamp_ns - last > self.jump_limit_ns:
            self.time_jump = (f"IMU stamps jumped by {(stamp_ns - last) * 1e-9:.6g} s (from "
                              f"{last * 1e-9:.6f} s to {stamp_ns * 1e-9:.6f} s), more than "
                              f"{self.jump_limit_ns * 1e-9:g} s: refused from here on (a "
                              "driver clock restarted or changed?); restart the node to "
                              "navigate on the new time base")
            self.get_logger().error(self.time_jump)
            counts["time_jump"] = counts.get("time_jump", 0) + 1
            self.diagnostics.publish()
            return True
        if last is None or stamp_ns > last:
            self._last_imu_ns = stamp_ns
        return False

    def _on_encoder(self, data: bytes) -> None:
        v = self.enc_codec.decode(data)
        if v is not None:
            r = self.core.push_encoder(v[0] * rc.NS_PER_S + v[1], v[2::2], v[3::2])
        else:
            msg = self.enc_codec.deserialize(data)
            stamp, ang, rat, units = rc.encoder_from_msg(msg)
            r = self.core.push_encoder(stamp, ang, rat, (msg.header.frame_id,
                                                         msg.child_frame_id), units)
        self._after_push(r, ros_node.monotonic_ns())

    def _on_joint_state(self, msg: JointState) -> None:
        """The table from ``sensor_msgs/JointState`` (``nav.encoder_source: joint_states``)."""
        r = self.core.push_joint_state(rc.from_time(msg.header.stamp), msg.name,
                                       msg.position, msg.velocity)
        self._after_push(r, ros_node.monotonic_ns())

    def _on_truth(self, data: bytes) -> None:
        v = self.state_codec.decode(data)
        if v is not None:
            stamp, mode, frame, q = v[0] * rc.NS_PER_S + v[1], v[2], rc.NED_FRAME, v[3:7]
            vel, lat, lon, h = v[10:13], v[13], v[14], v[15]
        else:
            msg = self.state_codec.deserialize(data)
            stamp, mode, frame = rc.from_time(msg.header.stamp), msg.mode, msg.header.frame_id
            o, w = msg.orientation, msg.velocity_ned
            q, vel = (o.x, o.y, o.z, o.w), (w.x, w.y, w.z)
            lat, lon, h = msg.latitude, msg.longitude, msg.height
        if frame != rc.NED_FRAME or mode != NavState.MODE_TRUTH:
            return self.rejects.reject("wrong_frame_id", f"truth frame_id {frame!r} / mode "
                                       f"{mode}, expected {rc.NED_FRAME!r} / TRUTH")
        r = self.core.push_truth(stamp, (q[3], q[0], q[1], q[2]), vel, lat, lon, h)
        self._after_push(r, ros_node.monotonic_ns())

    def _after_push(self, reject: tuple[str, str] | None, now_ns: int) -> None:
        if reject is not None:
            self.rejects.reject(*reject)
        if now_ns - self._last_poll_ns >= BATCH_NS:  # immediate at low rates, batched at high
            self._poll()

    # -- integrate and publish -------------------------------------------------------------
    def _poll(self) -> None:
        now = ros_node.monotonic_ns()
        self._last_poll_ns = now
        if self.core.done and not self.core.waiting_for_truth and not self.core.has_output:
            return
        self.core.poll(now)
        note = self.core.hole_note
        if note and note != self._hole_note:
            self._hole_note = note
            self.get_logger().warning(note)
        if self.core.start_check.note and not self._start_warned:
            self._start_warned = True
            self.get_logger().warning(self.core.start_check.note)
            self.diagnostics.publish()
        self._publish()

    def _on_fix(self, msg: NavSatFix) -> None:
        """A position fix for the filter (``nav.fix_source: topic``); no-fix status skipped."""
        if msg.status.status < NavSatStatus.STATUS_FIX:
            return
        stamp, lat, lon, h = std_convert.navsatfix_values(msg)
        rej = self.core.push_fix(stamp, lat, lon, h)
        if rej is not None:
            self.rejects.reject(*rej)

    def _samples(self, rows: Rows) -> list[int]:
        return (rows.key if self.core.grid else rows.samples).tolist()

    def _check_finite(self, rows: Rows) -> None:
        """The first row whose solution is not finite is an ERROR (said once)."""
        if self.nonfinite:
            return
        bad = ~(np.isfinite(rows.v_n).all(axis=1) & np.isfinite(rows.lat_rad)
                & np.isfinite(rows.lon_rad) & np.isfinite(rows.h_m)
                & np.isfinite(rows.C_nb).all(axis=(1, 2)))
        if bad.any():
            i = int(np.argmax(bad))
            self.nonfinite = (f"the navigation solution is not finite (NaN or Inf) from "
                              f"stamp {rows.stamp_ns[i] * 1e-9:.6f} s, sample "
                              f"{self._samples(rows)[i]}: its outputs are invalid from there")
            self.get_logger().error(self.nonfinite)
            self.diagnostics.publish()

    def _publish(self) -> None:
        for rows in self.core.take():
            self._check_finite(rows)
            for values in rc.nav_state_values(rows.stamp_ns.tolist(), self.mode_id, rows.C_nb,
                                              rows.v_n, rows.lat_rad, rows.lon_rad, rows.h_m,
                                              self._samples(rows)):
                self.pub_state.publish(self.state_codec.encode(values))
            cov = rows.filter_cov
            self.std_outputs.publish(rows.stamp_ns.tolist(), rows.C_nb, rows.v_n, rows.lat_rad,
                                     rows.lon_rad, rows.h_m,
                                     None if cov is None else cov[:, :9, :9])
            if cov is not None and rows.filter_est is not None:
                for i, stamp in enumerate(rows.stamp_ns.tolist()):
                    self.pub_filter.publish(rc.filter_state_msg(
                        stamp, self.mode_id, rows.filter_est[i], cov[i]))
            self.published["state"] += len(rows)
        for rows in self.core.take_errors():
            e = rows.errors
            assert e is not None
            for i, (stamp, k) in enumerate(zip(rows.stamp_ns.tolist(), self._samples(rows),
                                               strict=True)):
                msg = rc.nav_error_msg(stamp, self.mode_id, e.attitude_rad[i],
                                       e.velocity_mps[i], e.position_m[i], k)
                self.pub_error.publish(msg)
                self.published["error"] += 1
                if self.core.grid and k == self.cfg.n_imu:
                    self.final_error = msg
                    self.get_logger().info(
                        f"final ({self.mode}, k = {k}): attitude error "
                        f"{np.linalg.norm(e.attitude_rad[i]):.3e} rad, velocity error "
                        f"{np.linalg.norm(e.velocity_mps[i]):.3e} m/s, position error "
                        f"{np.linalg.norm(e.position_m[i]):.3e} m")
                    self.diagnostics.publish()

    # -- diagnostics ---------------------------------------------------------------------
    def latency_percentiles_ms(self) -> tuple[float, float, float]:
        """p50, p99 and max of the per-sample latency (receipt to integration) [ms]."""
        return self.core.latency_percentiles_ms()

    def _diag_state(self) -> tuple[int, str]:
        core, c = self.core, self.core.counters
        done = self.state == "done"
        gaps = self.rejects.counts["encoder_gap"]
        fault = self.nonfinite or self.time_jump
        if self.cfg.rins and not done and self.dropout.update(core.encoder_front, gaps):
            fault = (f"RINS stopped on an encoder drop-out: readings more than "
                     f"nav.max_encoder_gap_s = {self.cfg.max_encoder_gap_s:g} s after the last "
                     f"accepted one ({core.encoder_front}) are rejected ({gaps} so far)")
        n = self.cfg.n_imu
        return self.health.update(
            ros_node.monotonic_ns(), self.get_clock().now().nanoseconds,
            {"imu/data": c.received["imu"], self._enc_name: c.received["encoder"],
             "truth": c.received["truth"]}, self.rejects.counts,
            finished={"imu/data": done or (n is not None and core.last_key >= n),
                      self._enc_name: done or core.encoder_complete,
                      "truth": done or (n is not None and core.truth_max >= n)},
            fault=fault, state=self.state, warning=core.start_check.note)

    def _diag_values(self) -> dict[str, Any]:
        c = self.core.counters
        p50, p99, pmax = self.latency_percentiles_ms()
        vals: dict[str, Any] = {
            "state": self.state, "mode": self.mode, "time_base": self.cfg.time_base,
            "k_done": self.k_done, "total_imu": self.cfg.n_imu or 0,
            "integrated_imu": c.integrated, "received_imu": c.received["imu"],
            "received_encoder": c.received["encoder"], "received_truth": c.received["truth"],
            "published_state": self.published["state"],
            "published_error": self.published["error"],
            "rows_without_truth": c.rows_without_truth,
            "buffered_imu": self.core.buffered,
            "state_subscribers": self.pub_state.get_subscription_count(),
            "error_subscribers": self.pub_error.get_subscription_count(),
            "latency_p50_ms": p50, "latency_p99_ms": p99, "latency_max_ms": pmax,
            "latency_samples": len(self.core.latencies_ns),
        }
        if self.state == "done":
            from rclpy.duration import Duration

            vals["all_acked"] = all(p.wait_for_all_acked(Duration(seconds=0))
                                    for p in (self.pub_state, self.pub_error))
        vals.update({f"rejected_{k}": v for k, v in self.rejects.counts.items()})
        vals.update({f"gave_up_{k}": v for k, v in c.gave_up.items()})
        if not self.core.grid:
            vals.update({f"missing_{k}": v for k, v in c.gaps.items()})
        if self.core.filter is not None:
            fs = self.core.filter.summary
            vals.update({"filter_epochs": fs.epochs, "filter_fixes": fs.fix,
                         "filter_fixes_dropped": fs.fix_dropped,
                         "filter_zupt": fs.zupt, "filter_velocity": fs.velocity,
                         "filter_aligning": self.core.filter.aligning})
        return vals


def _warm_up() -> None:
    """Load the compiled kernels now, so the first live samples do not wait for them."""
    from rins_nav.core.mechanization import interpolate_encoder

    t = np.array([0.005, 0.01])
    ang, rat = interpolate_encoder(np.array([0.0, 0.02]), np.zeros((2, 1)), np.zeros((2, 1)), t,
                                   unwrap=False)
    for samples in ("mean", "instantaneous"):
        nav = Navigator(0.0, np.eye(3), np.zeros(3), 0.6, 0.9, 0.0, axes=("x",),
                        angles0_rad=[0.0], rates0_rps=[0.0], samples=samples)
        nav.update_rates(t, np.zeros((2, 3)), np.tile([0.0, 0.0, -9.8], (2, 1)), ang, rat)
        Navigator(0.0, np.eye(3), np.zeros(3), 0.6, 0.9, 0.0, samples=samples).update_rates(
            t, np.zeros((2, 3)), np.tile([0.0, 0.0, -9.8], (2, 1)))


def main(args: list[str] | None = None) -> int:
    """Entry point ``nav_node``."""
    return ros_node.main(NavNode, "nav", args)


if __name__ == "__main__":
    sys.exit(main())
