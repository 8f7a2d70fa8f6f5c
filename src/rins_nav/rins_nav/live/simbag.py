"""A bag straight from :func:`rins_sim.world.simulate.simulate`: what the live nodes publish.

For benchmarks, fixtures and sample data it is much faster to write the world's streams
directly than to run the nodes: :func:`write_stack` serializes the IMU samples, encoder
readings and truth of a scenario into a bag exactly as the ``imu`` and ``turntable`` nodes
publish them (same stamps from :class:`rins_sim.world.grid.SampleGrid`, same constant fields
from :mod:`rins_sim.ros.convert`, same float64 values), with columnar CDR encoding
(:mod:`rins_sim.wire.cdr`, about a microsecond per message).

Streams (topic names relative to the stack's namespace):

* ``imu/data``: sample ``k = 1 .. n`` stamped ``epoch_s + k / imu.rate_hz``;
* ``encoder``: reading ``j = 0 .. floor(duration_s * encoder_rate_hz)`` stamped
  ``epoch_s + j / encoder_rate_hz``;
* ``truth``: the true body state (``NavState``, mode TRUTH) at every IMU stamp ``k = 0 .. n``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message

from rins_nav.bag import typestore as types
from rins_nav.bag.reader import ENCODER_TOPIC, IMU_TOPIC, STREAM_TYPES, TRUTH_TOPIC, topic_in
from rins_nav.bag.writer import CHUNK_SIZE, BagWriter
from rins_sim.ros import convert as rc
from rins_sim.wire import cdr
from rins_sim.world import frames
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import Scenario, scenario_to_yaml
from rins_sim.world.simulate import SimulationResult, World, simulate

NS_PER_S = 1_000_000_000


def _stamps(grid: SampleGrid, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact stamps [ns] of sample indices, and their sec / nanosec fields."""
    ns = np.fromiter((grid.stamp_ns(int(i)) for i in k), dtype=np.int64, count=k.shape[0])
    return ns, ns // NS_PER_S, ns % NS_PER_S


def _encode(msgtype: str, template_msg: object, columns: dict[str, np.ndarray]) -> np.ndarray:
    template = serialize_message(template_msg)
    layout = cdr.layout_of(types.typestore(), msgtype, template)
    return cdr.encode(layout, template, columns)


def _write(writer: BagWriter, topic: str, msgtype: str, t_ns: np.ndarray,
           rows: np.ndarray) -> None:
    writer.add_topic(topic, msgtype)
    writer.write_many(topic, t_ns.tolist(), (r.tobytes() for r in rows))


def imu_rows(scenario: Scenario, result: SimulationResult
             ) -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] and serialized ``Imu`` messages of the IMU samples."""
    sc = scenario
    world = World.from_scenario(sc)
    grid = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
    gyro_cov, accel_cov = rc.imu_covariances(world.noise, grid.dt_s)
    msg = rc.new_imu_msg(sc.world.sensor_frame_id, gyro_cov, accel_cov)
    t_ns, sec, nsec = _stamps(grid, result.k)
    w, f = result.omega_is_s, result.f_s
    cols = {"header.stamp.sec": sec, "header.stamp.nanosec": nsec,
            "angular_velocity.x": w[:, 0], "angular_velocity.y": w[:, 1],
            "angular_velocity.z": w[:, 2], "linear_acceleration.x": f[:, 0],
            "linear_acceleration.y": f[:, 1], "linear_acceleration.z": f[:, 2]}
    return t_ns, _encode(STREAM_TYPES[IMU_TOPIC], msg, cols)


def encoder_rows(scenario: Scenario, result: SimulationResult
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] and serialized ``EncoderReading`` messages at the encoder rate."""
    sc = scenario
    enc = result.encoder
    grid = SampleGrid(sc.world.epoch_s, sc.turntable.encoder_rate_hz)
    msg = rc.new_encoder_msg(sc.world.body_frame_id, sc.world.sensor_frame_id,
                             enc.axis_units, enc.resolution_rad)
    t_ns, sec, nsec = _stamps(grid, np.arange(enc.t_s.shape[0], dtype=np.int64))
    cols: dict[str, np.ndarray] = {"header.stamp.sec": sec, "header.stamp.nanosec": nsec}
    for i in range(enc.angles_rad.shape[1]):
        cols[f"axes[{i}].angle"] = enc.angles_rad[:, i]
        cols[f"axes[{i}].rate"] = enc.rates_rps[:, i]
    return t_ns, _encode(STREAM_TYPES[ENCODER_TOPIC], msg, cols)


def truth_rows(scenario: Scenario, result: SimulationResult
               ) -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] and serialized truth ``NavState`` messages at ``k = 0 .. n``."""
    sc = scenario
    tr = result.truth
    n1 = tr.C_nb.shape[0]
    grid = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
    t_ns, sec, nsec = _stamps(grid, np.arange(n1, dtype=np.int64))
    # As ros_convert.nav_state_msgs computes them, vectorized.
    q = frames.dcm_to_quat(tr.C_nb)
    rpy = frames.dcm_to_euler(tr.C_nb)
    template = rc.nav_state_msgs([0], rc.MODES["truth"], np.eye(3)[None], np.zeros((1, 3)),
                                 [0.0], [0.0], [0.0], [0])[0]
    cols = {"header.stamp.sec": sec, "header.stamp.nanosec": nsec,
            "orientation.w": q[:, 0], "orientation.x": q[:, 1], "orientation.y": q[:, 2],
            "orientation.z": q[:, 3], "rpy.x": rpy[:, 0], "rpy.y": rpy[:, 1],
            "rpy.z": rpy[:, 2], "velocity_ned.x": tr.v_n[:, 0], "velocity_ned.y": tr.v_n[:, 1],
            "velocity_ned.z": tr.v_n[:, 2], "latitude": tr.lat_rad, "longitude": tr.lon_rad,
            "height": tr.h_m, "imu_samples": np.arange(n1, dtype=np.uint64)}
    return t_ns, _encode(STREAM_TYPES[TRUTH_TOPIC], template, cols)


def write_stack(writer: BagWriter, scenario: Scenario, namespace: str = "",
                result: SimulationResult | None = None) -> dict[str, int]:
    """Write the world's streams of one stack (module docstring) into an open bag.

    Parameters
    ----------
    writer : BagWriter
    scenario : Scenario
    namespace : str
        The stack's namespace (``""`` for ``/imu/data`` etc.).
    result : SimulationResult, optional
        :func:`simulate` of the scenario, when already computed.

    Returns
    -------
    dict of str to int
        Messages written per topic.
    """
    res = simulate(scenario) if result is None else result
    counts = {}
    for name, rows in ((IMU_TOPIC, imu_rows), (ENCODER_TOPIC, encoder_rows),
                       (TRUTH_TOPIC, truth_rows)):
        t_ns, blob = rows(scenario, res)
        topic = topic_in(namespace, name)
        _write(writer, topic, STREAM_TYPES[name], t_ns, blob)
        counts[topic] = int(blob.shape[0])
    return counts


def write_scenario_bag(path: str | Path, scenario: Scenario, namespace: str = "",
                       compress: bool = False, header: str = "",
                       chunk_size: int = CHUNK_SIZE) -> dict[str, int]:
    """A new bag holding one stack of a scenario, with the scenario stored.

    ``chunk_size``: uncompressed size at which MCAP chunks close [bytes].

    Returns
    -------
    dict of str to int
        Messages written per topic.
    """
    text = scenario_to_yaml(scenario, header or "Scenario of a bag written from simulate()")
    with BagWriter(path, scenario_yaml=text, compress=compress,
                   chunk_size=chunk_size) as writer:
        return write_stack(writer, scenario, namespace)
