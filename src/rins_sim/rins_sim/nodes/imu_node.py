"""The IMU node: ``sensor_msgs/Imu`` of the scenario's IMU on its turntable, and the truth.

Node ``imu``; publishes (relative names, reliable keep-all):

``imu/data`` (``sensor_msgs/Imu``)
    sample ``k = 1 .. round(duration_s * rate_hz)`` stamped ``epoch_s + k / rate_hz``, in the
    sensor frame S (``header.frame_id = sensor_frame_id``): ``angular_velocity`` is
    ``omega_is_s`` [rad/s] and ``linear_acceleration`` the specific force ``f_s`` [m/s^2], both
    with the scenario's error model (``imu.output: increment`` gives the mean over
    ``(t_k-1, t_k]``, ``rate`` the instantaneous value), from
    :class:`rins_sim.world.simulate.ImuStream`, the numbers of an offline run. REP 145:
    orientation not provided (``orientation_covariance[0] = -1``); rate and acceleration
    covariances from the noise model (:func:`rins_sim.ros.convert.imu_covariances`).
``truth`` (``rins_msgs/NavState``, mode TRUTH)
    the true body attitude, velocity and position that the navigation errors are measured
    against, at the IMU stamps ``k = 0, N, 2N, ..`` and ``n`` (``N = imu.truth_every``; 1:
    every stamp), published before sample ``k``.

Parameters: the ``imu`` section and the whole shared section of the scenario table. The
turntable motion (which the gyros sense) is read at start-up from the ``turntable`` node of
the same namespace through its parameter services, within ``imu.config_timeout_s``.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from sensor_msgs.msg import Imu

from rins_msgs.msg import NavState
from rins_sim.nodes.sim_base import SimNode
from rins_sim.ros import convert as rc
from rins_sim.ros import node as ros_node
from rins_sim.ros import params as ros_params
from rins_sim.world.grid import SampleGrid
from rins_sim.world.simulate import ImuStream, World


class ImuNode(SimNode):
    """Publishes the IMU samples and the truth (module docstring).

    Parameters
    ----------
    turntable_node : str
        Node whose ``turntable`` parameters describe the table (relative names resolve in
        this node's namespace).
    **kwargs
        Passed to ``rclpy.node.Node``.

    Raises
    ------
    ConfigError
        For an invalid parameter, or when the turntable node does not answer in time.
    """

    def __init__(self, turntable_node: str = "turntable", **kwargs: Any) -> None:
        super().__init__("imu", **kwargs)
        raw = ros_params.declare_sections(self, {"shared": None, "imu": None})
        ros_params.check_stamp_range(raw["shared"], self.get_fully_qualified_name())
        raw["turntable"] = ros_params.fetch_remote(self, turntable_node, "turntable",
                                                   raw["imu"]["config_timeout_s"])
        where = self.get_fully_qualified_name()
        self.scenario = sc = ros_params.scenario_from_sections(raw, where)
        ros_params.check_stamp_range(sc, where)
        self.world = World.from_scenario(sc)
        self.stream = ImuStream(sc, self.world)
        self.grid = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
        cov_w, cov_f = rc.imu_covariances(self.world.noise, self.grid.dt_s)
        self.codec = rc.imu_codec(sc.world.sensor_frame_id, cov_w, cov_f)
        self.truth_codec = rc.nav_state_codec()
        qos = ros_node.data_qos()
        self.pub_imu = self.create_publisher(Imu, "imu/data", qos)
        self.pub_truth = self.create_publisher(NavState, "truth", qos)
        self.next_k = 0  # next index to publish (truth k, then IMU sample k for k >= 1)
        self.truth_every = sc.imu.truth_every
        self._truth_next = 0  # next index whose truth (if any) is still to be published
        self.truth_published = 0
        self.imu_published = 0
        self._k0 = 0  # first index of the current chunk
        self._omega: list[list[float]] = []
        self._f: list[list[float]] = []
        self._truth: list[bytes | None] = []  # None: no truth message at that index
        self.start_publishing([self.pub_imu, self.pub_truth], self.grid,
                              sc.imu.wait_for_subscribers, sc.imu.wait_timeout_s)
        self.get_logger().info(
            f"{self.stream.n_total} samples at {sc.imu.rate_hz:g} Hz ({sc.imu.output}), "
            f"table {sc.turntable.scheme}, frame {sc.world.sensor_frame_id!r}")

    def _generate(self, k: int, m: int) -> None:
        """Generate the chunk of indices ``k .. k + m - 1`` (IMU samples from the stream)."""
        ks = np.arange(k, k + m, dtype=np.int64)
        n_imu = int(np.count_nonzero(ks >= 1))
        if n_imu:
            s = self.stream.next(n_imu)
            pad = m - n_imu
            self._omega = np.concatenate([np.zeros((pad, 3)), s.omega_is_s]).tolist()
            self._f = np.concatenate([np.zeros((pad, 3)), s.f_s]).tolist()
        self._truth = [None] * m
        at = np.nonzero((ks % self.truth_every == 0) | (ks == self.stream.n_total))[0]
        if at.shape[0]:
            kt = ks[at]
            truth = self.world.truth(kt * self.grid.dt_s)
            values = rc.nav_state_values(
                [self.grid.stamp_ns(int(i)) for i in kt], NavState.MODE_TRUTH, truth.C_nb,
                truth.v_n, truth.lat_rad, truth.lon_rad, truth.h_m, kt.tolist())
            for i, v in zip(at.tolist(), values, strict=True):
                self._truth[i] = self.truth_codec.encode(v)
        self._k0 = k

    def publish_due(self, k_due: int, budget: int) -> bool:
        """Publish truth and samples up to ``k_due``; True once sample ``n`` is out."""
        last = self.stream.n_total
        target = min(k_due, last)
        while self.next_k <= target and budget > 0:
            k = self.next_k
            i = k - self._k0
            if not 0 <= i < len(self._truth):
                self._generate(k, min(target - k + 1, budget))
                i = 0
            if self._truth_next <= k:
                data = self._truth[i]
                if data is not None:
                    if not self.safe_publish(self.pub_truth, data):
                        return False
                    self.truth_published += 1
                self._truth_next = k + 1
            if k >= 1:
                data = self.codec.encode([*rc.stamp_values(self.grid.stamp_ns(k)),
                                          *self._omega[i], *self._f[i]])
                if not self.safe_publish(self.pub_imu, data):
                    return False
                self.imu_published = k
            self.next_k = k + 1
            budget -= 1
        return self.next_k > last

    def diagnostic_values(self) -> dict[str, Any]:
        """Samples published and due."""
        return {"published_imu": self.imu_published, "published_truth": self.truth_published,
                "total_imu": self.stream.n_total}


def main(args: list[str] | None = None) -> int:
    """Entry point ``imu_node``."""
    return ros_node.main(ImuNode, "imu", args)


if __name__ == "__main__":
    sys.exit(main())
