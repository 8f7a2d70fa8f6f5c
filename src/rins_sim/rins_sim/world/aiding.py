"""Simulated aiding sources of the navigation filter: position fixes and body velocity.

Both are the truth plus white Gaussian noise, taken at the filter's update epochs
``t_e = e / rate`` (time since the scenario start). The noise of epoch ``e`` comes from a
generator seeded with ``(*seed, stream, e // BLOCK)``, so a value depends on its epoch only:
a run in chunks, a live node and an offline run see the same numbers (the scheme of
:mod:`rins_sim.world.height_sensor`).

* :class:`FixSensor`: a GNSS-like position fix, north/east/down noise of ``sigma_m`` each,
  reported as latitude, longitude and height.
* :class:`VelocitySensor`: a DVL/odometer-like velocity in the body frame (forward, right,
  down), noise ``sigma_mps`` on each axis.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rins_sim.world import earth

FloatArray = NDArray[np.float64]

BLOCK = 1024
"""Epochs per noise block (values do not depend on it)."""

_FIX_STREAM = 0x6678  # "fx"
_VEL_STREAM = 0x766C  # "vl"


def seed_key(seed: int, run: int = -1) -> tuple[int, ...]:
    """Seed key of a run's aiding noise.

    ``(seed,)`` alone, ``(seed, run)`` in a campaign (``imu.run >= 0``), so every run of a
    campaign has its own realization.
    """
    return (int(seed),) if run < 0 else (int(seed), 0x7275, int(run))


@dataclass(eq=False)
class _Noise:
    """Standard normal triples indexed by epoch, from blocks of a seeded generator."""

    seed: tuple[int, ...]
    stream: int
    _cache: dict[int, FloatArray] = field(default_factory=dict, repr=False)

    def at(self, e: int) -> FloatArray:
        b = e // BLOCK
        if b not in self._cache:
            if len(self._cache) > 4:
                self._cache.clear()
            rng = np.random.default_rng([*self.seed, self.stream, b])
            self._cache[b] = rng.standard_normal((BLOCK, 3))
        return self._cache[b][e - b * BLOCK]


@dataclass(eq=False)
class FixSensor:
    """Noisy position fixes of the true trajectory.

    Attributes
    ----------
    position_true : callable
        ``position_true(t_rel_s) -> (lat_rad, lon_rad, h_m)`` of one time [s].
    sigma_m : float
        Noise standard deviation on north, east and down [m], >= 0.
    seed : tuple of int
        The noise's seed key (:func:`seed_key`).
    """

    position_true: Callable[[float], tuple[float, float, float]]
    sigma_m: float
    seed: tuple[int, ...] = (0,)
    _noise: _Noise = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._noise = _Noise(self.seed, _FIX_STREAM)

    def at(self, e: int, t_rel_s: float) -> tuple[float, float, float]:
        """The fix of epoch ``e`` taken at ``t_rel_s``: ``(lat_rad, lon_rad, h_m)``."""
        lat, lon, h = self.position_true(t_rel_s)
        if self.sigma_m == 0.0:
            return lat, lon, h
        lat2, lon2, h2 = earth.offset_position(lat, lon, h, self.sigma_m * self._noise.at(e))
        return float(lat2), float(lon2), float(h2)


@dataclass(eq=False)
class VelocitySensor:
    """Noisy body-frame velocity (a DVL or an odometer).

    Attributes
    ----------
    velocity_true : callable
        ``velocity_true(t_rel_s) -> v_b`` [m/s], shape (3,): velocity relative to the Earth
        in body axes (forward, right, down).
    sigma_mps : float
        Noise standard deviation on each axis [m/s], >= 0.
    seed : tuple of int
        The noise's seed key (:func:`seed_key`).
    """

    velocity_true: Callable[[float], FloatArray]
    sigma_mps: float
    seed: tuple[int, ...] = (0,)
    _noise: _Noise = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._noise = _Noise(self.seed, _VEL_STREAM)

    def at(self, e: int, t_rel_s: float) -> FloatArray:
        """The body velocity of epoch ``e`` taken at ``t_rel_s`` [m/s], shape (3,)."""
        v_b = np.asarray(self.velocity_true(t_rel_s), dtype=float).reshape(3)
        return v_b + self.sigma_mps * self._noise.at(e)
