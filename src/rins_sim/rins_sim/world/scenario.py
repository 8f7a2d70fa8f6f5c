"""Scenarios: the one parameter table, YAML loading and validation, config dataclasses.

Every parameter of every node is declared once, in :data:`PARAMS`, as a :class:`ParamSpec`
(section, name, type, default, description, unit, range, choices, array length, read-only).
The table is the single source for validation here, for the frozen config dataclasses
(:class:`WorldConfig`, :class:`TurntableConfig`, :class:`ImuConfig`, :class:`NavConfig`,
grouped in :class:`Scenario`) and for the ROS parameter descriptors of the nodes.

Files use the ROS 2 parameter-file format, so a node started with ``--params-file`` gets
the same values::

    /**:                      # "shared": every node (world: duration, Earth, trajectory)
      ros__parameters:
        duration_s: 600.0
    /**/turntable:            # node "turntable" in any namespace
      ros__parameters:
        scheme: continuous
    /**/imu:
      ros__parameters: {...}
    /**/nav:
      ros__parameters: {...}

Node keys may also be written ``turntable``, ``/turntable`` or ``/<namespace>/turntable``
(rcl matches those against the node's full name); :func:`load_scenario` merges all of them
in file order, later values winning, as rcl does. Values are typed the way rcl types them
(an integer literal is an integer, ``1e-3`` and ``1.0`` are doubles) and checked the way
rclpy checks them: an integer where a double is declared is refused (write ``1.0``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import reprlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from rins_sim.errors import ConfigError

SECTIONS: tuple[str, ...] = ("shared", "turntable", "imu", "nav")
"""Parameter sections; ``shared`` is the ``/**`` key of a parameter file."""

NODE_SECTIONS: tuple[str, ...] = ("turntable", "imu", "nav")
"""Sections that are node names."""

TYPES: tuple[str, ...] = ("double", "integer", "bool", "string", "double_array")
"""Parameter types (ROS 2 parameter types PARAMETER_DOUBLE, _INTEGER, _BOOL, _STRING,
_DOUBLE_ARRAY)."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter.

    Attributes
    ----------
    section : str
        One of :data:`SECTIONS`.
    name : str
        Parameter name (unit suffix included: ``_deg``, ``_dps``, ``_s`` ...).
    type : str
        One of :data:`TYPES`.
    default : float, int, bool, str or tuple of float
        Default value (arrays as tuples).
    description : str
        One-line description (becomes the ROS ParameterDescriptor description).
    unit : str
        Unit, ``""`` for dimensionless or none.
    min, max : float or int, optional
        Inclusive range of the value (of each element for arrays); ROS
        ``floating_point_range`` / ``integer_range``.
    choices : tuple, optional
        Allowed values (strings or integers).
    length : int, optional
        Required length of an array.
    read_only : bool
        The node does not accept changes after start-up (ROS ``read_only``).
    """

    section: str
    name: str
    type: str
    default: Any
    description: str
    unit: str = ""
    min: float | int | None = None
    max: float | int | None = None
    choices: tuple[Any, ...] | None = None
    length: int | None = None
    read_only: bool = True

    @property
    def key(self) -> str:
        """``section.name``."""
        return f"{self.section}.{self.name}"


def _d(section: str, name: str, default: float, desc: str, unit: str = "",
       lo: float | None = None, hi: float | None = None) -> ParamSpec:
    return ParamSpec(section, name, "double", float(default), desc, unit, lo, hi)


def _s(section: str, name: str, default: str, desc: str, choices: tuple[str, ...]
       ) -> ParamSpec:
    return ParamSpec(section, name, "string", default, desc, choices=choices)


def _a(section: str, name: str, n: int, desc: str, unit: str, lim: float) -> ParamSpec:
    return ParamSpec(section, name, "double_array", (0.0,) * n, desc, unit, -lim, lim,
                     length=n)


def _sigma(section: str, name: str, n: int, desc: str, unit: str, lim: float) -> ParamSpec:
    """A per-axis 1-sigma array: non-negative, zeros by default."""
    return ParamSpec(section, name, "double_array", (0.0,) * n, desc, unit, 0.0, lim,
                     length=n)


_MIS = "order xy, xz, yx, yz, zx, zy; k_ij couples true input along j into output i"

PARAMS: tuple[ParamSpec, ...] = (
    # --- shared (world) ------------------------------------------------------------------
    _d("shared", "duration_s", 600.0, "Simulated duration after the start", "s", 0.001, 1e7),
    _d("shared", "epoch_s", 0.0, "Stamp of the scenario start (initial state, first "
       "encoder reading); IMU sample k is stamped epoch_s + k/rate_hz", "s", 0.0, 4.0e9),
    ParamSpec("shared", "earth_rotation", "bool", True,
              "Earth rotates (WGS-84 rate); false removes Earth rate from the whole world"),
    _d("shared", "latitude_deg", 35.7, "Geodetic latitude of the start (WGS-84)", "deg",
       -89.9, 89.9),
    _d("shared", "longitude_deg", 51.4, "Longitude of the start", "deg", -180.0, 360.0),
    _d("shared", "height_m", 0.0, "Ellipsoidal height (constant)", "m", -1000.0, 50000.0),
    _d("shared", "heading_deg", 0.0, "Initial heading of body x, from north towards east",
       "deg", -360.0, 360.0),
    _s("shared", "trajectory", "stationary", "Body motion: stationary and level; level "
       "straight legs joined by constant-rate turns at constant speed; marine (that "
       "track with sea-state roll, pitch, yaw and heave); or file (trajectory_file)",
       ("stationary", "straight_and_turn", "marine", "file")),
    _d("shared", "speed_mps", 10.0, "Ground speed (straight_and_turn)", "m/s", 0.0, 500.0),
    _d("shared", "straight_s", 60.0, "Duration of each straight leg (straight_and_turn)",
       "s", 0.0, 1e6),
    _d("shared", "turn_rate_dps", 3.0, "Yaw-rate magnitude in a turn (straight_and_turn)",
       "deg/s", 0.0, 90.0),
    _d("shared", "turn_deg", 90.0, "Heading change of each turn, positive to the right "
       "(straight_and_turn)", "deg", -360.0, 360.0),
    ParamSpec("shared", "body_frame_id", "string", "base_link",
              "Frame id of the body frame B (encoder header.frame_id; live nodes)"),
    ParamSpec("shared", "sensor_frame_id", "string", "imu_link",
              "Frame id of the IMU sensor frame S (Imu header.frame_id, encoder "
              "child_frame_id; live nodes)"),
    # shared: marine trajectory (sea state; defaults of a moderate sea, config/marine.yaml) --
    _d("shared", "roll_amplitude_deg", 5.0, "Roll oscillation amplitude (marine)", "deg",
       0.0, 45.0),
    _d("shared", "roll_period_s", 10.0, "Roll period (marine)", "s", 0.5, 1000.0),
    _d("shared", "pitch_amplitude_deg", 2.0, "Pitch oscillation amplitude (marine)", "deg",
       0.0, 30.0),
    _d("shared", "pitch_period_s", 7.0, "Pitch period (marine)", "s", 0.5, 1000.0),
    _d("shared", "yaw_amplitude_deg", 1.5, "Yaw oscillation about the course (marine)", "deg",
       0.0, 30.0),
    _d("shared", "yaw_period_s", 12.0, "Yaw period (marine)", "s", 0.5, 1000.0),
    _d("shared", "heave_amplitude_m", 1.0, "Heave amplitude (marine)", "m", 0.0, 30.0),
    _d("shared", "heave_period_s", 8.0, "Heave period (marine)", "s", 0.5, 1000.0),
    ParamSpec("shared", "trajectory_file", "string", "", "CSV of the body trajectory "
              "(trajectory file): t_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg at 1 Hz "
              "or faster; it replaces the start position and heading"),
    # --- turntable -----------------------------------------------------------------------
    _s("turntable", "scheme", "continuous", "Rotation scheme (none = IMU fixed to the body)",
       ("none", "continuous", "reversing", "indexing", "two_axis")),
    _s("turntable", "axis", "x", "Outer (or only) table axis, a sensor axis", ("x", "y", "z")),
    _d("turntable", "rate_dps", 36.0, "Rotation rate of the outer axis (also the move rate "
       "of indexing)", "deg/s", 0.0, 3600.0),
    _d("turntable", "start_angle_deg", 0.0, "Outer angle at the start", "deg",
       -360.0, 360.0),
    _d("turntable", "reverse_every_revs", 1.0, "Revolutions between reversals (reversing)",
       "rev", 0.001, 1000.0),
    ParamSpec("turntable", "positions", "integer", 4, "Indexing sequence: 2 (0/180), 4 "
              "(0/180/270/90 with reversal), 8 (two-axis, outer axis and inner_axis; "
              "single-axis with reversal when index_axes is 1) or 16 (dual-axis "
              "16-position reference sequence)", choices=(2, 4, 8, 16)),
    _d("turntable", "dwell_s", 10.0, "Dwell at each indexing position", "s", 0.0, 1e6),
    _s("turntable", "inner_axis", "z", "Inner axis (two_axis, indexing with 8 positions); "
       "must differ from axis", ("x", "y", "z")),
    _d("turntable", "inner_rate_dps", 0.0, "Rotation rate of the inner axis (two_axis)",
       "deg/s", 0.0, 3600.0),
    _d("turntable", "inner_start_angle_deg", 0.0, "Inner angle at the start", "deg",
       -360.0, 360.0),
    _d("turntable", "encoder_resolution_deg", 0.0, "Encoder quantization step (0 = ideal)",
       "deg", 0.0, 10.0),
    _d("turntable", "encoder_latency_s", 0.0, "Encoder latency: a reading stamped t reports "
       "the angle at t - latency", "s", 0.0, 1.0),
    _d("turntable", "encoder_rate_hz", 100.0, "Encoder publish rate", "Hz", 0.1, 10000.0),
    ParamSpec("turntable", "wait_for_subscribers", "integer", 1, "Live node: matched "
              "subscriptions the encoder topic needs before the first reading (0 = none)",
              "", 0, 64),
    _d("turntable", "wait_timeout_s", 60.0, "Live node: longest wait for those "
       "subscriptions, then publishing starts anyway", "s", 0.0, 3600.0),
    # turntable: long-endurance schemes and dynamics ---------------------------------------
    ParamSpec("turntable", "index_axes", "integer", 0, "Axes of the indexing sequence: 0 = "
              "the sequence's own (1 for 2 and 4 positions, 2 for 8 and 16); 1 with 8 "
              "positions = the single-axis eight-position sequence with reversal",
              choices=(0, 1, 2)),
    _d("turntable", "max_accel_dps2", 0.0, "Largest table acceleration of an indexing move: "
       "0 = instantaneous rate steps; > 0 = trapezoidal moves at up to rate_dps",
       "deg/s^2", 0.0, 1e5),
    # --- imu ----------------------------------------------------------------------------------
    _d("imu", "rate_hz", 200.0, "IMU output rate", "Hz", 1.0, 10000.0),
    _s("imu", "output", "increment", "Output kind: increment = each sample is the mean rate / "
       "specific force over the last interval; rate = instantaneous sample",
       ("increment", "rate")),
    _a("imu", "gyro_bias_dph", 3, "Gyro bias d_g, sensor x, y, z (eq. 8)", "deg/h", 1e5),
    _a("imu", "accel_bias_mps2", 3, "Accelerometer bias b_a, sensor x, y, z (eq. 7)",
       "m/s^2", 100.0),
    _a("imu", "gyro_scale_factor_ppm", 3, "Gyro scale-factor errors k_gx, k_gy, k_gz",
       "ppm", 1e6),
    _a("imu", "accel_scale_factor_ppm", 3, "Accelerometer scale-factor errors k_ax, k_ay, "
       "k_az", "ppm", 1e6),
    _a("imu", "gyro_misalignment_ppm", 6, f"Gyro misalignment k_g, {_MIS}", "ppm", 1e6),
    _a("imu", "accel_misalignment_ppm", 6, f"Accelerometer misalignment k_a, {_MIS}", "ppm",
       1e6),
    _d("imu", "gyro_arw_dpsh", 0.0, "Gyro white noise (angle random walk), each axis",
       "deg/sqrt(h)", 0.0, 1000.0),
    _d("imu", "accel_vrw_mpsph", 0.0, "Accelerometer white noise (velocity random walk), "
       "each axis", "m/s/sqrt(h)", 0.0, 1000.0),
    _d("imu", "gyro_bias_instability_dph", 0.0, "Std of the Gauss-Markov gyro bias, each "
       "axis", "deg/h", 0.0, 1e5),
    _d("imu", "gyro_bias_corr_time_s", 100.0, "Correlation time of the Gauss-Markov gyro "
       "bias (0 = off)", "s", 0.0, 1e7),
    _d("imu", "accel_bias_instability_mps2", 0.0, "Std of the Gauss-Markov accelerometer "
       "bias, each axis", "m/s^2", 0.0, 10.0),
    _d("imu", "accel_bias_corr_time_s", 100.0, "Correlation time of the Gauss-Markov "
       "accelerometer bias (0 = off)", "s", 0.0, 1e7),
    ParamSpec("imu", "seed", "integer", 0, "Seed of the noise generator (runs repeat "
              "exactly)", "", 0, 2**31 - 1),
    ParamSpec("imu", "wait_for_subscribers", "integer", 1, "Live node: matched "
              "subscriptions the IMU and truth topics need before the first sample (0 = none)",
              "", 0, 64),
    _d("imu", "wait_timeout_s", 60.0, "Live node: longest wait for those subscriptions, "
       "then publishing starts anyway", "s", 0.0, 3600.0),
    _d("imu", "config_timeout_s", 30.0, "Live node: longest wait at start-up for the "
       "turntable node's parameters (the motion the IMU senses)", "s", 0.1, 3600.0),
    # population of units (campaigns) and rate random walk; all zero = one fixed unit
    _sigma("imu", "gyro_bias_sigma_dph", 3, "Spread (1-sigma) of the turn-on gyro bias "
           "drawn per run, added to gyro_bias_dph, sensor x, y, z", "deg/h", 1e5),
    _sigma("imu", "accel_bias_sigma_mps2", 3, "Spread (1-sigma) of the turn-on "
           "accelerometer bias drawn per run, added to accel_bias_mps2", "m/s^2", 100.0),
    _sigma("imu", "gyro_scale_factor_sigma_ppm", 3, "Spread (1-sigma) of the gyro "
           "scale-factor errors drawn per run, added to gyro_scale_factor_ppm", "ppm", 1e6),
    _sigma("imu", "accel_scale_factor_sigma_ppm", 3, "Spread (1-sigma) of the accelerometer "
           "scale-factor errors drawn per run, added to accel_scale_factor_ppm", "ppm", 1e6),
    _sigma("imu", "gyro_misalignment_sigma_ppm", 6, "Spread (1-sigma) of the gyro "
           f"misalignments drawn per run, added to gyro_misalignment_ppm, {_MIS}", "ppm",
           1e6),
    _sigma("imu", "accel_misalignment_sigma_ppm", 6, "Spread (1-sigma) of the accelerometer "
           f"misalignments drawn per run, added to accel_misalignment_ppm, {_MIS}", "ppm",
           1e6),
    _d("imu", "gyro_rrw_dphpsh", 0.0, "Gyro rate random walk (bias random walk from zero), "
       "each axis", "deg/h/sqrt(h)", 0.0, 1e5),
    _d("imu", "accel_rrw_mps2psh", 0.0, "Accelerometer rate random walk (bias random walk "
       "from zero), each axis", "m/s^2/sqrt(h)", 0.0, 100.0),
    ParamSpec("imu", "run", "integer", -1, "Run of a campaign: -1 = a single run (noise from "
              "seed alone); i >= 0 = run i of the campaign with this seed (unit and noise "
              "from SeedSequence(seed, spawn_key=(i, ...)))", "", -1, 2**31 - 1),
    ParamSpec("imu", "truth_every", "integer", 1, "Live node: the truth topic carries every "
              "N-th IMU stamp (k = 0, N, 2N, ... and the last); 1 = every stamp. A navigation "
              "node needs the truth at its output rows only, so N must divide imu.rate_hz / "
              "nav.output_rate_hz; rins run sets that step when it does not record", "", 1,
              1_000_000),
    # --- nav ----------------------------------------------------------------------------------
    _s("nav", "mode", "rins", "Navigation mode: cins = IMU fixed to the body (C_bs = I); "
       "rins = encoder angles transform the IMU data to the body", ("cins", "rins")),
    _d("nav", "output_rate_hz", 10.0, "Rate of the error rows / published errors", "Hz",
       0.01, 1000.0),
    ParamSpec("nav", "coning_correction", "bool", True,
              "Second-order coning correction of the attitude increments"),
    ParamSpec("nav", "sculling_correction", "bool", True,
              "Rotation and sculling corrections of the velocity increments"),
    _s("nav", "earth_model", "world", "Earth of the navigation: world = WGS-84 with the "
       "shared earth_rotation; wgs84 = rotating; wgs84_no_rotation",
       ("world", "wgs84", "wgs84_no_rotation")),
    ParamSpec("nav", "max_wait_s", "double", 1.0, "Live node: longest wall-clock wait for a "
              "missing message (a hole in a stream) before it is given up", "s", 0.0, 600.0,
              read_only=False),
    ParamSpec("nav", "max_encoder_gap_s", "double", 0.1, "Live node: largest step between "
              "accepted encoder readings; a reading further ahead is rejected", "s", 1e-6,
              100.0, read_only=False),
    _d("nav", "config_timeout_s", 30.0, "Live node: longest wait at start-up for the imu "
       "and turntable nodes' parameters", "s", 0.1, 3600.0),
    _s("nav", "time_base", "grid", "Time of the samples: grid = stamps on epoch_s + k/rate "
       "(simulation, bags of rins runs; off-grid stamps refused, holes waited for); stamps = "
       "the stamps as measured (hardware: jitter, drift and dropped samples integrated over "
       "the real intervals)", ("grid", "stamps")),
    _s("nav", "config_source", "peers", "Where the navigator takes the IMU rate and output "
       "kind and the table axes and encoder rate: peers = the imu and turntable sections "
       "(a live node asks those nodes); parameters = nav.imu_rate_hz, nav.imu_output, "
       "nav.table_axes, nav.encoder_rate_hz (a node on hardware topics)",
       ("peers", "parameters")),
    _d("nav", "imu_rate_hz", 200.0, "IMU sample rate (config_source parameters; nominal "
       "with time_base stamps)", "Hz", 1.0, 10000.0),
    _s("nav", "imu_output", "rate", "What an IMU sample is (config_source parameters): "
       "rate = instantaneous, as sensor_msgs/Imu drivers publish; increment = mean over the "
       "interval since the previous sample", ("increment", "rate")),
    _s("nav", "table_axes", "x", "Table axes, outer to inner, as sensor axes "
       "(config_source parameters; none for an IMU fixed to the body)",
       ("none", "x", "y", "z", "x,y", "x,z", "y,x", "y,z", "z,x", "z,y")),
    _d("nav", "encoder_rate_hz", 100.0, "Encoder reading rate (config_source parameters; "
       "nominal with time_base stamps)", "Hz", 0.1, 10000.0),
    _s("nav", "initial_state", "world", "Initial state of the navigation: world = the true "
       "state at the start of the shared section's trajectory (perfect alignment); "
       "parameters = nav.initial_*", ("world", "parameters")),
    _d("nav", "initial_latitude_deg", 0.0, "Initial geodetic latitude (initial_state "
       "parameters)", "deg", -89.9, 89.9),
    _d("nav", "initial_longitude_deg", 0.0, "Initial longitude (initial_state parameters)",
       "deg", -180.0, 360.0),
    _d("nav", "initial_height_m", 0.0, "Initial ellipsoidal height (initial_state "
       "parameters)", "m", -1000.0, 50000.0),
    _a("nav", "initial_rpy_deg", 3, "Initial body attitude: roll, pitch, yaw (ZYX Euler, "
       "body FRD to NED; initial_state parameters)", "deg", 360.0),
    _a("nav", "initial_velocity_ned_mps", 3, "Initial velocity, NED (initial_state "
       "parameters)", "m/s", 1000.0),
    _s("nav", "input_reliability", "reliable", "QoS reliability of the node's imu/data and "
       "encoder subscriptions: reliable (keep all; rins simulators, replay) or best_effort "
       "(drivers that publish with the sensor-data profile, which a reliable subscription "
       "does not match)", ("reliable", "best_effort")),
    # nav: the IMU's axes and mounting, the table's joints (real data: docs/hardware.md)
    ParamSpec("nav", "imu_axes", "string", "frd", "How the IMU message's x, y, z map onto "
              "the sensor frame S (forward, right, down at zero table angles): frd = S "
              "itself; flu = REP 103 forward, left, up (most ROS drivers); rfu = right, "
              "forward, up; or a signed permutation naming the message axis that is S's x, y "
              "and z, e.g. y,x,-z"),
    _a("nav", "imu_mounting_rpy_deg", 3, "Fixed rotation of the IMU (its axes after "
       "imu_axes) against the body, or against the table's zero for a RINS: roll, pitch, yaw "
       "(ZYX) of the IMU in the body frame", "deg", 360.0),
    _s("nav", "encoder_source", "reading", "Where a RINS takes the table angles: reading = "
       "rins_msgs/EncoderReading on encoder; joint_states = sensor_msgs/JointState on "
       "joint_states (ros2_control's joint_state_broadcaster, the rins turntable), joints "
       "named by table_joint_names", ("reading", "joint_states")),
    ParamSpec("nav", "table_joint_names", "string", "", "The table's joints in "
              "sensor_msgs/JointState, outer to inner, comma-separated (encoder_source "
              "joint_states; positions in rad about the table_axes, velocities in rad/s used "
              "when present); empty = the rins turntable's table_outer_joint, "
              "table_inner_joint"),
    # nav: vertical channel (long endurance) ----------------------------------------------
    _s("nav", "vertical_channel", "free", "Vertical channel: free = pure inertial (diverges, "
       "about 9.5 min time constant); fixed = height held at shared.height_m and down "
       "velocity at 0; aided = third-order loop damped by a noisy height source",
       ("free", "fixed", "aided")),
    _d("nav", "height_aiding_rate_hz", 10.0, "Height source (barometer, depth gauge) rate "
       "(vertical_channel aided)", "Hz", 0.01, 1000.0),
    _d("nav", "height_aiding_noise_m", 1.0, "Height source white noise, standard deviation "
       "(vertical_channel aided)", "m", 0.0, 1000.0),
    _d("nav", "height_aiding_bias_m", 0.0, "Height source constant offset (vertical_channel "
       "aided)", "m", -1000.0, 1000.0),
    _d("nav", "height_aiding_time_constant_s", 100.0, "Time constant of the aided loop: "
       "its three poles at -1/tau (vertical_channel aided)", "s", 1.0, 1e5),
    # nav: alignment and the error-state Kalman filter (docs/filter.md) ---------------------
    _s("nav", "filter", "none", "Navigation filter: none = free inertial from the initial "
       "state; ekf = error-state Kalman filter with closed-loop feedback (alignment, "
       "zero-velocity updates, position fixes, body velocity)", ("none", "ekf")),
    ParamSpec("nav", "filter_states", "integer", 15, "Error states of the filter: 15 = "
              "attitude, velocity, position, gyro and accelerometer biases; 21 = also the "
              "gyro and accelerometer scale factors", choices=(15, 21)),
    _d("nav", "filter_rate_hz", 1.0, "Measurement-update rate of the filter (zero-velocity "
       "updates come at this rate)", "Hz", 0.01, 100.0),
    _d("nav", "filter_propagation_hz", 10.0, "Covariance propagation rate; an integer "
       "multiple of filter_rate_hz", "Hz", 0.01, 1000.0),
    _s("nav", "filter_noise", "imu", "Sensor model of the filter: imu = the imu section "
       "(biases and spreads as initial uncertainty, noise terms as process noise); "
       "parameters = nav.filter_* (hardware: from the datasheet)", ("imu", "parameters")),
    _d("nav", "filter_gyro_bias_sigma_dph", 1.0, "Initial gyro bias uncertainty "
       "(filter_noise parameters)", "deg/h", 0.0, 1e5),
    _d("nav", "filter_accel_bias_sigma_mps2", 1e-3, "Initial accelerometer bias uncertainty "
       "(filter_noise parameters)", "m/s^2", 0.0, 100.0),
    _d("nav", "filter_gyro_scale_factor_sigma_ppm", 100.0, "Initial gyro scale-factor "
       "uncertainty (filter_noise parameters; 21 states)", "ppm", 0.0, 1e6),
    _d("nav", "filter_accel_scale_factor_sigma_ppm", 100.0, "Initial accelerometer "
       "scale-factor uncertainty (filter_noise parameters; 21 states)", "ppm", 0.0, 1e6),
    _d("nav", "filter_gyro_arw_dpsh", 0.01, "Gyro angle random walk (filter_noise "
       "parameters)", "deg/sqrt(h)", 0.0, 1000.0),
    _d("nav", "filter_accel_vrw_mpsph", 0.01, "Accelerometer velocity random walk "
       "(filter_noise parameters)", "m/s/sqrt(h)", 0.0, 1000.0),
    _d("nav", "filter_gyro_rrw_dphpsh", 0.0, "Gyro rate random walk (filter_noise "
       "parameters)", "deg/h/sqrt(h)", 0.0, 1e5),
    _d("nav", "filter_accel_rrw_mps2psh", 0.0, "Accelerometer rate random walk "
       "(filter_noise parameters)", "m/s^2/sqrt(h)", 0.0, 100.0),
    ParamSpec("nav", "filter_attitude_sigma_deg", "double_array", (0.1, 0.1, 0.5),
              "Initial attitude uncertainty roll, pitch, yaw without alignment (align_s 0)",
              "deg", 0.0, 180.0, length=3),
    _d("nav", "filter_velocity_sigma_mps", 0.1, "Initial velocity uncertainty", "m/s",
       0.0, 1000.0),
    _d("nav", "filter_position_sigma_m", 1.0, "Initial position uncertainty", "m",
       0.0, 1e6),
    _d("nav", "align_s", 0.0, "Coarse alignment time at the start (0 = start from the "
       "initial state): levelling and gyrocompassing on a stationary body, the table "
       "turning", "s", 0.0, 86400.0),
    _s("nav", "align_method", "inertial", "Coarse alignment (align_s): inertial = the "
       "apparent gravity traced in the inertial frame over the window (holds on a swaying "
       "base: a ship at the pier, an engine running); analytic = TRIAD of the mean specific "
       "force and mean angular rate (a base at rest)", ("inertial", "analytic")),
    _d("nav", "fine_align_s", 300.0, "Zero-velocity updates after the coarse alignment "
       "(zupt align)", "s", 0.0, 86400.0),
    _s("nav", "zupt", "none", "Zero-velocity updates: none; align = during align_s + "
       "fine_align_s; always = the whole run (a stationary base)",
       ("none", "align", "always")),
    _d("nav", "zupt_sigma_mps", 0.01, "Zero-velocity measurement noise", "m/s", 1e-6, 10.0),
    _d("nav", "fix_rate_hz", 0.0, "Position fixes (GNSS-like): rate, 0 = none; "
       "filter_rate_hz must be an integer multiple", "Hz", 0.0, 100.0),
    _d("nav", "fix_sigma_m", 2.0, "Position fix noise, north, east and down each", "m",
       1e-3, 1e5),
    _s("nav", "fix_source", "sim", "Where the fixes come from: sim = the simulated world "
       "(truth + fix_sigma_m noise, seeded from imu.seed); topic = sensor_msgs/NavSatFix on "
       "gnss/fix (live node on hardware)", ("sim", "topic")),
    ParamSpec("nav", "fix_outage_s", "double_array", (0.0, 0.0), "An outage of the fixes: "
              "start, end, time since the start (0, 0 = none)", "s", 0.0, 1e7, length=2),
    _d("nav", "velocity_aiding_rate_hz", 0.0, "Body-frame velocity (DVL, odometer; "
       "simulated): rate, 0 = none", "Hz", 0.0, 100.0),
    _d("nav", "velocity_aiding_sigma_mps", 0.05, "Body-frame velocity noise, each axis",
       "m/s", 1e-4, 100.0),
    # standard outputs (nav/odometry, nav/fix) and the health of /diagnostics
    ParamSpec("nav", "odom_frame_id", "string", "odom", "Live node: frame id of the local "
              "ENU frame fixed at the start position (nav/odometry header.frame_id, REP 105; "
              "child_frame_id is shared.body_frame_id, the body in FLU)"),
    ParamSpec("nav", "fix_frame_id", "string", "", "Live node: header.frame_id of nav/fix "
              "(sensor_msgs/NavSatFix); empty = shared.body_frame_id"),
    _d("nav", "health_window_s", 2.0, "Live node: window of the input-rate and rejection "
       "checks of the /diagnostics level (wall clock)", "s", 0.1, 3600.0),
    _d("nav", "health_min_rate_fraction", 0.9, "Live node: /diagnostics WARN when an input's "
       "rate (messages per second of ROS time over the window) is below this fraction of "
       "its expected rate", "", 0.0, 1.0),
    _d("nav", "health_stale_s", 3.0, "Live node: /diagnostics ERROR when an input that has "
       "started and not finished had no message for this long (wall clock)", "s", 0.1,
       3600.0),
    ParamSpec("nav", "output_history", "integer", 2_000, "Live node: rows each navigation "
              "output topic keeps for late and slow subscribers (reliable, transient local, "
              "keep last); the node's memory grows by about 2.6 kB per row until they are "
              "all kept", "", 1, 1_000_000),
)
"""The parameter table."""


def params_of(section: str) -> tuple[ParamSpec, ...]:
    """The parameters of one section, in table order."""
    return tuple(p for p in PARAMS if p.section == section)


def param(section: str, name: str) -> ParamSpec:
    """Look up one parameter.

    Raises
    ------
    ConfigError
        If there is no such parameter (the message suggests close names).
    """
    for p in PARAMS:
        if p.section == section and p.name == name:
            return p
    raise ConfigError(_unknown_msg(section, name))


# --- config dataclasses ------------------------------------------------------------------

@dataclass(frozen=True)
class WorldConfig:
    """The ``shared`` section (``/**``): duration, start stamp, Earth and body trajectory.

    Fields are documented in :data:`PARAMS`.
    """

    duration_s: float
    epoch_s: float
    earth_rotation: bool
    latitude_deg: float
    longitude_deg: float
    height_m: float
    heading_deg: float
    trajectory: str
    speed_mps: float
    straight_s: float
    turn_rate_dps: float
    turn_deg: float
    body_frame_id: str
    sensor_frame_id: str
    roll_amplitude_deg: float
    roll_period_s: float
    pitch_amplitude_deg: float
    pitch_period_s: float
    yaw_amplitude_deg: float
    yaw_period_s: float
    heave_amplitude_m: float
    heave_period_s: float
    trajectory_file: str


@dataclass(frozen=True)
class TurntableConfig:
    """The ``turntable`` section: rotation scheme and encoder. See :data:`PARAMS`."""

    scheme: str
    axis: str
    rate_dps: float
    start_angle_deg: float
    reverse_every_revs: float
    positions: int
    dwell_s: float
    inner_axis: str
    inner_rate_dps: float
    inner_start_angle_deg: float
    encoder_resolution_deg: float
    encoder_latency_s: float
    encoder_rate_hz: float
    wait_for_subscribers: int
    wait_timeout_s: float
    index_axes: int
    max_accel_dps2: float


@dataclass(frozen=True)
class ImuConfig:
    """The ``imu`` section: output and sensor errors (eqs. (5)-(8) plus noise)."""

    rate_hz: float
    output: str
    gyro_bias_dph: tuple[float, ...]
    accel_bias_mps2: tuple[float, ...]
    gyro_scale_factor_ppm: tuple[float, ...]
    accel_scale_factor_ppm: tuple[float, ...]
    gyro_misalignment_ppm: tuple[float, ...]
    accel_misalignment_ppm: tuple[float, ...]
    gyro_arw_dpsh: float
    accel_vrw_mpsph: float
    gyro_bias_instability_dph: float
    gyro_bias_corr_time_s: float
    accel_bias_instability_mps2: float
    accel_bias_corr_time_s: float
    seed: int
    wait_for_subscribers: int
    wait_timeout_s: float
    config_timeout_s: float
    gyro_bias_sigma_dph: tuple[float, ...]
    accel_bias_sigma_mps2: tuple[float, ...]
    gyro_scale_factor_sigma_ppm: tuple[float, ...]
    accel_scale_factor_sigma_ppm: tuple[float, ...]
    gyro_misalignment_sigma_ppm: tuple[float, ...]
    accel_misalignment_sigma_ppm: tuple[float, ...]
    gyro_rrw_dphpsh: float
    accel_rrw_mps2psh: float
    run: int
    truth_every: int


@dataclass(frozen=True)
class NavConfig:
    """The ``nav`` section: navigation mode and options."""

    mode: str
    output_rate_hz: float
    coning_correction: bool
    sculling_correction: bool
    earth_model: str
    max_wait_s: float
    max_encoder_gap_s: float
    config_timeout_s: float
    time_base: str
    config_source: str
    imu_rate_hz: float
    imu_output: str
    table_axes: str
    encoder_rate_hz: float
    initial_state: str
    initial_latitude_deg: float
    initial_longitude_deg: float
    initial_height_m: float
    initial_rpy_deg: tuple[float, ...]
    initial_velocity_ned_mps: tuple[float, ...]
    input_reliability: str
    imu_axes: str
    imu_mounting_rpy_deg: tuple[float, ...]
    encoder_source: str
    table_joint_names: str
    vertical_channel: str
    height_aiding_rate_hz: float
    height_aiding_noise_m: float
    height_aiding_bias_m: float
    height_aiding_time_constant_s: float
    filter: str
    filter_states: int
    filter_rate_hz: float
    filter_propagation_hz: float
    filter_noise: str
    filter_gyro_bias_sigma_dph: float
    filter_accel_bias_sigma_mps2: float
    filter_gyro_scale_factor_sigma_ppm: float
    filter_accel_scale_factor_sigma_ppm: float
    filter_gyro_arw_dpsh: float
    filter_accel_vrw_mpsph: float
    filter_gyro_rrw_dphpsh: float
    filter_accel_rrw_mps2psh: float
    filter_attitude_sigma_deg: tuple[float, ...]
    filter_velocity_sigma_mps: float
    filter_position_sigma_m: float
    align_s: float
    align_method: str
    fine_align_s: float
    zupt: str
    zupt_sigma_mps: float
    fix_rate_hz: float
    fix_sigma_m: float
    fix_source: str
    fix_outage_s: tuple[float, ...]
    velocity_aiding_rate_hz: float
    velocity_aiding_sigma_mps: float
    odom_frame_id: str
    fix_frame_id: str
    health_window_s: float
    health_min_rate_fraction: float
    health_stale_s: float
    output_history: int


SECTION_CLASSES: dict[str, type] = {
    "shared": WorldConfig, "turntable": TurntableConfig, "imu": ImuConfig, "nav": NavConfig,
}
"""Dataclass of each section."""

for _sec, _cls in SECTION_CLASSES.items():
    _names = [f.name for f in dataclasses.fields(_cls)]
    if _names != [p.name for p in params_of(_sec)]:  # pragma: no cover - table consistency
        raise RuntimeError(f"{_cls.__name__} fields do not match the {_sec} parameter table")


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario.

    Attributes
    ----------
    world : WorldConfig
    turntable : TurntableConfig
    imu : ImuConfig
    nav : NavConfig
    origins : mapping
        Where each given value came from (see :meth:`origin`).
    """

    world: WorldConfig
    turntable: TurntableConfig
    imu: ImuConfig
    nav: NavConfig
    origins: Mapping[str, str] = dataclasses.field(default_factory=dict, compare=False,
                                                    hash=False, repr=False)
    """``section.name -> origin`` of every value not left at its default (``file:line``,
    ``--set ...``, a node name); not part of the scenario's identity."""

    def origin(self, key: str) -> str:
        """Where the value of ``section.name`` came from (``default`` when not given)."""
        return self.origins.get(key, "default")

    def section(self, section: str) -> Any:
        """The config dataclass of a section name (``shared`` is :attr:`world`)."""
        return self.world if section == "shared" else getattr(self, section)

    def get(self, key: str) -> Any:
        """Value of ``section.name``."""
        section, _, name = key.partition(".")
        param(section, name)
        return getattr(self.section(section), name)

    def values(self, section: str) -> dict[str, Any]:
        """``{name: value}`` of a section, arrays as lists."""
        cfg = self.section(section)
        return {p.name: _plain(getattr(cfg, p.name)) for p in params_of(section)}

    def with_overrides(self, overrides: Iterable[Override]) -> Scenario:
        """A copy with ``section.name=value`` overrides applied and validated."""
        raw = {s: self.values(s) for s in SECTIONS}
        return _finish(raw, overrides, dict(self.origins))

    @property
    def n_imu_samples(self) -> int:
        """Number of IMU samples, ``round(duration_s * rate_hz)``."""
        return int(round(self.world.duration_s * self.imu.rate_hz))


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


# --- YAML typing like rcl ------------------------------------------------------------------

class _RclLoader(yaml.SafeLoader):
    """SafeLoader whose floats follow YAML 1.2 (``1e-3`` is a float), as rcl types them.

    It also refuses a key repeated in one mapping: YAML requires unique keys, and PyYAML
    would keep the last one silently, so an invalid first value would never be seen.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                repeated = key in seen
            except TypeError:  # unhashable: the base class says so
                break
            if repeated:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} repeated (first at line {seen[key]}); each key "
                    f"once per mapping", key_node.start_mark)
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


_FLOAT_RE = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_RclLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_RclLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE,
                                 list("-+0123456789."))


def _yaml_error(exc: Exception, where: str, at_line: bool = True) -> ConfigError:
    """A one-line ConfigError for a YAML error, at its line and column when known."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    text = " ".join(f"{context}: {problem}".split()) if context else " ".join(
        str(problem).split())
    if mark is not None and at_line:
        return ConfigError(f"{where}:{mark.line + 1}:{mark.column + 1}: not valid YAML: "
                           f"{text}")
    return ConfigError(f"{where}: not valid YAML: {text}")


MAX_YAML_ELEMENTS = 100_000
"""Most nodes (scalars, lists, mappings) a parameter file or one ``--set`` value may hold
once its aliases are expanded. PyYAML shares an anchored value between its aliases, so a
"billion laughs" of a few hundred bytes loads at once, but anything that then walks, copies
or prints it (a refusal quoting the value) expands it: the verbs hung at 30 MB/s. The
largest real file (a trajectory's waypoints inline) holds a few thousand."""


def _expanded_size(node: yaml.Node, memo: dict[int, int], cap: int) -> int:
    """Nodes under ``node`` with aliases expanded, at most ``cap + 1``.

    A node shared by aliases is one object of the composed graph, counted each time it is
    used; each is visited once (``memo``), so a bomb costs its written size.
    """
    key = id(node)
    if key in memo:
        return memo[key]
    total = 1
    if isinstance(node, yaml.SequenceNode):
        children: list[yaml.Node] = list(node.value)
    elif isinstance(node, yaml.MappingNode):
        children = [n for pair in node.value for n in pair]
    else:
        children = []
    for child in children:
        total += _expanded_size(child, memo, cap)
        if total > cap:
            total = cap + 1
            break
    memo[key] = total
    return total


def _check_expanded_size(root: yaml.Node, where: str, at_line: bool) -> None:
    """Refuse a document whose aliases expand beyond :data:`MAX_YAML_ELEMENTS`.

    The message names the deepest key whose value does (``imu.gyro_bias_dph``) and its line.
    """
    memo: dict[int, int] = {}
    if _expanded_size(root, memo, MAX_YAML_ELEMENTS) <= MAX_YAML_ELEMENTS:
        return
    node, path = root, []
    while isinstance(node, yaml.MappingNode):
        big = [(k, v) for k, v in node.value
               if _expanded_size(v, memo, MAX_YAML_ELEMENTS) > MAX_YAML_ELEMENTS]
        if not big:
            break
        key, node = big[0]
        if isinstance(key, yaml.ScalarNode) and key.value != "ros__parameters":
            part = str(key.value).rsplit("/", 1)[-1]  # /**/imu -> imu, /** -> (shared)
            if part and part != "**":
                path.append(part[:60])
    name = ".".join(path) or "the document"
    mark = node.start_mark
    where = where if len(where) <= 100 else where[:80] + "..."
    at = f"{where}:{mark.line + 1}:{mark.column + 1}" if at_line else where
    raise ConfigError(f"{at}: {name}: the value expands to more than {MAX_YAML_ELEMENTS:,} "
                      "elements through YAML aliases (*name); refused before it is expanded "
                      "(write the value out, or use fewer aliases)")


def _yaml_load(text: str, where: str, at_line: bool = True) -> Any:
    loader = _RclLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_expanded_size(root, where, at_line)
        return loader.construct_document(root)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, where, at_line) from None
    except RecursionError:
        raise ConfigError(f"{where}: not valid YAML: nested too deeply") from None
    finally:
        loader.dispose()


def parse_yaml(text: str, where: str) -> Any:
    """Parse a parameter file's text as rcl types it, its aliases bounded.

    Raises
    ------
    ConfigError
        ``where:line:column: not valid YAML: ...``, or an alias bomb
        (:data:`MAX_YAML_ELEMENTS`).
    """
    return _yaml_load(text, where)


def _value_lines(text: str) -> dict[tuple[str, str], int]:
    """Line (1-based) of each ``ros__parameters`` value: ``(top-level key, name) -> line``.

    Only called on text that :func:`_yaml_load` has parsed; anything unexpected gives no
    line (the messages then name the file alone).
    """
    lines: dict[tuple[str, str], int] = {}
    try:
        root = yaml.compose(text, Loader=_RclLoader)  # noqa: S506 - SafeLoader subclass
    except (yaml.YAMLError, RecursionError):  # pragma: no cover - parsed before
        return lines
    if not isinstance(root, yaml.MappingNode):
        return lines
    for key, body in root.value:
        if not isinstance(body, yaml.MappingNode):
            continue
        for k2, params in body.value:
            if k2.value != "ros__parameters" or not isinstance(params, yaml.MappingNode):
                continue
            for name, value in params.value:
                if isinstance(name, yaml.ScalarNode):
                    lines[(str(key.value), str(name.value))] = value.start_mark.line + 1
    return lines


def decode_text(data: bytes, where: str) -> str:
    """Decode a UTF-8 file's bytes (a BOM is allowed).

    Raises
    ------
    ConfigError
        For bytes that are not UTF-8, naming the byte offset and its line.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError(f"{where}:{line}: not UTF-8 text (byte {exc.start}, "
                          f"0x{data[exc.start]:02x}): a scenario file is UTF-8 YAML") from None


# --- validation ------------------------------------------------------------------------

def _unknown_msg(section: str, name: str) -> str:
    if section not in SECTIONS:
        close = difflib.get_close_matches(section, SECTIONS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return f"unknown section {section!r}{hint} (sections: {', '.join(SECTIONS)})"
    names = [p.name for p in params_of(section)]
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
    others = [p.key for p in PARAMS if p.name == name and p.section != section]
    hint = ""
    if others:
        hint = f"; it belongs to {others[0].split('.')[0]!r}"
    elif close:
        hint = "; did you mean " + " or ".join(repr(c) for c in close) + "?"
    return f"unknown parameter {section}.{name}{hint} (known in {section}: {', '.join(names)})"


_SHOW = reprlib.Repr()
_SHOW.maxlist = _SHOW.maxtuple = _SHOW.maxdict = 12
_SHOW.maxlevel = 3
_SHOW.maxstring = _SHOW.maxother = 80


def _show(v: Any) -> str:
    """``repr(v)`` bounded for a message.

    At most 12 items a level, 3 levels, 80 characters a string, 200 in all: a refused value
    of 60,000 items used to print 300 kB.
    """
    text = _SHOW.repr(v)
    return text if len(text) <= 200 else text[:196] + " ..."


def _fmt_range(p: ParamSpec) -> str:
    return f"[{p.min}, {p.max}]"


def _check_number(p: ParamSpec, v: Any, where: str) -> None:
    if isinstance(v, float) and not math.isfinite(v):
        raise ConfigError(f"{where}: {_show(v)} is not finite; NaN and Inf are not allowed")
    if p.min is not None and v < p.min or p.max is not None and v > p.max:
        raise ConfigError(f"{where}: {_show(v)} is out of range; allowed {_fmt_range(p)}"
                          + (f" {p.unit}" if p.unit else ""))


def _type_name(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "double"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    if v is None:
        return "empty value"
    return type(v).__name__


def _float_hint(v: Any) -> str:
    if isinstance(v, bool):
        return ""
    if isinstance(v, int):
        return f"; write {v}.0 (ROS 2 refuses an integer for a double parameter)"
    if isinstance(v, list) and any(isinstance(x, int) and not isinstance(x, bool) for x in v):
        fixed = ", ".join(f"{x}.0" if isinstance(x, int) else repr(x) for x in v)
        return f"; write every element as a float, e.g. [{fixed}]"
    return ""


def validate_value(p: ParamSpec, v: Any) -> Any:
    """Check one value against its spec and return it in the dataclass form.

    Parameters
    ----------
    p : ParamSpec
    v : Any
        The value as read from YAML (lists for arrays).

    Returns
    -------
    Any
        The value (arrays as tuples of float).

    Raises
    ------
    ConfigError
        Naming ``section.name`` and what is allowed: wrong type (integers for doubles
        included), NaN/Inf, out of range, not one of the choices, wrong array length.
    """
    where = p.key
    if p.type == "double":
        if not isinstance(v, float):
            raise ConfigError(f"{where}: expected a double ({p.unit or 'no unit'}), got "
                              f"{_type_name(v)} {_show(v)}{_float_hint(v)}")
        _check_number(p, v, where)
        return v
    if p.type == "integer":
        if isinstance(v, bool) or not isinstance(v, int):
            hint = f"; write {int(v)}" if isinstance(v, float) and v.is_integer() else ""
            raise ConfigError(f"{where}: expected an integer, got {_type_name(v)} "
                              f"{_show(v)}{hint}")
        if p.choices is not None and v not in p.choices:
            allowed = ", ".join(str(c) for c in p.choices)
            raise ConfigError(f"{where}: {_show(v)} is not allowed; allowed: {allowed}")
        _check_number(p, v, where)
        return v
    if p.type == "bool":
        if not isinstance(v, bool):
            raise ConfigError(f"{where}: expected true or false, got {_type_name(v)} {_show(v)}")
        return v
    if p.type == "string":
        if not isinstance(v, str):
            raise ConfigError(f"{where}: expected a string, got {_type_name(v)} {_show(v)}"
                              + (f"; allowed: {', '.join(p.choices)}" if p.choices else ""))
        if p.choices is not None and v not in p.choices:
            close = difflib.get_close_matches(v, p.choices, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"{where}: unknown value {_show(v)}{hint}; allowed: "
                              f"{', '.join(p.choices)}")
        return v
    if p.type == "double_array":
        if not isinstance(v, list) or not all(
            isinstance(x, float) for x in v
        ):
            raise ConfigError(f"{where}: expected a list of {p.length} doubles "
                              f"({p.unit}), got {_type_name(v)} {_show(v)}{_float_hint(v)}")
        if p.length is not None and len(v) != p.length:
            raise ConfigError(f"{where}: expected {p.length} elements, got {len(v)}")
        for i, x in enumerate(v):
            _check_number(p, x, f"{where}[{i}]")
        return tuple(v)
    raise AssertionError(f"unhandled parameter type {p.type}")  # pragma: no cover


def check_value(key: str, value: Any, origin: str) -> Any:
    """Check a value given outside a scenario file (a verb's own option) by the table's rule.

    Parameters
    ----------
    key : str
        ``section.name`` whose rule applies (``shared.latitude_deg`` for ``--latitude``).
    value : Any
    origin : str
        Where the value came from (``--latitude 95``), first in the message.

    Returns
    -------
    Any
        The value as :func:`validate_value` returns it.

    Raises
    ------
    ConfigError
    """
    section, _, name = key.partition(".")
    try:
        return validate_value(param(section, name), value)
    except ConfigError as exc:
        raise ConfigError(f"{origin}: {exc}") from None


# --- rules between parameters --------------------------------------------------------------

STAMP_LIMIT_S: float = 2.0**31
"""Stamps are ``builtin_interfaces/Time`` (int32 seconds): ``epoch_s + duration_s`` must stay
below this [s]."""

UNWRAP_STEP_MAX_DEG: float = 90.0
"""Largest turn of a table axis between two encoder readings the navigator accepts [deg]
(:func:`_check_encoder`, rule 1)."""

INTERP_ERROR_MAX_DEG: float = 1.0
"""Largest worst-case error of the interpolated table angle at a rate step [deg]
(:func:`_check_encoder`, rule 2)."""

Cite = Callable[[str], str]
"""``cite(key)``: ``"section.name = value unit (origin)"`` for a message."""


def _moving_axes(tt: TurntableConfig) -> list[tuple[str, float]]:
    """``(rate key, rate [deg/s])`` of each table axis that moves, at its fastest rate."""
    if tt.scheme == "none":
        return []
    axes = [("turntable.rate_dps", tt.rate_dps)]
    if tt.scheme == "two_axis":
        axes.append(("turntable.inner_rate_dps", tt.inner_rate_dps))
    return [(k, r) for k, r in axes if r > 0.0]


def _check_encoder(s: Scenario, cite: Cite, with_nav: bool = True) -> None:
    """The encoder must be read often enough for the table motion.

    The navigator gets the table angles at each IMU stamp by linear interpolation, in time,
    of the two encoder readings around it (angles and rates), after unwrapping the readings:
    each step takes the ``2 pi`` branch nearest to the step predicted from the mean of the
    two readings' rates (:func:`rins_nav.core.mechanization.unwrap_encoder`). Let
    ``h = 1 / turntable.encoder_rate_hz`` and ``theta = Omega h`` the angle an axis turns
    between two readings, ``Omega`` its rate: ``turntable.rate_dps`` for the outer axis (for
    ``indexing`` the move rate; the 8-position sequence moves its inner axis at that rate
    too), ``turntable.inner_rate_dps`` for the inner axis of ``two_axis``.

    1. *Unwrapping*, every scheme that moves. At a constant rate the predicted step is exact.
       When the rate reverses inside an interval the two rates are ``+Omega`` and ``-Omega``,
       the prediction is 0 and the true step anywhere in ``[-theta, theta]``: the nearest
       branch is the right one only while ``theta < 180 deg``; past it the body attitude is
       off by up to a half turn for the rest of the run (pi rad at ``theta = 360 deg``, the
       0.1 Hz encoder on the default table). Rule: ``theta <= UNWRAP_STEP_MAX_DEG`` (90
       deg), half the ambiguity, as margin for the quantization and a missed reading; the
       same bound holds for the largest step the live navigator interpolates across missing
       readings, ``floor(nav.max_encoder_gap_s / h) h``.
    2. *Interpolation*, the schemes whose rate steps (``reversing``, ``indexing``). Linear
       interpolation is exact at a constant rate (``continuous``, ``two_axis``) whatever
       ``theta``. Across a step of the rate by ``dOmega`` at ``tau`` inside ``[0, h]`` the
       angle has a kink that the chord misses by ``|dOmega| tau (h - tau) / h <=
       |dOmega| h / 4``: ``theta / 2`` at a reversal (``dOmega = 2 Omega``), ``theta / 4``
       where an indexing move starts or stops. That error goes straight into the body
       attitude ``C_nb = C_ns C_sb`` for one encoder interval at every step that does not
       fall on a reading (the mechanization integrates in the sensor frame, so velocity and
       position hardly see it). An indexing dwell shorter than ``h`` puts a stop and the
       next start, in the opposite direction for most moves of the sequences, into one
       interval: a reversal again. Rule: the worst case at most ``INTERP_ERROR_MAX_DEG``
       (1 deg): ``theta <= 2 deg`` for ``reversing`` and for ``indexing`` with
       ``dwell_s < h``, ``theta <= 4 deg`` for ``indexing`` otherwise. Measured
       with ideal sensors at 36 deg/s, steps off the readings: reversing, theta = 1, 2, 5, 10
       deg gives 0.48, 0.96, 2.5, 5.0 deg of attitude error; indexing, theta = 2, 5, 10 deg:
       0.48, 1.2, 2.0 deg (dwell 1.23 s), theta = 4 deg with a 0.05 s dwell: 1.2 deg;
       continuous and two-axis: 0 at any theta below 180 deg.
    3. ``nav.max_encoder_gap_s >= h``: the live navigator rejects a reading more than
       that after the last accepted one, so a shorter limit rejects every reading.

    ``with_nav`` False skips the rules on ``nav.max_encoder_gap_s`` (a node without the nav
    section).

    Raises
    ------
    ConfigError
        Naming both parameters, the rule and the encoder rate that satisfies it.
    """
    tt, nav = s.turntable, s.nav
    h = 1.0 / tt.encoder_rate_hz
    gap = math.floor(nav.max_encoder_gap_s / h + 1e-9) * h
    # theta / kink: the worst interpolation error; an indexing dwell shorter than a reading
    # interval puts a stop and the next (reversed) start in one interval: a reversal
    short_dwell = tt.scheme == "indexing" and tt.dwell_s < h
    kink = {"reversing": 2.0, "indexing": 2.0 if short_dwell else 4.0}.get(tt.scheme)
    for key, rate in _moving_axes(tt):
        theta = rate * h
        if theta > UNWRAP_STEP_MAX_DEG * (1.0 + 1e-9):
            raise ConfigError(
                f"{cite('turntable.encoder_rate_hz')} is too slow for {cite(key)}: the table "
                f"turns {theta:g} deg between two encoder readings, and the unwrapping of the "
                f"angles is ambiguous near a half turn; rule: {key.split('.')[1]} / "
                f"encoder_rate_hz <= {UNWRAP_STEP_MAX_DEG:g} deg, so encoder_rate_hz >= "
                f"{rate / UNWRAP_STEP_MAX_DEG:g} Hz")
        if kink is not None and theta / kink > INTERP_ERROR_MAX_DEG * (1.0 + 1e-9):
            limit = kink * INTERP_ERROR_MAX_DEG
            raise ConfigError(
                f"{cite('turntable.encoder_rate_hz')} is too slow for {cite(key)} with "
                f"{cite('turntable.scheme')}"
                + (f" and {cite('turntable.dwell_s')} shorter than a reading interval"
                   if short_dwell else "")
                + f": the table turns {theta:g} deg between two encoder readings, and "
                f"interpolating across a "
                f"{'start or stop' if kink == 4.0 else 'reversal'} errs by up "
                f"to {theta / kink:g} deg; rule: {tt.scheme} needs {key.split('.')[1]} / "
                f"encoder_rate_hz <= {limit:g} deg (at most {INTERP_ERROR_MAX_DEG:g} deg of "
                f"interpolation error), so encoder_rate_hz >= {rate / limit:g} Hz")
    if not with_nav:
        return
    if h > nav.max_encoder_gap_s:
        raise ConfigError(
            f"{cite('nav.max_encoder_gap_s')} is shorter than one encoder interval "
            f"(1 / {cite('turntable.encoder_rate_hz')} = {h:g} s): the navigator would reject "
            f"every reading as a gap; rule: max_encoder_gap_s >= 1 / encoder_rate_hz")
    for key, rate in _moving_axes(tt):
        if rate * gap > UNWRAP_STEP_MAX_DEG * (1.0 + 1e-9):
            raise ConfigError(
                f"{cite('nav.max_encoder_gap_s')} is too long for {cite(key)}: across an "
                f"accepted gap of {gap:g} s the table turns {rate * gap:g} deg, and the "
                f"unwrapping of the angles is ambiguous near a half turn; rule: "
                f"{key.split('.')[1]} * max_encoder_gap_s <= {UNWRAP_STEP_MAX_DEG:g} deg, so "
                f"max_encoder_gap_s <= {UNWRAP_STEP_MAX_DEG / rate:g} s")


def _cross_check(s: Scenario, cite: Cite | None = None,
                 known: Iterable[str] | None = None) -> None:
    """Rules between parameters; each refusal names the parameters, their origins, the rule.

    ``known`` (sections) limits the rules to those whose parameters are all known: a node
    that has only its own sections (the others hold defaults, not the run's values) checks
    the rules it can; None checks every rule.

    * ``reversing`` and ``indexing`` need ``turntable.rate_dps > 0``; ``two_axis`` and
      8-position ``indexing`` need ``inner_axis`` different from ``axis``.
    * ``straight_and_turn`` needs a straight leg or a turn.
    * ``shared.duration_s`` holds at least one IMU interval; ``epoch_s + duration_s`` is a
      ROS stamp (below :data:`STAMP_LIMIT_S`).
    * ``nav.output_rate_hz <= imu.rate_hz``: rows fall on IMU samples, so a faster output
      would silently come at the IMU rate. An output rate that does not divide the IMU rate
      is allowed: each row is the sample nearest ``j / output_rate_hz`` (at most half an IMU
      interval off, the ``t_s`` column gives the exact stamp) and the mean row rate is the
      one asked for.
    * ``imu.truth_every > 1`` needs a whole number of IMU samples between output rows that
      it divides (:func:`row_step`): a live navigation node measures its errors at the rows
      against the truth messages, and a row without one would have no errors.
    * The encoder rate against the table motion and ``nav.max_encoder_gap_s``:
      :func:`_check_encoder`.

    Raises
    ------
    ConfigError
    """
    if cite is None:
        cite = _citer(s, {})
    have = set(SECTIONS if known is None else known)

    def knows(*sections: str) -> bool:
        return have.issuperset(sections)

    tt, w = s.turntable, s.world
    if tt.scheme in ("reversing", "indexing") and not tt.rate_dps > 0.0:
        raise ConfigError(f"turntable.rate_dps: scheme {tt.scheme!r} needs a rate > 0.0 "
                          f"({cite('turntable.scheme')}, {cite('turntable.rate_dps')})")
    if tt.scheme == "indexing" and tt.index_axes != 0 and not (
        (tt.index_axes == 1 and tt.positions in (2, 4, 8))
        or (tt.index_axes == 2 and tt.positions in (8, 16))
    ):
        raise ConfigError(f"turntable.index_axes: {tt.index_axes} is not available with "
                          f"{tt.positions} positions (1 axis: 2, 4 or 8 positions; 2 axes: 8 "
                          f"or 16; 0 = the sequence's own) ({cite('turntable.index_axes')}, "
                          f"{cite('turntable.positions')})")
    two = tt.scheme == "two_axis" or (
        tt.scheme == "indexing" and tt.positions in (8, 16) and tt.index_axes != 1)
    if two and tt.inner_axis == tt.axis:
        what = ("two_axis" if tt.scheme == "two_axis"
                else f"indexing with {tt.positions} positions")
        raise ConfigError(f"turntable.inner_axis: {what} needs inner_axis different from "
                          f"axis ({tt.axis!r}) ({cite('turntable.inner_axis')}, "
                          f"{cite('turntable.axis')})")
    if tt.max_accel_dps2 > 0.0 and tt.scheme != "indexing":
        raise ConfigError(f"turntable.max_accel_dps2: applies to indexing moves only (scheme "
                          f"{tt.scheme!r}); use 0.0 ({cite('turntable.max_accel_dps2')}, "
                          f"{cite('turntable.scheme')})")
    if w.trajectory in ("straight_and_turn", "marine") and not (
        w.straight_s > 0.0 or (w.turn_deg != 0.0 and w.turn_rate_dps > 0.0)
    ):
        raise ConfigError(f"shared.straight_s: {w.trajectory} needs straight_s > 0.0 or a "
                          f"turn (turn_deg != 0.0 and turn_rate_dps > 0.0) "
                          f"({cite('shared.straight_s')}, {cite('shared.turn_deg')}, "
                          f"{cite('shared.turn_rate_dps')})")
    if w.trajectory == "file" and not w.trajectory_file:
        raise ConfigError("shared.trajectory_file: trajectory 'file' needs the path of a "
                          f"trajectory CSV ({cite('shared.trajectory')})")
    if knows("shared", "imu") and s.n_imu_samples < 1:
        raise ConfigError("shared.duration_s: shorter than one IMU sample interval "
                          f"(1/imu.rate_hz = {1.0 / s.imu.rate_hz} s) "
                          f"({cite('shared.duration_s')}, {cite('imu.rate_hz')})")
    check_stamp_range(w.epoch_s, w.duration_s, cite)
    if knows("imu", "nav") and s.nav.output_rate_hz > s.imu.rate_hz:
        raise ConfigError(f"{cite('nav.output_rate_hz')} is faster than "
                          f"{cite('imu.rate_hz')}: the rows are IMU samples, so they would "
                          f"come at the IMU rate; rule: output_rate_hz <= imu.rate_hz")
    if knows("imu", "nav") and s.imu.truth_every > 1 and (
        row_step(s) == 0 or row_step(s) % s.imu.truth_every
    ):
        raise ConfigError(f"{cite('imu.truth_every')} does not fit {cite('nav.output_rate_hz')} "
                          f"and {cite('imu.rate_hz')}: the truth would come every "
                          f"{s.imu.truth_every} IMU samples, the rows need it every "
                          f"{s.imu.rate_hz / s.nav.output_rate_hz:g}; rule: imu.rate_hz / "
                          f"output_rate_hz is a whole multiple of truth_every (or truth_every "
                          f"= 1)")
    if knows("turntable"):
        _check_encoder(s, cite, with_nav=knows("nav"))
    if knows("nav"):
        _check_filter(s, cite, moving=knows("shared") and w.trajectory != "stationary",
                      at_a_place=not knows("shared") or w.trajectory == "stationary" or (
                          w.trajectory == "marine" and w.speed_mps == 0.0),
                      rate_hz=s.imu.rate_hz if knows("imu") and s.nav.config_source == "peers"
                      else s.nav.imu_rate_hz)
    if s.nav.odom_frame_id in ("", w.body_frame_id, w.sensor_frame_id):
        raise ConfigError(f"{cite('nav.odom_frame_id')} must be a frame id other than "
                          f"{cite('shared.body_frame_id')} and {cite('shared.sensor_frame_id')}")
    if knows("nav"):
        _check_inputs(s, cite)


def table_joint_names(s: Scenario) -> tuple[str, ...]:
    """The table's joint names of ``nav.table_joint_names``, outer to inner.

    Empty when not given (the navigation then takes the rins turntable's,
    :func:`rins_sim.world.urdf.joint_names`).
    """
    text = s.nav.table_joint_names.strip()
    return tuple(x.strip() for x in text.split(",")) if text else ()


def _check_inputs(s: Scenario, cite: Cite) -> None:
    """``nav.imu_axes`` is an axes map; ``nav.table_joint_names`` names every table axis."""
    from rins_sim.world.frames import axes_map

    nav = s.nav
    try:
        axes_map(nav.imu_axes)
    except ValueError as exc:
        raise ConfigError(f"{cite('nav.imu_axes')}: {exc}") from None
    text = nav.table_joint_names.strip()
    names = [x.strip() for x in text.split(",")] if text else []
    if text and (any(not n for n in names) or len(set(names)) != len(names)):
        raise ConfigError(f"{cite('nav.table_joint_names')}: expected distinct joint names, "
                          "outer to inner, separated by commas (e.g. 'table_outer_joint, "
                          "table_inner_joint')")
    if nav.encoder_source != "joint_states" or nav.mode != "rins" or not text:
        return
    if nav.config_source == "parameters":  # (peers: the table's axes are checked at start)
        n_axes = 0 if nav.table_axes == "none" else len(nav.table_axes.split(","))
        if len(names) != n_axes:
            raise ConfigError(f"{cite('nav.table_joint_names')} names {len(names)} joint(s), "
                              f"but the table has {n_axes} axis(es) "
                              f"({cite('nav.table_axes')}); rule: one joint per table axis, "
                              "outer to inner")


def row_step(s: Scenario) -> int:
    """IMU samples between two output rows when that is a whole number, else 0.

    The output rows are the samples ``rint(j step)``, ``step = imu.rate_hz /
    nav.output_rate_hz`` in floating point, and the last; with a whole step ``m`` they are
    ``j m``, so a truth published at every N-th sample (``imu.truth_every``) covers them
    when N divides ``m``.
    """
    step = s.imu.rate_hz / s.nav.output_rate_hz  # the float the rows are computed from
    return int(step) if step == math.floor(step) else 0


def _multiple(a: float, b: float) -> bool:
    """``a / b`` is a whole number >= 1 (to a part in 1e9)."""
    r = a / b
    return r >= 1.0 - 1e-9 and abs(r - round(r)) <= 1e-9 * r


def _check_filter(s: Scenario, cite: Cite, moving: bool, rate_hz: float,
                  at_a_place: bool = True) -> None:
    """Rules of the navigation filter (``nav.filter`` and its aiding).

    * Alignment, zero-velocity updates, fixes and body velocity need ``nav.filter: ekf``
      (refused rather than ignored).
    * ``filter_propagation_hz`` is a whole multiple of ``filter_rate_hz``, which is a whole
      multiple of ``fix_rate_hz`` and ``velocity_aiding_rate_hz``; the propagation is not
      faster than the IMU.
    * Coarse alignment needs a body that stays at one place: stationary, or swaying there
      (``marine`` at ``speed_mps`` 0: a ship at the pier); ``zupt: always`` a stationary
      one (``shared.trajectory``).
    * Simulated aiding (``fix_source: sim``, body velocity) needs ``time_base: grid``; the
      filter does not run with ``vertical_channel: aided`` (the fixes aid the height).
    """
    nv = s.nav
    used = [k for k, on in (("nav.align_s", nv.align_s > 0.0), ("nav.zupt", nv.zupt != "none"),
                            ("nav.fix_rate_hz", nv.fix_rate_hz > 0.0),
                            ("nav.velocity_aiding_rate_hz", nv.velocity_aiding_rate_hz > 0.0))
            if on]
    if nv.filter == "none":
        if used:
            raise ConfigError(f"{cite(used[0])} needs the navigation filter: set nav.filter "
                              f"'ekf' ({cite('nav.filter')})")
        return
    if not _multiple(nv.filter_propagation_hz, nv.filter_rate_hz):
        raise ConfigError(f"{cite('nav.filter_propagation_hz')} must be a whole multiple of "
                          f"{cite('nav.filter_rate_hz')}")
    if nv.filter_propagation_hz > rate_hz:
        raise ConfigError(f"{cite('nav.filter_propagation_hz')} is faster than the IMU "
                          f"({rate_hz:g} Hz); rule: filter_propagation_hz <= IMU rate")
    for key, value in (("nav.fix_rate_hz", nv.fix_rate_hz),
                       ("nav.velocity_aiding_rate_hz", nv.velocity_aiding_rate_hz)):
        if value > 0.0 and not _multiple(nv.filter_rate_hz, value):
            raise ConfigError(f"{cite(key)}: {cite('nav.filter_rate_hz')} must be a whole "
                              f"multiple of it (measurements come at filter epochs)")
    if not at_a_place and nv.align_s > 0.0:
        raise ConfigError(f"{cite('nav.align_s')} needs a body that stays at one place "
                          f"(stationary, or marine at speed_mps 0.0: swaying at the pier), not "
                          f"{cite('shared.trajectory')} with {cite('shared.speed_mps')}")
    if moving and nv.zupt == "always":
        raise ConfigError(f"{cite('nav.zupt')} needs a stationary body, not "
                          f"{cite('shared.trajectory')}")
    if nv.zupt == "align" and nv.align_s == 0.0:
        raise ConfigError(f"{cite('nav.zupt')}: 'align' applies after a coarse alignment; "
                          f"set {cite('nav.align_s')} > 0.0 or use 'always'")
    if nv.time_base != "grid" and (
            (nv.fix_rate_hz > 0.0 and nv.fix_source == "sim") or nv.velocity_aiding_rate_hz > 0.0):
        raise ConfigError(f"{cite('nav.fix_source')}: simulated aiding comes from the "
                          f"simulated world, so it needs nav.time_base 'grid' "
                          f"({cite('nav.time_base')}); on hardware use fix_source 'topic'")
    if nv.vertical_channel == "aided":
        raise ConfigError(f"{cite('nav.vertical_channel')}: 'aided' has its own height loop; "
                          f"with nav.filter 'ekf' use 'free' (fixes aid the height) or 'fixed'")
    o0, o1 = nv.fix_outage_s
    if o1 < o0:
        raise ConfigError(f"{cite('nav.fix_outage_s')}: the end ({o1!r} s) is before the "
                          f"start ({o0!r} s)")


def check_stamp_range(epoch_s: float, duration_s: float, cite: Cite | None = None) -> None:
    """Refuse a run whose stamps pass the largest ROS stamp (int32 seconds).

    Raises
    ------
    ConfigError
    """
    end = epoch_s + duration_s
    if not math.isfinite(end) or end >= STAMP_LIMIT_S:
        what = (f"{cite('shared.epoch_s')} + {cite('shared.duration_s')}" if cite else
                "shared.epoch_s + shared.duration_s")
        raise ConfigError(f"{what} = {end!r} s is past the largest ROS stamp (2147483647 s); "
                          f"rule: epoch_s + duration_s < 2147483648.0 s")


def _citer(s: Scenario, origins: Mapping[str, str]) -> Cite:
    def cite(key: str) -> str:
        section, _, name = key.partition(".")
        p = param(section, name)
        unit = f" {p.unit}" if p.unit else ""
        return f"{key} = {format_value(s.get(key))}{unit} ({origins.get(key, 'default')})"
    return cite


def _build(raw: Mapping[str, Mapping[str, Any]], origins: Mapping[str, str] | None = None,
           known: Iterable[str] | None = None) -> Scenario:
    """Validate section values into a Scenario; messages start with each value's origin."""
    origins = {} if origins is None else origins
    parts = {}
    for section in SECTIONS:
        values = raw.get(section, {})
        for name in values:
            try:
                param(section, name)
            except ConfigError as exc:
                where = origins.get(f"{section}.{name}")
                raise ConfigError(f"{where}: {exc}" if where else str(exc)) from None
        kwargs = {}
        for p in params_of(section):
            v = values.get(p.name, _plain(p.default))
            try:
                kwargs[p.name] = validate_value(p, v)
            except ConfigError as exc:
                where = origins.get(p.key)
                raise ConfigError(f"{where}: {exc}" if where else str(exc)) from None
        parts[section] = SECTION_CLASSES[section](**kwargs)
    s = Scenario(world=parts["shared"], turntable=parts["turntable"], imu=parts["imu"],
                 nav=parts["nav"], origins=dict(origins))
    _cross_check(s, _citer(s, origins), known)
    return s


def default_scenario() -> Scenario:
    """The scenario made of every parameter's default."""
    return _build({})


def _section_of_key(key: Any, namespace: str | None, where: str) -> str | None:
    """Section of a top-level file key, or None when it targets another namespace."""
    if not isinstance(key, str):
        raise ConfigError(f"{where}: top-level key {_show(key)} is not a node name")
    if key in ("/**", "**"):
        return "shared"
    parts = key.split("/")
    node = parts[-1]
    prefix = "/".join(p for p in parts[:-1] if p)
    if node not in NODE_SECTIONS:
        close = difflib.get_close_matches(node, NODE_SECTIONS, n=1, cutoff=0.4)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"{where}: unknown node key {_show(key)}{hint} (allowed: '/**' for "
                          f"shared values and turntable, imu, nav, e.g. '/**/imu')")
    if prefix in ("", "**", "*"):
        return node
    if namespace is not None and prefix != namespace.strip("/"):
        return None
    return node


def _raw_from_data(data: Any, where: str, namespace: str | None,
                   origins: dict[str, str] | None = None,
                   lines: Mapping[tuple[str, str], int] | None = None
                   ) -> dict[str, dict[str, Any]]:
    """Section -> {name: value} of one parsed parameter file, keys merged in file order.

    ``origins`` (filled in) gets ``section.name -> "file:line"`` (``where`` alone when
    ``lines`` does not know the line).
    """
    raw: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    if data is None:
        return raw
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping of node names (ROS 2 parameter file)")
    lines = lines or {}
    for key, body in data.items():
        section = _section_of_key(key, namespace, where)
        if not isinstance(body, dict) or set(body) != {"ros__parameters"}:
            raise ConfigError(f"{where}: {_show(key)} must hold exactly one key, "
                              "'ros__parameters'")
        params = body["ros__parameters"] or {}
        if not isinstance(params, dict):
            raise ConfigError(f"{where}: {_show(key)}.ros__parameters must be a mapping")
        if section is None:
            continue
        for name, value in params.items():
            line = lines.get((str(key), str(name)))
            at = f"{where}:{line}" if line else where
            try:
                # every value as given, also one that a later file or --set replaces: a
                # broken file is refused even when this run would not use the value
                validate_value(param(section, str(name)), value)
            except ConfigError as exc:
                raise ConfigError(f"{at}: {exc}") from None
            raw[section][str(name)] = value
            if origins is not None:
                origins[f"{section}.{name}"] = at
    return raw


def _n_given(data: Any) -> int:
    """Parameters a parsed file sets (any namespace); the file's structure is checked."""
    if not isinstance(data, dict):
        return 0
    return sum(len(body["ros__parameters"] or {}) for body in data.values())


def scenario_from_dict(data: Any, overrides: Iterable[Override] = (), where: str = "scenario",
                       namespace: str | None = None, known: Iterable[str] | None = None
                       ) -> Scenario:
    """Validate a parsed parameter file (a dict as ``yaml.safe_load`` gives it).

    Parameters
    ----------
    data : Any
        The parsed file; ``None`` means all defaults (a node given no parameter).
    overrides : iterable of str or (str, str)
        ``section.name=value`` items applied after the file (see :func:`load_scenario`).
    where : str
        Origin of the file's values in messages (the file path, a node name).
    namespace : str, optional
        Keep only node keys without a namespace or in this namespace (e.g. ``"rins"``);
        None keeps every key.
    known : iterable of str, optional
        Sections whose values are the run's (a node's own and fetched ones); the rules
        between parameters are checked only where all their sections are known. None: all.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        For any invalid content.
    """
    origins: dict[str, str] = {}
    raw = _raw_from_data(data, where, namespace, origins)
    return _finish(raw, overrides, origins, known)


def scenario_from_sections(raw: Mapping[str, Mapping[str, Any]], where: str,
                           known: Iterable[str] | None = None) -> Scenario:
    """Validate values already grouped by section (a node's parameters) into a Scenario.

    Parameters
    ----------
    raw : mapping
        ``section -> {name: value}``; missing sections and names hold the defaults.
    where : str
        Origin of every value in messages (the node's name).
    known : iterable of str, optional
        See :func:`scenario_from_dict`.

    Raises
    ------
    ConfigError
    """
    origins = {f"{s}.{n}": where for s, values in raw.items() for n in values}
    return _finish({s: dict(raw.get(s, {})) for s in SECTIONS}, (), origins, known)


def _finish(raw: dict[str, dict[str, Any]], overrides: Iterable[Override],
            origins: dict[str, str], known: Iterable[str] | None = None) -> Scenario:
    _apply_overrides(raw, overrides, origins)
    return _build(raw, origins, known)


Override = str | tuple[str, str]
"""A ``section.name=value`` item, or ``(item, origin)`` where ``origin`` says where it came
from in messages (``"--duration 5"``); a bare item's origin is ``--set <item>``."""


def override_item(o: Override) -> str:
    """The ``section.name=value`` text of an override."""
    return o[0] if isinstance(o, tuple) else o


def _apply_overrides(raw: dict[str, dict[str, Any]], overrides: Iterable[Override],
                     origins: dict[str, str] | None = None) -> None:
    for o in overrides:
        item, origin = o if isinstance(o, tuple) else (o, f"--set {o}")
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ConfigError(f"{origin}: expected section.name=value")
        if "." in key:
            section, _, name = key.partition(".")
            if section == "/**":
                section = "shared"
        else:
            found = [p for p in PARAMS if p.name == key]
            if len(found) != 1:
                raise ConfigError(f"{origin}: "
                                  + (_unknown_msg("shared", key) if not found else
                                     "ambiguous name; write section.name"))
            section, name = found[0].section, key
        value = _yaml_load(text, origin, at_line=False)
        try:
            validate_value(param(section, name), value)
        except ConfigError as exc:
            raise ConfigError(f"{origin}: {exc}") from None
        raw.setdefault(section, {})[name] = value
        if origins is not None:
            origins[f"{section}.{name}"] = origin


EMPTY_FILE_HINT = (
    "a scenario file is a ROS 2 parameter file whose node keys ('/**' for the shared values "
    "such as duration_s, '/**/turntable', '/**/imu', '/**/nav') hold ros__parameters with "
    "the values that differ from the defaults, e.g. config/default.yaml")
"""What a scenario file needs (the refusal of an empty file says it)."""


def load_scenario(path: str | Path | Sequence[str | Path] | None = None,
                  overrides: Sequence[Override] = (), namespace: str | None = None
                  ) -> Scenario:
    """Load and validate a scenario file (or several, merged in order).

    Parameters
    ----------
    path : str, Path or sequence of them, optional
        ROS 2 parameter file(s); later files override earlier ones key by key, like
        repeated ``--params-file`` arguments (e.g. a scenario followed by an IMU preset).
        None loads the defaults.
    overrides : sequence of str or (str, str)
        ``section.name=value`` items (``shared`` for ``/**`` values; a bare ``name`` is
        accepted when unique), applied after the files, values in YAML syntax
        (``imu.gyro_bias_dph=[30.0, 30.0, 30.0]``); an item may come with its origin for
        messages, ``("shared.duration_s=5.0", "--duration 5")`` (default ``--set <item>``).
    namespace : str, optional
        See :func:`scenario_from_dict`.

    Returns
    -------
    Scenario
        With :attr:`Scenario.origins` saying where each given value came from.

    Raises
    ------
    ConfigError
        If a file cannot be read, is not UTF-8 YAML, sets no parameter at all (an empty
        file), or the result is an invalid scenario; the message starts with where the value
        came from (``file:line``, ``--set ...``) and names the key and what is allowed.
    """
    if path is None:
        paths: list[Path] = []
    elif isinstance(path, (str, Path)):
        paths = [Path(path)]
    else:
        paths = [Path(p) for p in path]
    raw: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    origins: dict[str, str] = {}
    for p in paths:
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise ConfigError(f"{p}: cannot read scenario file: {exc.strerror or exc}"
                              ) from None
        for section, values in _raw_of_text(decode_text(data, str(p)), str(p), namespace,
                                            origins).items():
            raw[section].update(values)
    return _finish(raw, overrides, origins)


def _raw_of_text(text: str, where: str, namespace: str | None,
                 origins: dict[str, str]) -> dict[str, dict[str, Any]]:
    """The values of one parameter file's text, by section (origins noted as ``where:line``)."""
    doc = _yaml_load(text, where)
    part = _raw_from_data(doc, where, namespace, origins, _value_lines(text))
    if _n_given(doc) == 0:
        raise ConfigError(f"{where}: the file sets no parameter; {EMPTY_FILE_HINT}")
    return part


def scenario_from_text(text: str, where: str, overrides: Sequence[Any] = (),
                       namespace: str | None = None) -> Scenario:
    """:func:`load_scenario` of a parameter file's text (e.g. the scenario stored in a bag).

    ``where`` names the text in messages (``BAG (stored scenario)``).
    """
    origins: dict[str, str] = {}
    raw: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    for section, values in _raw_of_text(text, where, namespace, origins).items():
        raw[section].update(values)
    return _finish(raw, overrides, origins)


# --- warnings ---------------------------------------------------------------------------

IMU_ERROR_PARAMS: tuple[str, ...] = (
    "gyro_bias_dph", "accel_bias_mps2", "gyro_scale_factor_ppm", "accel_scale_factor_ppm",
    "gyro_misalignment_ppm", "accel_misalignment_ppm", "gyro_arw_dpsh", "accel_vrw_mpsph",
    "gyro_bias_instability_dph", "accel_bias_instability_mps2", "gyro_rrw_dphpsh",
    "accel_rrw_mps2psh", "gyro_bias_sigma_dph", "accel_bias_sigma_mps2",
    "gyro_scale_factor_sigma_ppm", "accel_scale_factor_sigma_ppm",
    "gyro_misalignment_sigma_ppm", "accel_misalignment_sigma_ppm")
"""The ``imu`` parameters that are sensor errors (an IMU with all of them zero is ideal):
the nominal errors, the noises, the rate random walks and the population's spreads (a
campaign's units, and the one unit ``rins sim`` draws from them)."""


def ideal_imu(scenario: Scenario) -> bool:
    """True when every sensor error and noise of the IMU is zero."""
    imu = scenario.imu
    return not any(any(x != 0.0 for x in v) if isinstance(v, tuple) else v != 0.0
                   for v in (getattr(imu, n) for n in IMU_ERROR_PARAMS))


def scenario_warnings(scenario: Scenario) -> list[str]:
    """One-line warnings about a valid scenario that is probably not what was meant.

    An IMU without any error is a legitimate scenario (it checks the mechanization: the
    errors are then its numerical error alone, 1e-12 rad), so it is not refused; but a file
    that forgot its ``/**/imu`` section gives the same run, so the verbs say it.
    """
    out = []
    if ideal_imu(scenario):
        out.append("every IMU error is zero (no bias, scale factor, misalignment or noise "
                   "in imu.*): the errors shown are the navigation's numerical error alone; "
                   "set imu.* errors or add an IMU file such as config/presets/"
                   "adis16465_1.yaml")
    return out


# --- writing -------------------------------------------------------------------------

def format_value(v: Any) -> str:
    """YAML text of a value that rcl and PyYAML both read back with the same type.

    Floats always carry a decimal point (``30.0``, ``1.0e-05``); arrays in flow style.
    """
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        r = repr(v)
        if "e" in r or "E" in r:
            mant, _, exp = r.lower().partition("e")
            if "." not in mant:
                mant += ".0"
            sign = exp[0] if exp[0] in "+-" else "+"
            r = f"{mant}e{sign}{exp.lstrip('+-')}"
        elif "." not in r:
            r += ".0"
        return r
    if isinstance(v, int):
        return str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if isinstance(v, str):
        return v if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", v) and v not in (
            "true", "false", "yes", "no", "on", "off", "null", "True", "False") else repr(v)
    raise TypeError(f"cannot format {v!r}")  # pragma: no cover


SECTION_KEYS: dict[str, str] = {
    "shared": "/**", "turntable": "/**/turntable", "imu": "/**/imu", "nav": "/**/nav",
}
"""Top-level key written for each section."""


def params_file(entries: Iterable[tuple[str, Mapping[str, Any]]], header: str = "") -> str:
    """The text of a ROS 2 parameter file: the one writer of rins's YAML.

    Parameters
    ----------
    entries : iterable of (str, mapping)
        ``(node key, {name: value})`` in file order, e.g. ``("/**", {...})``,
        ``("/rins/nav", {...})``; values written by :func:`format_value` (floats as floats,
        so rcl and the loader type them alike).
    header : str
        Comment lines to put first (without ``#``).

    Returns
    -------
    str
    """
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    for key, values in entries:
        lines += [f"{key}:", "  ros__parameters:"]
        lines += [f"    {name}: {format_value(value)}" for name, value in values.items()]
    return "\n".join(lines) + "\n"


def scenario_to_yaml(scenario: Scenario, header: str = "") -> str:
    """A complete parameter file (every parameter) that loads back to ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    header : str
        Comment lines to put first (without ``#``).

    Returns
    -------
    str
    """
    return params_file(((SECTION_KEYS[s], scenario.values(s)) for s in SECTIONS), header)
