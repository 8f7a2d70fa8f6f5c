"""Body trajectory from a file (``trajectory: file``): a CSV of positions and attitudes.

File format (docs/long-endurance.md): UTF-8 text, lines starting with ``#`` are comments, the
first other line is the header, exactly::

    t_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg

then one sample per line: time [s] (any origin; the scenario starts at the first sample),
geodetic latitude and longitude [deg] (WGS-84), ellipsoidal height [m], and the ZYX Euler
angles of the body (FRD) relative to NED [deg] (``C_nb = R_z(yaw) R_y(pitch) R_x(roll)``).
Times increase strictly, at most :data:`MAX_GAP_S` apart (1 Hz or faster); yaw may wrap.

Interpolation: a natural cubic spline through each of latitude, longitude, height, roll,
pitch and the unwrapped yaw (twice continuously differentiable). The truth is the spline:
the velocity ``v_N = (R_N + h) dlat/dt``, ``v_E = (R_E + h) cos(lat) dlon/dt``,
``v_D = -dh/dt``, its derivative, the angular rate from the Euler rates
(:func:`rins_sim.world.body_motion.euler_dcm_and_rate`) and the specific force are computed
analytically from the spline's derivatives, so rate and specific force are consistent with
the positions and attitudes to machine precision. The knots are reported as breakpoints (the
third derivative steps there), so the IMU's interval means stay exact.

A file is refused, naming its line, for: a bad header, a line that is not seven numbers, NaN
or infinite values, a time that does not increase, a gap longer than :data:`MAX_GAP_S`,
latitude beyond +-89.9 deg or pitch beyond +-89 deg (Euler singularity), a step implying an
acceleration above :data:`MAX_ACCEL_MPS2` (finite differences of the positions) or an
angular rate above :data:`MAX_RATE_DPS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.errors import ConfigError
from rins_sim.world import earth, frames
from rins_sim.world.body_motion import BodyMotion, BodyState, euler_dcm_and_rate
from rins_sim.world.earth import EarthModel

FloatArray = NDArray[np.float64]

HEADER = "t_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg"
"""The header line of a trajectory CSV."""
MAX_GAP_S = 1.0
"""Largest step between samples [s] (1 Hz or faster)."""
MAX_ACCEL_MPS2 = 100.0
"""Largest acceleration implied by the positions (about 10 g) [m/s^2]."""
MAX_RATE_DPS = 300.0
"""Largest angular rate implied by the attitudes [deg/s] (a step of the wrapped yaw is taken
as the shorter way round, so at 1 Hz at most 180 deg/s can show)."""
MIN_SAMPLES = 4


@dataclass(frozen=True, eq=False)
class TrajectorySamples:
    """Samples of a trajectory file.

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Times since the first sample [s].
    lat_rad, lon_rad, h_m, roll_rad, pitch_rad, yaw_rad : ndarray, shape (n,)
        Position (WGS-84) and ZYX Euler angles (yaw unwrapped).
    lines : ndarray of int, shape (n,)
        Line number of each sample in the file (1-based).
    """

    t_s: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    roll_rad: FloatArray
    pitch_rad: FloatArray
    yaw_rad: FloatArray
    lines: NDArray[np.int64]


def read_trajectory_csv(path: str | Path) -> TrajectorySamples:
    """Read and check a trajectory CSV (module docstring).

    Raises
    ------
    ConfigError
        ``<path>:<line>: <what is wrong>`` for any refused content, or if unreadable.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read the trajectory file: "
                          f"{getattr(exc, 'strerror', None) or exc}") from None
    rows: list[list[float]] = []
    lines: list[int] = []
    header_seen = False
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if not header_seen:
            if line.replace(" ", "") != HEADER:
                raise ConfigError(f"{p}:{no}: expected the header {HEADER!r}, got {line!r}")
            header_seen = True
            continue
        parts = line.split(",")
        if len(parts) != 7:
            raise ConfigError(f"{p}:{no}: expected 7 comma-separated numbers ({HEADER}), got "
                              f"{len(parts)} fields")
        try:
            vals = [float(x) for x in parts]
        except ValueError:
            raise ConfigError(f"{p}:{no}: not a number in {line!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"{p}:{no}: NaN or infinite value in {line!r}")
        rows.append(vals)
        lines.append(no)
    if not header_seen:
        raise ConfigError(f"{p}: empty trajectory file (expected the header {HEADER!r})")
    if len(rows) < MIN_SAMPLES:
        raise ConfigError(f"{p}: {len(rows)} samples; a trajectory needs at least "
                          f"{MIN_SAMPLES}")
    a = np.array(rows)
    ln = np.array(lines, dtype=np.int64)
    return check_trajectory(str(p), a, ln)


def check_trajectory(source: str, a: FloatArray, ln: NDArray[np.int64]) -> TrajectorySamples:
    """Check trajectory samples (the module docstring's rules) and convert them.

    Parameters
    ----------
    source : str
        Where they come from, the prefix of every error (a file, or a bag and topic).
    a : ndarray, shape (n, 7)
        Columns of :data:`HEADER` (degrees, metres, seconds).
    ln : ndarray of int, shape (n,)
        Line (or message) number of each sample, named in errors.

    Raises
    ------
    ConfigError
        ``<source>:<line>: <what is wrong>``.
    """
    p = source
    t = a[:, 0]
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0.0))
    if bad.size:
        i = bad[0] + 1
        raise ConfigError(f"{p}:{ln[i]}: time {float(t[i])!r} s does not increase (previous "
                          f"sample {float(t[i - 1])!r} s)")
    bad = np.flatnonzero(dt > MAX_GAP_S * (1.0 + 1e-9))
    if bad.size:
        i = bad[0] + 1
        raise ConfigError(f"{p}:{ln[i]}: gap of {float(dt[i - 1])!r} s after the previous sample; "
                          f"the file must be sampled at 1 Hz or faster (steps <= {MAX_GAP_S} s)")
    for col, name, lim in ((1, "latitude", 89.9), (5, "pitch", 89.0)):
        bad = np.flatnonzero(np.abs(a[:, col]) > lim)
        if bad.size:
            i = bad[0]
            raise ConfigError(f"{p}:{ln[i]}: {name} {float(a[i, col])!r} deg is beyond "
                              f"+-{lim} deg")
    lat = np.deg2rad(a[:, 1])
    lon = np.deg2rad(a[:, 2])
    h = a[:, 3]
    roll, pitch = np.deg2rad(a[:, 4]), np.deg2rad(a[:, 5])
    yaw = np.unwrap(np.deg2rad(a[:, 6]))
    # angular rates of the steps
    for ang, name in ((roll, "roll"), (pitch, "pitch"), (yaw, "yaw")):
        rate = np.abs(np.diff(ang)) / dt
        bad = np.flatnonzero(rate > np.deg2rad(MAX_RATE_DPS))
        if bad.size:
            i = bad[0] + 1
            raise ConfigError(f"{p}:{ln[i]}: {name} step implies {np.rad2deg(rate[i - 1]):.4g} "
                              f"deg/s (at most {MAX_RATE_DPS} deg/s)")
    # accelerations from the positions in metres (second differences)
    R_n, R_e = earth.radii(lat)
    d = np.stack([np.diff(lat) * (R_n[:-1] + h[:-1]),
                  np.diff(lon) * (R_e[:-1] + h[:-1]) * np.cos(lat[:-1]), -np.diff(h)], axis=1)
    v = d / dt[:, None]
    acc = np.linalg.norm(np.diff(v, axis=0), axis=1) / (0.5 * (dt[1:] + dt[:-1]))
    if acc.size and np.max(acc) > MAX_ACCEL_MPS2:
        rev = acc[::-1]
        j = acc.size - 1 - int(np.argmax(rev))  # the latest of equal maxima: the jump's line
        i = j + 1
        raise ConfigError(f"{p}:{ln[i]}: position step implies an acceleration of "
                          f"{acc[j]:.4g} m/s^2 (at most {MAX_ACCEL_MPS2} m/s^2)")
    return TrajectorySamples(t - t[0], lat, lon, h, roll, pitch, yaw, ln)


def write_trajectory_csv(path: str | Path, t_s: ArrayLike, state: BodyState) -> Path:
    """Write a trajectory CSV from body states (floats by ``repr``, round-trip exact).

    Parameters
    ----------
    path : str or Path
    t_s : array_like, shape (n,)
        Times [s].
    state : BodyState
        The states at ``t_s``.

    Returns
    -------
    Path
    """
    t = np.asarray(t_s, dtype=float)
    rpy_deg = np.rad2deg(frames.dcm_to_euler(state.C_nb))
    cols = np.column_stack([t, np.rad2deg(state.lat_rad), np.rad2deg(state.lon_rad),
                            state.h_m, rpy_deg]) + 0.0
    out = Path(path)
    try:
        out.write_text(HEADER + "\n" + "\n".join(",".join(map(repr, r)) for r in cols.tolist())
                       + "\n", encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{out}: cannot write the trajectory file: {exc.strerror}") from None
    return out


@numba.njit(cache=True)
def _natural_spline_m(t: FloatArray, y: FloatArray) -> FloatArray:  # pragma: no cover
    """Second derivatives at the knots of natural cubic splines, columns of ``y`` (n, c)."""
    n, c = y.shape
    m = np.zeros((n, c))
    if n < 3:
        return m
    cp = np.zeros(n)
    dp = np.zeros((n, c))
    for i in range(1, n - 1):
        h0 = t[i] - t[i - 1]
        h1 = t[i + 1] - t[i]
        b = 2.0 * (h0 + h1)
        den = b - h0 * cp[i - 1]
        cp[i] = h1 / den
        for j in range(c):
            r = 6.0 * ((y[i + 1, j] - y[i, j]) / h1 - (y[i, j] - y[i - 1, j]) / h0)
            dp[i, j] = (r - h0 * dp[i - 1, j]) / den
    for i in range(n - 2, 0, -1):
        for j in range(c):
            m[i, j] = dp[i, j] - cp[i] * m[i + 1, j]
    return m


@dataclass(eq=False)
class FileTrajectory(BodyMotion):
    """Body motion interpolated from :class:`TrajectorySamples` (module docstring).

    Attributes
    ----------
    samples : TrajectorySamples
    earth_model : EarthModel
    """

    samples: TrajectorySamples
    earth_model: EarthModel = field(default_factory=EarthModel)

    def __post_init__(self) -> None:
        s = self.samples
        self._t = s.t_s
        self._y = np.stack([s.lat_rad, s.lon_rad, s.h_m, s.roll_rad, s.pitch_rad, s.yaw_rad],
                           axis=1)
        self._m = _natural_spline_m(self._t, self._y)
        self.span_s = float(self._t[-1])

    def _eval(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Values, first and second derivatives of the six splines, (n, 6) each."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if t.size and (np.min(t) < 0.0 or np.max(t) > self.span_s * (1.0 + 1e-12)):
            raise ValueError(f"the trajectory file covers 0 .. {self.span_s} s only")
        i = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, self._t.size - 2)
        h = (self._t[i + 1] - self._t[i])[:, None]
        u = (t - self._t[i])[:, None]
        y0, y1 = self._y[i], self._y[i + 1]
        m0, m1 = self._m[i], self._m[i + 1]
        b = (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0
        k = (m1 - m0) / h
        val = y0 + u * (b + u * (0.5 * m0 + u * k / 6.0))
        d1 = b + u * (m0 + 0.5 * u * k)
        d2 = m0 + u * k
        return val, d1, d2

    def _all(self, t_s: ArrayLike) -> tuple[FloatArray, ...]:
        val, d1, d2 = self._eval(t_s)
        lat, h = val[:, 0], val[:, 2]
        R_n, R_e = earth.radii(lat)
        dR_n, dR_e = earth.radii_lat_derivatives(lat)
        cl, sl = np.cos(lat), np.sin(lat)
        dlat, dlon, dh = d1[:, 0], d1[:, 1], d1[:, 2]
        v_n = np.stack([(R_n + h) * dlat, (R_e + h) * cl * dlon, -dh], axis=1)
        a_n = np.stack([
            (dR_n * dlat + dh) * dlat + (R_n + h) * d2[:, 0],
            (dR_e * dlat + dh) * cl * dlon - (R_e + h) * sl * dlat * dlon
            + (R_e + h) * cl * d2[:, 1],
            -d2[:, 2]], axis=1)
        C, w_nb = euler_dcm_and_rate(val[:, 3], d1[:, 3], val[:, 4], d1[:, 4], val[:, 5],
                                     d1[:, 5])
        return val, v_n, a_n, C, w_nb

    def state(self, t_s: ArrayLike) -> BodyState:
        """Attitude, velocity and position at ``t_s`` (shape (n,)) [s since the start]."""
        val, v_n, _, C, _ = self._all(t_s)
        return BodyState(C_nb=C, v_n=v_n, lat_rad=val[:, 0], lon_rad=val[:, 1],
                         h_m=val[:, 2].copy())

    def kinematics(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``omega_ib_b`` [rad/s] and ``f_b`` [m/s^2] at ``t_s``, shape (n, 3) each."""
        val, v_n, a_n, C, w_nb = self._all(t_s)
        lat, h = val[:, 0], val[:, 2]
        w_ie = earth.omega_ie_n(lat, self.earth_model.omega_ie_rps)
        w_en = earth.omega_en_n(lat, h, v_n)
        f_n = a_n + np.cross(2.0 * w_ie + w_en, v_n) - earth.gravity_n(lat, h)
        omega = np.einsum("nji,nj->ni", C, w_ie + w_en) + w_nb
        return omega, np.einsum("nji,nj->ni", C, f_n)

    def breakpoints(self, t_a: float, t_b: float) -> FloatArray:
        """Knots strictly inside ``(t_a, t_b)`` (the third derivative steps there) [s]."""
        lo = np.searchsorted(self._t, t_a, side="right")
        hi = np.searchsorted(self._t, t_b, side="left")
        return self._t[lo:hi].copy()


def file_trajectory(path: str | Path, earth_model: EarthModel,
                    duration_s: float | None = None) -> FileTrajectory:
    """Read a trajectory CSV into a :class:`FileTrajectory`.

    Raises
    ------
    ConfigError
        For a refused file, or one shorter than ``duration_s``.
    """
    body = FileTrajectory(read_trajectory_csv(path), earth_model)
    if duration_s is not None and duration_s > body.span_s * (1.0 + 1e-12):
        raise ConfigError(f"shared.duration_s: {duration_s!r} s is longer than the trajectory "
                          f"file {path} ({body.span_s!r} s)")
    return body
