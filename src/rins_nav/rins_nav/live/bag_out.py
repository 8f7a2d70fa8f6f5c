"""``rins replay BAG --offline --bag-out DIR2``: the recording with its solution beside it.

A new bag (rins's writer: MCAP with CRCs) that holds every topic and message of the input
bag, byte for byte with its log times, definitions and offered QoS, plus the solution as the
navigation node publishes it: ``nav/state`` (``rins_msgs/NavState``), ``nav/odometry``
(``nav_msgs/Odometry``, REP 105) and ``nav/fix`` (``sensor_msgs/NavSatFix``), logged at
their stamps, so that a viewer (Foxglove, rviz2 with ``ros2 bag play``) overlays the solution
on the recording.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.bag.reader import Bag
from rins_nav.bag.writer import BagWriter
from rins_nav.core.stream import Rows
from rins_sim.errors import BagError

STATE_TOPIC = "/nav/state"
ODOMETRY_TOPIC = "/nav/odometry"
FIX_TOPIC = "/nav/fix"


class SolutionBag:
    """The input bag copied into ``path``, then the solution rows as they come.

    Parameters
    ----------
    path : Path
        The new bag directory (must not exist).
    bag : Bag
        The recording (open).
    scenario : Scenario
        Its navigation parameters (frame ids, the start position: the Odometry origin).

    Raises
    ------
    BagError
        If ``path`` exists, or the input already has a solution topic.
    """

    def __init__(self, path: Path, bag: Bag, scenario: Any) -> None:
        from rins_nav.nodes.std_outputs import StdMessages
        from rins_sim.ros import convert as rc

        taken = [t for t in (STATE_TOPIC, ODOMETRY_TOPIC, FIX_TOPIC) if t in bag.topics]
        if taken:
            raise BagError(f"--bag-out: the input bag has {', '.join(taken)} already; the "
                           "solution would be mixed with it")
        self._rc = rc
        self.mode_id = rc.MODES[scenario.nav.mode]
        self.writer = BagWriter(path)
        self.writer.open()
        try:
            for topic, info in bag.topics.items():
                qos, digest = bag.offered_qos(topic)
                kw = {"qos": qos} if qos else {}
                self.writer.add_topic(topic, info.msgtype, msgdef=info.definition or None,
                                      rihs01=digest or None, **kw)
            for topic, t_ns, data in bag.messages():
                self.writer.write(topic, t_ns, data)
            self.writer.add_topic(STATE_TOPIC, "rins_msgs/msg/NavState")
            self.writer.add_topic(ODOMETRY_TOPIC, "nav_msgs/msg/Odometry")
            self.writer.add_topic(FIX_TOPIC, "sensor_msgs/msg/NavSatFix")
        except BaseException:
            self.writer.close()
            raise
        nv, w = scenario.nav, scenario.world
        self.state_codec = rc.nav_state_codec()
        self.std = StdMessages(np.deg2rad(nv.initial_latitude_deg),
                               np.deg2rad(nv.initial_longitude_deg), nv.initial_height_m,
                               nv.odom_frame_id, w.body_frame_id, nv.fix_frame_id)

    def rows(self, rows: Rows) -> None:
        """Write the solution messages of a block of rows (as the node publishes them)."""
        stamps = rows.stamp_ns.tolist()
        for values in self._rc.nav_state_values(stamps, self.mode_id, rows.C_nb, rows.v_n,
                                                 rows.lat_rad, rows.lon_rad, rows.h_m,
                                                 rows.samples.tolist()):
            t = values[0] * 1_000_000_000 + values[1]
            self.writer.write(STATE_TOPIC, t, self.state_codec.encode(values))
        cov = rows.filter_cov
        odom, fix = self.std.encode(stamps, rows.C_nb, rows.v_n, rows.lat_rad, rows.lon_rad,
                                    rows.h_m, None if cov is None else cov[:, :9, :9])
        for t, a, b in zip(stamps, odom, fix, strict=True):
            self.writer.write(ODOMETRY_TOPIC, t, a)
            self.writer.write(FIX_TOPIC, t, b)

    def close(self) -> Path:
        """Close the bag; return its directory."""
        self.writer.close()
        return self.writer.path
