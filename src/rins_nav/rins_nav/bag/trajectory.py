"""``rins bag trajectory BAG --topic TOPIC --out FILE``: a pose topic as a trajectory file.

Turns the poses a vehicle recorded (``nav_msgs/Odometry`` or ``geometry_msgs/PoseStamped``)
into the CSV of ``shared.trajectory: file`` (:mod:`rins_sim.world.trajectory_file`), so that a
recorded drive, voyage or flight can be replayed through any IMU and rotation scheme.

Frames (REP 103 and 105): the pose is that of the body (x forward, y left, z up) in a fixed
local East-North-Up frame whose origin is ``--origin LAT_DEG,LON_DEG,H_M`` (WGS-84). That is
the frame of rins's own ``nav/odometry`` (origin at the run's start position), so for a bag
that holds a rins scenario the origin defaults to the scenario's start position. Times are
the messages' ``header.stamp`` (the trajectory starts at the first). Each pose is turned into
latitude, longitude, height and the ZYX Euler angles of the body (FRD) relative to NED
(:meth:`rins_sim.world.enu.LocalEnu.ned_from_odometry_pose`).

The samples are checked with the trajectory file's own rules before anything is written
(time increasing, 1 Hz or faster, no NaN, no impossible acceleration or rate, latitude and
pitch limits); an error names the bag, the topic and the message number (1-based).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rins_sim.errors import BagError, ConfigError


def bag_trajectory(bag_path: str | Path, topic: str, out: str | Path,
                   origin: tuple[float, float, float] | None = None) -> tuple[Path, int]:
    """Write the trajectory CSV of a pose topic; return ``(file, samples)``.

    Parameters
    ----------
    bag_path : str or Path
        Bag directory.
    topic : str
        A topic of one of :data:`rins_nav.bag.reader.POSE_TYPES`.
    out : str or Path
        The CSV to write.
    origin : (lat_deg, lon_deg, h_m), optional
        Origin of the local ENU frame of the poses; default: the start position of the
        scenario stored in the bag.

    Raises
    ------
    BagError
        For a bad bag, an unknown topic or one of another type, no origin, or samples the
        trajectory rules refuse (naming the message).
    """
    from rins_nav.bag.reader import open_bag, read_poses
    from rins_sim.world import frames
    from rins_sim.world.body_motion import BodyState
    from rins_sim.world.enu import LocalEnu
    from rins_sim.world.scenario import scenario_from_text
    from rins_sim.world.trajectory_file import (
        MIN_SAMPLES,
        check_trajectory,
        write_trajectory_csv,
    )

    with open_bag(bag_path) as bag:
        poses = read_poses(bag, topic)
        if origin is None:
            if bag.scenario_yaml is None:
                raise BagError(f"{bag_path}: no scenario stored in the bag, so no origin for "
                               "the poses' local ENU frame: give --origin LAT_DEG,LON_DEG,H_M")
            w = scenario_from_text(bag.scenario_yaml, f"{bag_path} (stored scenario)").world
            origin = (w.latitude_deg, w.longitude_deg, w.height_m)
    n = poses.t_ns.shape[0]
    source = f"{bag_path} {topic} message"
    if n < MIN_SAMPLES:
        raise BagError(f"{bag_path}: {topic} has {n} messages; a trajectory needs at "
                       f"least {MIN_SAMPLES}")
    p_l = poses.p
    q_wxyz = poses.q_xyzw[:, [3, 0, 1, 2]]
    bad = np.flatnonzero(~np.all(np.isfinite(np.hstack([p_l, q_wxyz])), axis=1))
    if bad.size:
        raise BagError(f"{source}:{bad[0] + 1}: NaN or infinite pose")
    norm = np.linalg.norm(q_wxyz, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > 1e-3)
    if bad.size:
        raise BagError(f"{source}:{bad[0] + 1}: orientation is not a unit quaternion "
                       f"(norm {norm[bad[0]]:.6g})")
    C_lf = frames.quat_to_dcm(q_wxyz / norm[:, None])
    local = LocalEnu(math.radians(origin[0]), math.radians(origin[1]), float(origin[2]))
    C_nb, lat, lon, h = local.ned_from_odometry_pose(p_l, C_lf)
    rpy = np.rad2deg(frames.dcm_to_euler(C_nb))
    t_s = (poses.t_ns - poses.t_ns[0]) * 1e-9
    a = np.column_stack([t_s, np.rad2deg(lat), np.rad2deg(lon), h, rpy])
    try:
        check_trajectory(source, a, np.arange(1, n + 1, dtype=np.int64))
    except ConfigError as exc:
        raise BagError(str(exc)) from None
    path = write_trajectory_csv(out, t_s, BodyState(C_nb, np.zeros((n, 3)), lat, lon, h))
    return path, n


