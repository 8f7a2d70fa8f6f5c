"""``rins bag trajectory``: a recorded pose topic becomes a ``trajectory: file`` CSV.

A ship's true trajectory (sea-state roll, pitch, yaw and heave, a course change) is written
as the ``nav_msgs/Odometry`` rins publishes (local ENU at the start, body FLU) and as
``geometry_msgs/PoseStamped``, into real MCAP bags; the CSV read back equals the truth at the
stamps, and the trajectory simulated from it equals the original between the samples.
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import serialize_message

from rins_nav import cli
from rins_nav.bag.trajectory import bag_trajectory
from rins_nav.bag.writer import BagWriter
from rins_nav.nodes.std_outputs import StdMessages
from rins_sim.world import frames
from rins_sim.world.scenario import load_scenario, scenario_to_yaml
from rins_sim.world.simulate import World
from rins_sim.world.trajectory_file import read_trajectory_csv

RATE_HZ = 10.0
DURATION_S = 120.0


@pytest.fixture(scope="module")
def ship():
    sc = load_scenario("config/default.yaml", [
        "shared.trajectory=marine", f"shared.duration_s={DURATION_S}",
        "shared.straight_s=60.0", "shared.turn_deg=40.0"])
    world = World.from_scenario(sc)
    t = np.arange(int(DURATION_S * RATE_HZ) + 1) / RATE_HZ
    return sc, world, t, world.truth(t)


def _write(path, sc, t, tr, kind="odometry", stamps_ns=None, topic="/ship/odom"):
    std = StdMessages.from_scenario(sc)
    epoch_ns = int(round(sc.world.epoch_s * 1e9))
    stamps = stamps_ns if stamps_ns is not None else epoch_ns + np.rint(t * 1e9).astype(int)
    msgtype = "nav_msgs/msg/Odometry" if kind == "odometry" else "geometry_msgs/msg/PoseStamped"
    with BagWriter(path, scenario_yaml=scenario_to_yaml(sc, "test")) as w:
        w.add_topic(topic, msgtype)
        for i in range(t.shape[0]):
            odom, _ = std.messages(int(stamps[i]), tr.C_nb[i], tr.v_n[i], tr.lat_rad[i],
                                   tr.lon_rad[i], tr.h_m[i])
            if kind == "odometry":
                msg = odom
            else:
                msg = PoseStamped()
                msg.header = odom.header
                msg.pose = odom.pose.pose
            w.write(topic, int(stamps[i]), serialize_message(msg))
    return path


@pytest.mark.parametrize("kind", ["odometry", "pose"])
def test_poses_read_back_as_the_true_trajectory(ship, tmp_path, kind):
    sc, world, t, tr = ship
    bag = _write(tmp_path / "bag", sc, t, tr, kind)
    path, n = bag_trajectory(bag, "/ship/odom", tmp_path / "ship.csv")  # origin: the scenario
    assert n == t.shape[0]
    got = read_trajectory_csv(path)
    assert np.max(np.abs(got.t_s - t)) < 1e-12
    r = 6.4e6  # m per rad, about
    assert np.max(np.abs(got.lat_rad - tr.lat_rad)) * r < 1e-6
    assert np.max(np.abs(got.lon_rad - tr.lon_rad)) * r < 1e-6
    assert np.max(np.abs(got.h_m - tr.h_m)) < 1e-6
    rpy = frames.dcm_to_euler(tr.C_nb)
    rpy[:, 2] = np.unwrap(rpy[:, 2])
    got_rpy = np.stack([got.roll_rad, got.pitch_rad, got.yaw_rad], axis=1)
    assert np.max(np.abs(got_rpy - rpy)) < 1e-9


def test_the_trajectory_simulated_from_the_bag_equals_the_original(ship, tmp_path):
    """Between the 10 Hz samples the spline follows the ship: attitude within 1 urad,
    position within 1 mm, velocity within 1 mm/s over two minutes of sea-state motion, except
    within half a second (five samples) of the course change's start and end, where the true
    yaw rate steps by 3 deg/s and the smooth spline cannot (there within 0.2 mrad, 1 cm and
    1 cm/s)."""
    sc, world, t, tr = ship
    bag = _write(tmp_path / "bag", sc, t, tr)
    path, _ = bag_trajectory(bag, "/ship/odom", tmp_path / "ship.csv")
    sc2 = load_scenario("config/default.yaml", [
        "shared.trajectory=file", f"shared.trajectory_file={path}",
        f"shared.duration_s={DURATION_S - 1.0}"])
    t_mid = np.arange(5.0, DURATION_S - 5.0, 0.37)
    a, b = World.from_scenario(sc2).truth(t_mid), world.truth(t_mid)
    steps = world.body.breakpoints(0.0, DURATION_S)
    assert steps.shape == (2,)  # the turn's start and end
    near = np.min(np.abs(t_mid[:, None] - steps[None, :]), axis=1) < 0.5
    err = np.max(np.abs(np.array([frames.small_angle_error(x, y)
                                  for x, y in zip(b.C_nb, a.C_nb, strict=True)])), axis=1)
    pos = np.max(np.abs(np.stack([(a.lat_rad - b.lat_rad) * 6.4e6,
                                  (a.lon_rad - b.lon_rad) * 6.4e6 * np.cos(b.lat_rad),
                                  a.h_m - b.h_m], axis=1)), axis=1)
    vel = np.max(np.abs(a.v_n - b.v_n), axis=1)
    assert np.max(err[~near]) < 1e-6 and np.max(pos[~near]) < 1e-3, (err[~near].max(),
                                                                     pos[~near].max())
    assert np.max(vel[~near]) < 1e-3, vel[~near].max()
    assert np.max(err) < 2e-4 and np.max(vel) < 0.01 and np.max(pos) < 0.01


def test_bad_topics_are_refused_naming_the_message(ship, tmp_path, capsys):
    sc, world, t, tr = ship
    n = 40
    epoch_ns = int(round(sc.world.epoch_s * 1e9))
    stamps = epoch_ns + np.rint(t[:n] * 1e9).astype(int)
    stamps[17] = stamps[16]  # a repeated stamp
    bag = _write(tmp_path / "dup", sc, t[:n], tr, stamps_ns=stamps)
    out = tmp_path / "x.csv"
    assert cli.main(["bag", "trajectory", str(bag), "--topic", "/ship/odom", "--out",
                     str(out)]) == 2
    err = capsys.readouterr().err
    assert "/ship/odom message:18: time" in err and "does not increase" in err, err
    assert "Traceback" not in err and not out.exists()

    assert cli.main(["bag", "trajectory", str(bag), "--topic", "/nope", "--out",
                     str(out)]) == 2
    assert "/nope" in capsys.readouterr().err

    assert cli.main(["bag", "trajectory", "bags/default", "--topic", "/rins/imu/data",
                     "--out", str(out)]) == 2
    assert "sensor_msgs/msg/Imu; poses are read from nav_msgs/msg/Odometry" in \
        capsys.readouterr().err

    assert cli.main(["bag", "trajectory", str(bag), "--topic", "/ship/odom", "--out", str(out),
                     "--origin", "95.0,0.0,0.0"]) == 2
    assert "latitude within +-89.9 deg" in capsys.readouterr().err

    good = _write(tmp_path / "good", sc, t[:n], tr)
    assert cli.main(["bag", "trajectory", str(good), "--topic", "/ship/odom", "--out",
                     str(out), "--origin", "35.7,51.4,1200.0"]) == 0
    assert f"{n} samples of /ship/odom" in capsys.readouterr().err
    assert read_trajectory_csv(out).t_s.shape == (n,)
