"""Rotations between frames: DCMs, rotation vectors, quaternions and ZYX Euler angles.

Conventions (see docs/architecture.md):

- ``C_ab`` is the direction-cosine matrix taking frame-b coordinates to frame-a coordinates,
  ``x_a = C_ab @ x_b``; it is the paper's ``[T]^{AB}``.
- ``rot_x(angle)`` is the paper's eq. (12): the DCM ``C_bs`` of a sensor frame that has turned
  by ``angle`` about the shared x-axis relative to the body.
- Quaternions are Hamilton, scalar first, ``[w, x, y, z]``; ``quat_to_dcm(q_ab)`` gives ``C_ab``.
- Euler angles are roll, pitch, yaw (ZYX, aerospace): ``C_nb = R_z(yaw) R_y(pitch) R_x(roll)``.

Every function accepts a single item or a stack with the stack axis first
(``(3,)`` or ``(n, 3)``; ``(3, 3)`` or ``(n, 3, 3)``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

AXIS_INDEX: dict[str, int] = {"x": 0, "y": 1, "z": 2}
"""Index of a named sensor axis."""


def axis_unit(axis: str) -> FloatArray:
    """Unit vector of a named axis.

    Parameters
    ----------
    axis : {"x", "y", "z"}

    Returns
    -------
    ndarray, shape (3,)
    """
    e = np.zeros(3)
    e[AXIS_INDEX[axis]] = 1.0
    return e


def skew(v: ArrayLike) -> FloatArray:
    """Cross-product matrix: ``skew(a) @ b == cross(a, b)``.

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def _elementary(angle: ArrayLike, i: int) -> FloatArray:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    j, k = (i + 1) % 3, (i + 2) % 3
    out = np.zeros(a.shape + (3, 3))
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def rot_x(angle: ArrayLike) -> FloatArray:
    """DCM of a frame turned by ``angle`` [rad] about x, shape ``angle.shape + (3, 3)``."""
    return _elementary(angle, 0)


def rot_y(angle: ArrayLike) -> FloatArray:
    """DCM of a frame turned by ``angle`` [rad] about y, shape ``angle.shape + (3, 3)``."""
    return _elementary(angle, 1)


def rot_z(angle: ArrayLike) -> FloatArray:
    """DCM of a frame turned by ``angle`` [rad] about z, shape ``angle.shape + (3, 3)``."""
    return _elementary(angle, 2)


def rot_axis(axis: str, angle: ArrayLike) -> FloatArray:
    """DCM of a frame turned by ``angle`` [rad] about the named axis ``"x"|"y"|"z"``."""
    return _elementary(angle, AXIS_INDEX[axis])


def rotvec_to_dcm(phi: ArrayLike) -> FloatArray:
    """Rodrigues' formula: DCM of a rotation by the rotation vector ``phi`` [rad].

    Parameters
    ----------
    phi : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``I + sin(|phi|)/|phi| [phi x] + (1 - cos|phi|)/|phi|^2 [phi x]^2``, with series
        coefficients below 1e-4 rad.
    """
    phi = np.asarray(phi, dtype=float)
    th2 = np.sum(phi * phi, axis=-1)
    th = np.sqrt(th2)
    small = th < 1e-4
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th2 / 6.0 + th2 * th2 / 120.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - th2 / 24.0 + th2 * th2 / 720.0, (1.0 - np.cos(safe)) / safe**2)
    k = skew(phi)
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + a[..., None, None] * k + b[..., None, None] * (k @ k)


def dcm_to_rotvec(C: ArrayLike) -> FloatArray:
    """Rotation vector [rad] of a DCM, the inverse of :func:`rotvec_to_dcm`.

    Parameters
    ----------
    C : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 3)
        Angle in [0, pi], computed through the quaternion for accuracy at all angles.
    """
    q = dcm_to_quat(C)
    w = q[..., 0]
    v = q[..., 1:]
    sign = np.where(w < 0.0, -1.0, 1.0)
    w = w * sign
    v = v * sign[..., None]
    vn = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(vn, w)
    small = vn < 1e-12
    scale = np.where(small, 2.0 / np.where(w == 0.0, 1.0, w), angle / np.where(small, 1.0, vn))
    return v * scale[..., None]


def dcm_to_quat(C: ArrayLike) -> FloatArray:
    """Quaternion ``[w, x, y, z]`` (w >= 0) of a DCM, Shepperd's method, vectorized.

    Parameters
    ----------
    C : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 4)
    """
    C = np.asarray(C, dtype=float)
    m = C.reshape(-1, 3, 3)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    choice = np.argmax(np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1), axis=1)
    q = np.empty((m.shape[0], 4))
    d21 = m[:, 2, 1] - m[:, 1, 2]
    d02 = m[:, 0, 2] - m[:, 2, 0]
    d10 = m[:, 1, 0] - m[:, 0, 1]
    s01 = m[:, 0, 1] + m[:, 1, 0]
    s02 = m[:, 0, 2] + m[:, 2, 0]
    s12 = m[:, 1, 2] + m[:, 2, 1]
    cases = (
        (1.0 + tr, (None, d21, d02, d10)),
        (1.0 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2], (d21, None, s01, s02)),
        (1.0 + m[:, 1, 1] - m[:, 0, 0] - m[:, 2, 2], (d02, s01, None, s12)),
        (1.0 + m[:, 2, 2] - m[:, 0, 0] - m[:, 1, 1], (d10, s02, s12, None)),
    )
    for c, (radicand, parts) in enumerate(cases):
        sel = choice == c
        if not np.any(sel):
            continue
        s = 2.0 * np.sqrt(radicand[sel])
        for j, part in enumerate(parts):
            q[sel, j] = 0.25 * s if part is None else part[sel] / s
    q[q[:, 0] < 0.0] *= -1.0
    return q.reshape(C.shape[:-2] + (4,))


def quat_to_dcm(q: ArrayLike) -> FloatArray:
    """DCM ``C_ab`` of a unit quaternion ``q_ab = [w, x, y, z]``.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def euler_to_dcm(roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> FloatArray:
    """``C_nb = R_z(yaw) R_y(pitch) R_x(roll)`` from ZYX Euler angles [rad]."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def dcm_to_euler(C_nb: ArrayLike) -> FloatArray:
    """ZYX Euler angles ``[roll, pitch, yaw]`` [rad] of ``C_nb``, shape ``(..., 3)``.

    Pitch is in [-pi/2, pi/2], roll and yaw in (-pi, pi].
    """
    C = np.asarray(C_nb, dtype=float)
    roll = np.arctan2(C[..., 2, 1], C[..., 2, 2])
    pitch = -np.arcsin(np.clip(C[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(C[..., 1, 0], C[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def small_angle_error(C_true: ArrayLike, C_est: ArrayLike) -> FloatArray:
    """Attitude error of an estimate, as a rotation vector in the reference frame.

    ``C_est = exp([psi x]) C_true``: ``psi`` [rad] is the rotation, about the reference (N) axes,
    that carries the true frame onto the estimated one. A gyro that over-reads by ``d`` about
    an axis aligned with N gives ``psi_N = +d t``, the sign of the paper's
    ``int [delta omega]^N dt``.

    Parameters
    ----------
    C_true, C_est : array_like, shape (..., 3, 3)
        DCMs ``C_nx`` (frame x to N) of the truth and of the estimate.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    C_true = np.asarray(C_true, dtype=float)
    C_est = np.asarray(C_est, dtype=float)
    return dcm_to_rotvec(C_est @ np.swapaxes(C_true, -1, -2))


AXES_NAMES: dict[str, str] = {"frd": "x,y,z", "flu": "x,-y,-z", "rfu": "y,x,-z"}
"""Named IMU axes (``nav.imu_axes``) and their signed permutations: ``frd`` the sensor frame
S itself (forward, right, down), ``flu`` REP 103 (forward, left, up: most ROS drivers),
``rfu`` right, forward, up."""


def axes_map(spec: str) -> tuple[tuple[int, int, int], tuple[float, float, float]]:
    """How a device's x, y, z map onto the sensor frame S (``nav.imu_axes``).

    Parameters
    ----------
    spec : str
        A name of :data:`AXES_NAMES`, or a signed permutation ``"a,b,c"``: the device
        component (``x``, ``y``, ``z``, each optionally ``-``) that is S's x, y and z, e.g.
        ``y,x,-z`` (S forward = device y, S right = device x, S down = minus device z).

    Returns
    -------
    perm : tuple of int
        ``v_s[i] = sign[i] * v_device[perm[i]]``.
    sign : tuple of float
        ``+1.0`` or ``-1.0`` each.

    Raises
    ------
    ValueError
        For anything else, naming what is allowed; a map with determinant -1 (a mirror:
        both frames are right-handed, so the map is a rotation) included.
    """
    text = str(spec).strip().lower()
    perm_text = AXES_NAMES.get(text, text)
    parts = [p.strip() for p in perm_text.split(",")]
    allowed = (f"{', '.join(AXES_NAMES)} or a signed permutation of the device axes such as "
               "'y,x,-z' (S's x, y, z in turn)")
    if len(parts) != 3 or not all(p.lstrip("+-") in AXIS_INDEX and len(p.lstrip("+-")) == 1
                                  and len(p) - len(p.lstrip("+-")) <= 1 for p in parts):
        raise ValueError(f"{spec!r} is not an axes map; allowed: {allowed}")
    perm = tuple(AXIS_INDEX[p.lstrip("+-")] for p in parts)
    if sorted(perm) != [0, 1, 2]:
        raise ValueError(f"{spec!r} uses a device axis twice; allowed: {allowed}")
    sign = tuple(-1.0 if p.startswith("-") else 1.0 for p in parts)
    M = np.zeros((3, 3))
    for i in range(3):
        M[i, perm[i]] = sign[i]
    if np.linalg.det(M) < 0.0:
        raise ValueError(f"{spec!r} is a mirror image (determinant -1): the device's axes and "
                         "S are both right-handed, so the map is a rotation; flip the sign "
                         "of one more axis (e.g. 'x,-y,-z' for an FLU device)")
    return perm, sign  # type: ignore[return-value]


def axes_matrix(spec: str) -> FloatArray:
    """``C_sd`` of :func:`axes_map`: ``v_s = C_sd @ v_device``, a signed permutation matrix."""
    perm, sign = axes_map(spec)
    M = np.zeros((3, 3))
    for i in range(3):
        M[i, perm[i]] = sign[i]
    return M
