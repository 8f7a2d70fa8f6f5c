"""What the streaming navigator does to its inputs before it buffers them: real devices.

Three things a real IMU and turntable need, each in one place, used by
:class:`rins_nav.core.stream.StreamNavigator` whatever feeds it (the node, a bag, ``rins
sim``):

* :class:`ImuFrame`: the device's axes and mounting (``nav.imu_axes``,
  ``nav.imu_mounting_rpy_deg``). A sample of the message frame D is taken into the sensor
  frame S (the frame the table turns, equal to the body frame B at zero table angles) as
  ``v_s = C_si P v_d``: ``P`` the signed permutation of the axes
  (:func:`rins_sim.world.frames.axes_map`, exact: a sign and an index), ``C_si`` the
  mounting rotation (ZYX roll, pitch, yaw of the IMU in B).
* :class:`JointMap`: the table's angles from ``sensor_msgs/JointState`` (``nav.encoder_source:
  joint_states``), the joints picked by name, rates from the velocities, or from the
  positions when the message has none.
* :class:`StartCheck`: a plausibility check of the first second of samples (the specific
  force of a vehicle at rest or moving gently points up, with the norm of gravity): an FLU
  stream read as FRD, or samples in g or deg/s, are named at once instead of ending kilometres
  off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rins_nav.core.mechanization import c_bs_from_encoder
from rins_sim.world import frames

FloatArray = NDArray[np.float64]

START_WINDOW_S = 1.0
"""Samples of the start-up plausibility check: the first second [s]."""
START_TILT_MAX_DEG = 60.0
"""Largest angle of the mean specific force from the body's up axis before a warning [deg]."""
START_NORM_RANGE = (0.8, 1.2)
"""Range of the mean specific force's norm, in units of standard gravity, without warning."""
G0_MPS2 = 9.80665
"""Standard gravity [m/s^2]."""


class ImuFrame:
    """Device axes and mounting: message-frame samples to the sensor frame S.

    Parameters
    ----------
    axes : str
        ``nav.imu_axes`` (:func:`rins_sim.world.frames.axes_map`).
    mounting_rpy_deg : sequence of float, shape (3,)
        ``nav.imu_mounting_rpy_deg``: roll, pitch, yaw of the IMU in B [deg].

    Attributes
    ----------
    identity : bool
        Nothing to do (``frd``, no mounting rotation): samples pass unchanged, bit for bit.
    C_sd : ndarray, shape (3, 3)
        The whole map, ``v_s = C_sd v_d``.
    """

    def __init__(self, axes: str = "frd", mounting_rpy_deg: Sequence[float] = (0.0, 0.0, 0.0)
                 ) -> None:
        perm, sign = frames.axes_map(axes)
        self.axes = axes
        self._perm = list(perm)
        self._sign = np.array(sign)
        self._permuted = perm != (0, 1, 2) or any(s < 0.0 for s in sign)
        r, p, y = (math.radians(float(a)) for a in mounting_rpy_deg)
        self._C = frames.euler_to_dcm(r, p, y) if any(mounting_rpy_deg) else None
        self.identity = not self._permuted and self._C is None
        self.C_sd = (np.eye(3) if self._C is None else self._C) @ frames.axes_matrix(axes)

    def _apply(self, v: FloatArray) -> FloatArray:
        """``(..., 3)`` device vectors to S (elementwise sums: one sample or many, same bits)."""
        if self._permuted:
            v = v[..., self._perm] * self._sign
        C = self._C
        if C is not None:
            x, y, z = v[..., 0], v[..., 1], v[..., 2]
            v = np.stack([C[0, 0] * x + C[0, 1] * y + C[0, 2] * z,
                          C[1, 0] * x + C[1, 1] * y + C[1, 2] * z,
                          C[2, 0] * x + C[2, 1] * y + C[2, 2] * z], axis=-1)
        return v

    def sample(self, omega_d: Sequence[float], f_d: Sequence[float]
               ) -> tuple[Sequence[float], Sequence[float]]:
        """One sample (rate [rad/s], specific force [m/s^2]) in S."""
        if self.identity:
            return omega_d, f_d
        return (self._apply(np.asarray(omega_d, dtype=float)).tolist(),
                self._apply(np.asarray(f_d, dtype=float)).tolist())

    def block(self, omega_d: FloatArray, f_d: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Many samples, shape (n, 3) each, in S."""
        if self.identity:
            return omega_d, f_d
        return self._apply(omega_d), self._apply(f_d)


class JointMap:
    """Table angles and rates from ``sensor_msgs/JointState`` messages.

    Parameters
    ----------
    joint_names : sequence of str
        The table's joints, outer to inner (``nav.table_joint_names``).

    Notes
    -----
    The joints are found by name in each message (a ``joint_state_broadcaster`` publishes
    every joint of the robot, in its own order). ``velocity`` is used when the message has
    one per name; otherwise each joint's rate is the difference of its position from the
    previous message's over the stamp difference (0 for the first message).
    """

    def __init__(self, joint_names: Sequence[str]) -> None:
        self.names = tuple(joint_names)
        self._prev: tuple[int, list[float]] | None = None

    def reading(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                velocities: Sequence[float]
                ) -> tuple[list[float], list[float]] | tuple[str, str]:
        """``(angles_rad, rates_rps)`` of the table joints, or a refusal ``(kind, detail)``."""
        names = list(names)
        if len(positions) != len(names) or (len(velocities) and len(velocities) != len(names)):
            return ("wrong_axes", f"joint_states stamped {stamp_ns} ns: {len(names)} names, "
                    f"{len(positions)} positions, {len(velocities)} velocities")
        try:
            idx = [names.index(j) for j in self.names]
        except ValueError:
            missing = [j for j in self.names if j not in names]
            return ("wrong_axes", f"joint_states without joint {missing[0]!r} (it has "
                    f"{', '.join(names) or 'no joints'}); nav.table_joint_names = "
                    f"{','.join(self.names)!r}")
        angles = [float(positions[i]) for i in idx]
        if len(velocities):
            rates = [float(velocities[i]) for i in idx]
        elif self._prev is not None and stamp_ns > self._prev[0]:
            dt = (stamp_ns - self._prev[0]) * 1e-9
            rates = [(a - b) / dt for a, b in zip(angles, self._prev[1], strict=True)]
        else:
            rates = [0.0] * len(angles)
        self._prev = (int(stamp_ns), angles)
        return angles, rates


class StartCheck:
    """The start-up check: is the first second what an IMU in these axes would measure.

    The mean specific force over the first :data:`START_WINDOW_S`, taken into the body frame
    with the table angles (a RINS), must point within :data:`START_TILT_MAX_DEG` of the
    body's up axis (``-z`` of FRD) and have a norm within :data:`START_NORM_RANGE` of
    gravity. An FLU stream read as FRD measures gravity "up" (the specific force points
    down, 180 deg from up); samples in g have a norm near 1.

    Attributes
    ----------
    note : str
        Empty until decided and when plausible; otherwise a one-line warning naming
        ``nav.imu_axes``.
    done : bool
    """

    def __init__(self, axes: str, table_axes: FloatArray) -> None:
        self.axes = axes
        self.table_axes = table_axes
        self.note = ""
        self.done = False
        self._sum = np.zeros(3)
        self._n = 0
        self._t_end = 0.0

    def add(self, t_s: FloatArray, f_s: FloatArray, angles_rad: FloatArray | None) -> None:
        """Samples at times ``t_s`` since the start [s], specific force in S, table angles."""
        if self.done or t_s.shape[0] == 0:
            return
        inside = int(np.searchsorted(t_s, START_WINDOW_S + 1e-9, side="right"))
        if inside:
            f = f_s[:inside]
            if angles_rad is not None and self.table_axes.shape[0]:
                C = c_bs_from_encoder(self.table_axes, angles_rad[:inside])
                f = np.einsum("nij,nj->ni", C, f)
            self._sum += f.sum(axis=0)
            self._n += inside
            self._t_end = float(t_s[inside - 1])
        if inside < t_s.shape[0]:
            self.finish()

    def finish(self) -> None:
        """Decide on the samples seen (the stream ended within the window, or passed it)."""
        if self.done:
            return
        self.done = True
        if self._n == 0:
            return
        f = self._sum / self._n
        norm = float(np.linalg.norm(f))
        what = (f"the mean specific force of the first {self._t_end:.3g} s "
                f"({self._n} samples) is [{f[0]:.3g}, {f[1]:.3g}, {f[2]:.3g}] m/s^2 in the "
                f"body frame (FRD)")
        lo, hi = START_NORM_RANGE
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, -f[2] / norm)))) if norm > 0 else 180.0
        if tilt > START_TILT_MAX_DEG:
            hint = (" (gravity appears to point up: a REP 103 FLU driver read as FRD?)"
                    if tilt > 120.0 else "")
            self.note = (f"nav.imu_axes = {self.axes!r}: {what}, {tilt:.0f} deg from the "
                         f"body's up axis{hint}; set nav.imu_axes to the driver's axes (frd, "
                         "flu, rfu or e.g. 'y,x,-z') and nav.imu_mounting_rpy_deg to its "
                         "mounting")
        elif not lo * G0_MPS2 <= norm <= hi * G0_MPS2:
            self.note = (f"nav.imu_axes = {self.axes!r}: {what}, norm {norm:.4g} m/s^2, far "
                         f"from gravity ({G0_MPS2:g} m/s^2): are the samples in m/s^2 and "
                         "rad/s (sensor_msgs/Imu units), the axes and the vehicle at rest?")
