"""A foreign IMU and encoder driver for the hardware-in-the-loop tests (not rins_sim).

It publishes what a real driver publishes: ``sensor_msgs/Imu`` with instantaneous rates and
specific forces (REP 145, its own covariances and frame id) and
``rins_msgs/EncoderReading`` at stamps that jitter by up to +-5 % of the interval, with 1 %
of the samples dropped and no truth. The values come from a rins world (``rins sim``'s
models: body, table, IMU errors) evaluated at the jittered stamps, so the test knows the
true state at every stamp.

Run as ``python -m rins_testing.hil_peer --params FILE --ns /hil`` (with
:func:`rins_testing.child_env`); it waits until the navigation node has subscribed, publishes
everything as fast as the reliable keep-all queues take it, prints ``DONE <n_imu> <n_enc>``
and exits when every message is acknowledged.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

JITTER = 0.05
"""Stamp jitter, fraction of the nominal interval (uniform)."""
DROP = 0.01
"""Fraction of IMU samples and encoder readings dropped."""
FRAME = "hw_imu"
"""The driver's IMU frame id."""
BODY = "hw_base"
"""The driver's body frame id."""


@dataclass(frozen=True)
class HilStreams:
    """The driver's streams: stamps [ns] and values (sensor frame; table angles, rates)."""

    imu_ns: np.ndarray
    omega_is_s: np.ndarray
    f_s: np.ndarray
    enc_ns: np.ndarray
    angles_rad: np.ndarray
    rates_rps: np.ndarray
    axis_units: np.ndarray
    t_imu_rel_s: np.ndarray
    world: object
    fix_ns: np.ndarray
    fix_lat_lon_h: np.ndarray


def streams(scenario, seed: int = 3, fix_rate_hz: float = 0.0, fix_sigma_m: float = 1.0
            ) -> HilStreams:
    """Jittered, thinned sensor streams of a scenario's world (see the module docstring);
    with ``fix_rate_hz``, GNSS-like position fixes on whole multiples of ``1 / fix_rate_hz``
    (truth plus white noise of ``fix_sigma_m`` on north, east and down)."""
    from rins_sim.world.simulate import World

    sc = scenario
    world = World.from_scenario(sc)
    rng = np.random.default_rng(seed)
    epoch_ns = int(round(sc.world.epoch_s * 1e9))

    def stamps(rate: float, n: int) -> np.ndarray:
        dt = 1.0 / rate
        t = np.arange(n + 1) * dt + rng.uniform(-JITTER, JITTER, n + 1) * dt
        t[0] = 0.0  # the first sample is the initial state's stamp
        keep = np.ones(n + 1, dtype=bool)
        keep[1:] = rng.random(n) >= DROP
        return t[keep]

    n = sc.n_imu_samples
    t_imu = stamps(sc.imu.rate_hz, n)
    tr = world.truth(t_imu)
    w_true, f_true = tr.omega_is_s, tr.f_s
    omega = w_true + world.errors.gyro_error(w_true)
    f = f_true + world.errors.accel_error(f_true)
    n_enc = int(sc.world.duration_s * sc.turntable.encoder_rate_hz) + 2  # past the last IMU
    t_enc = stamps(sc.turntable.encoder_rate_hz, n_enc)
    ang, rat = world.encoder.read(t_enc)

    def to_ns(t: np.ndarray) -> np.ndarray:
        return epoch_ns + np.rint(t * 1e9).astype(np.int64)

    t_fix = (np.arange(1, int(sc.world.duration_s * fix_rate_hz) + 1) / fix_rate_hz
             if fix_rate_hz > 0.0 else np.zeros(0))
    fixes = np.zeros((t_fix.shape[0], 3))
    if t_fix.shape[0]:
        from rins_sim.world import earth

        tf = world.truth(t_fix)
        noise = fix_sigma_m * rng.standard_normal((t_fix.shape[0], 3))
        fixes[:] = np.stack(earth.offset_position(tf.lat_rad, tf.lon_rad, tf.h_m, noise),
                            axis=1)
    return HilStreams(to_ns(t_imu), omega, f, to_ns(t_enc), ang, rat,
                      world.table.axis_units, t_imu, world, to_ns(t_fix), fixes)


def main(argv: list[str] | None = None) -> int:
    """Publish the streams of a scenario; return the exit status."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

    from rins_msgs.msg import EncoderAxis, EncoderReading
    from rins_sim.world.scenario import load_scenario

    parser = argparse.ArgumentParser(prog="hil_peer")
    parser.add_argument("--params", required=True)
    parser.add_argument("--ns", default="/hil")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--fix-rate", type=float, default=0.0, help="GNSS fixes [Hz]")
    args = parser.parse_args(argv)
    s = streams(load_scenario(args.params), fix_rate_hz=args.fix_rate)
    rclpy.init()
    node = rclpy.create_node("hw_driver", namespace=args.ns)
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE)
    pub_imu = node.create_publisher(Imu, "imu/data", qos)
    pub_enc = node.create_publisher(EncoderReading, "encoder", qos)
    pub_fix = node.create_publisher(NavSatFix, "gnss/fix", qos)
    deadline = time.monotonic() + args.timeout
    try:
        while (pub_imu.get_subscription_count() < 1 or pub_enc.get_subscription_count() < 1
               or (args.fix_rate > 0.0 and pub_fix.get_subscription_count() < 1)):
            if time.monotonic() > deadline:
                print("TIMEOUT waiting for the navigation node", flush=True)
                return 1
            rclpy.spin_once(node, timeout_sec=0.05)
        imu = Imu()
        imu.header.frame_id = FRAME
        imu.orientation_covariance = [-1.0] + [0.0] * 8
        imu.angular_velocity_covariance = [1e-6, 0.0, 0.0, 0.0, 1e-6, 0.0, 0.0, 0.0, 1e-6]
        imu.linear_acceleration_covariance = [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4]
        enc = EncoderReading()
        enc.header.frame_id = BODY
        enc.child_frame_id = FRAME
        enc.axes = [EncoderAxis(name=f"axis{i}") for i in range(s.axis_units.shape[0])]
        for a, u in zip(enc.axes, s.axis_units, strict=True):
            a.axis.x, a.axis.y, a.axis.z = (float(x) for x in u)

        def publish_encoder(j: int) -> None:
            sec, nsec = divmod(int(s.enc_ns[j]), 1_000_000_000)
            enc.header.stamp.sec, enc.header.stamp.nanosec = sec, nsec
            for a, ang, rat in zip(enc.axes, s.angles_rad[j], s.rates_rps[j], strict=True):
                a.angle, a.rate = float(ang), float(rat)
            pub_enc.publish(enc)

        fix = NavSatFix()
        fix.header.frame_id = "gnss"
        fix.status.status = NavSatStatus.STATUS_FIX
        fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN

        def publish_fix(j: int) -> None:
            sec, nsec = divmod(int(s.fix_ns[j]), 1_000_000_000)
            fix.header.stamp.sec, fix.header.stamp.nanosec = sec, nsec
            lat, lon, h = s.fix_lat_lon_h[j]
            fix.latitude, fix.longitude, fix.altitude = (math.degrees(lat), math.degrees(lon),
                                                         float(h))
            pub_fix.publish(fix)

        # the fixes first, acknowledged before the IMU stream starts: this driver publishes
        # much faster than real time, and a fix sent with its IMU stamp could reach the
        # node's callback many seconds (of stamps) after its epoch; even so, under load
        # some are handed to the callback late (the test accounts for them; a paced
        # receiver's latency is what the core's late-fix test covers)
        for j in range(s.fix_ns.shape[0]):
            publish_fix(j)
        if not pub_fix.wait_for_all_acked(Duration(seconds=max(1.0, deadline - time.monotonic()))):
            print("TIMEOUT: fixes not acknowledged", flush=True)
            return 1
        ie = 0
        for i in range(s.imu_ns.shape[0]):
            # encoder readings up to this IMU stamp first, as a driver stream would interleave
            while ie < s.enc_ns.shape[0] and s.enc_ns[ie] <= s.imu_ns[i]:
                publish_encoder(ie)
                ie += 1
            sec, nsec = divmod(int(s.imu_ns[i]), 1_000_000_000)
            imu.header.stamp.sec, imu.header.stamp.nanosec = sec, nsec
            w, f = s.omega_is_s[i], s.f_s[i]
            imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (
                float(w[0]), float(w[1]), float(w[2]))
            la = imu.linear_acceleration
            la.x, la.y, la.z = float(f[0]), float(f[1]), float(f[2])
            pub_imu.publish(imu)
        for j in range(ie, s.enc_ns.shape[0]):
            publish_encoder(j)
        ie = s.enc_ns.shape[0]
        for p in (pub_imu, pub_enc, pub_fix):
            p.wait_for_all_acked(Duration(seconds=max(1.0, deadline - time.monotonic())))
        print(f"DONE {s.imu_ns.shape[0]} {ie}", flush=True)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
