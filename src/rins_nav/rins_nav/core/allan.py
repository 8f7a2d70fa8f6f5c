"""Overlapping Allan deviation of IMU rate samples and the noise terms fitted to it.

For rate samples ``x_k`` at interval ``dt`` and the integral ``theta_j = dt sum_{k<=j} x_k``
(``theta_0 = 0``), the overlapping Allan variance at ``tau = m dt`` is (IEEE Std 952)::

    avar(tau) = sum_{j=0}^{M-2m} (theta_{j+2m} - 2 theta_{j+m} + theta_j)^2
                / (2 tau^2 (M - 2m + 1)),      M = n

Constant terms (bias, Earth rate, gravity) cancel. The model fitted to it is the
simulator's own noise (:mod:`rins_sim.world.imu_model`), so the values go straight into a
scenario::

    avar(tau) = N^2 / tau + GM(tau; sigma, T) + K^2 tau / 3

with ``N`` the white-noise density (angle / velocity random walk), ``GM`` the Allan variance
of a first-order Gauss-Markov bias of standard deviation ``sigma`` and correlation time
``T`` (:func:`gauss_markov_avar`; its peak is about ``0.62 sigma`` at ``1.89 T``) and ``K``
the rate random walk. For each ``T`` of a log grid the three variances enter linearly: a
weighted non-negative least squares on the ``avar`` points, each weighted by the inverse of
its standard deviation ``avar sqrt(2 / dof)`` with ``dof`` the number of independent
``2 tau`` spans (``(n - 2m + 1) / m``, at least 1). The datasheet "bias instability" is
also given, read the IEEE way from the floor: ``B = adev_min / 0.664``. The uncertainties
are the linear fit's covariance scaled by its reduced chi-square (when above 1); the points
of an overlapping estimate are correlated and a single record of a random walk is one
realization, so they are indicative, not rigorous (the rate random walk is the weakest).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

GM_RESOLVED_SPAN = (3.0, 5.0)
"""A Gauss-Markov correlation time ``T`` is resolved by a curve over ``[tau_0, tau_end]``
only inside ``[3 tau_0, tau_end / 5]``: below, the bias averages out within the first point
and looks like white noise; above, the curve never leaves its rising part, which a rate
random walk gives as well (a 5 s record "found" 5 ms against 100 s configured)."""
SUPPORT_SIGMAS = 1.0
SUPPORT_POINTS = 3
"""A fitted term is kept only where it stands out of the curve's scatter: its share of the
model's Allan variance exceeds ``SUPPORT_SIGMAS`` times a point's relative 1-sigma
(``sqrt(2 / dof)``) at ``SUPPORT_POINTS`` points or more; else it is reported as not
supported and the rest is fitted without it."""
POOR_FIT_RATIO = 1.5
"""A fit whose model misses a point of the measured Allan deviation by more than this
ratio (either way) is reported as poor; only points of at least ``FIT_DOF`` degrees of
freedom count (the last points of a curve scatter by 50 % on their own)."""
FIT_DOF = 10.0
MIN_SAMPLES = 100
"""Fewest samples of a record the terms are fitted to (a dozen points of the curve)."""

FLICKER = 2.0 * math.log(2.0) / math.pi
"""avar of a flicker floor of bias instability B is FLICKER * B^2 (adev 0.664 B)."""
POINTS_PER_DECADE = 12


@dataclass(frozen=True)
class AllanCurve:
    """An overlapping Allan deviation.

    Attributes
    ----------
    tau_s : ndarray, shape (p,)
        Averaging times [s].
    adev : ndarray, shape (p,)
        Allan deviation [unit of x].
    dof : ndarray, shape (p,)
        Approximate degrees of freedom of each point.
    """

    tau_s: FloatArray
    adev: FloatArray
    dof: FloatArray


def tau_grid(n: int, points_per_decade: int = POINTS_PER_DECADE) -> NDArray[np.int64]:
    """Cluster sizes ``m``: log-spaced from 1 to ``(n - 1) // 4`` (at least 4 spans)."""
    top = max(1, (n - 1) // 4)
    p = max(2, int(math.ceil(points_per_decade * math.log10(max(top, 2)))) + 1)
    return np.unique(np.round(np.logspace(0.0, math.log10(top), p)).astype(np.int64))


def overlapping_adev(x: FloatArray, dt_s: float, m: NDArray[np.int64] | None = None
                     ) -> AllanCurve:
    """Overlapping Allan deviation of rate samples ``x`` (shape (n,)) at interval ``dt_s``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Rate samples (e.g. rad/s or m/s^2), means over their intervals.
    dt_s : float
        Sampling interval [s].
    m : ndarray of int, optional
        Cluster sizes (default :func:`tau_grid`).

    Returns
    -------
    AllanCurve
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if n < 9:
        raise ValueError(f"need at least 9 samples for an Allan deviation, got {n}")
    x = x - x.mean()  # removes a constant before the cumulative sum (precision)
    theta = np.concatenate([[0.0], np.cumsum(x) * dt_s])
    ms = tau_grid(n) if m is None else np.asarray(m, dtype=np.int64)
    tau = ms * dt_s
    av = np.empty(ms.shape[0])
    for i, mm in enumerate(ms):
        d = theta[2 * mm:] - 2.0 * theta[mm:-mm] + theta[:-2 * mm]
        av[i] = np.mean(d * d) / (2.0 * tau[i] ** 2)
    dof = np.maximum(1.0, (n - 2 * ms + 1) / ms)
    return AllanCurve(tau_s=tau, adev=np.sqrt(av), dof=dof)


@dataclass(frozen=True)
class NoiseTerms:
    """Noise terms of one axis in SI units, each with its 1-sigma uncertainty.

    The fitted model is the simulator's own (:mod:`rins_sim.world.imu_model`): white noise
    + first-order Gauss-Markov bias + rate random walk, so the values go straight into a
    scenario; ``bias_instability`` is the IEEE reading of the curve's floor.

    Attributes
    ----------
    white, white_sigma : float
        White-noise density ``N`` [unit sqrt(s)] (rad/sqrt(s) or m/s/sqrt(s)).
    gm_sigma, gm_sigma_sigma : float
        Standard deviation of the Gauss-Markov bias [unit] (rad/s or m/s^2).
    gm_corr_time_s : float
        Its correlation time [s] (0 when the fit has no Gauss-Markov term).
    rrw, rrw_sigma : float
        Rate random walk ``K`` [unit / sqrt(s)].
    bias_instability, bias_instability_sigma : float
        ``B = adev_min / 0.664`` [unit] (flicker-floor convention of datasheets).
    tau_min_s : float
        Where the curve has its minimum [s].
    """

    white: float
    white_sigma: float
    gm_sigma: float
    gm_sigma_sigma: float
    gm_corr_time_s: float
    rrw: float
    rrw_sigma: float
    bias_instability: float
    bias_instability_sigma: float
    tau_min_s: float
    unresolved: dict[str, str] = dataclasses.field(default_factory=dict)
    """Terms the record does not support, with why (``gm``, ``white``, ``rrw``); their
    values are 0 (a Gauss-Markov time the record cannot resolve is not fitted)."""
    fit_ratio: float = 1.0
    """Goodness of fit: the largest ratio between the model's and the measured Allan
    deviation over the curve's well-determined points, either way (1 = exact)."""
    gm_resolvable_s: tuple[float, float] = (0.0, 0.0)
    """The correlation times the record can resolve (:data:`GM_RESOLVED_SPAN`), [s];
    ``(0, 0)`` when it resolves none."""
    reduced_chi2: float = 0.0
    """The weighted chi-square per degree of freedom of the fit."""

    @property
    def poor_fit(self) -> bool:
        """The model misses the measured curve by more than :data:`POOR_FIT_RATIO`."""
        return self.fit_ratio > POOR_FIT_RATIO

    def avar(self, tau_s: FloatArray) -> FloatArray:
        """The fitted model's Allan variance at ``tau_s``."""
        return configured_avar(tau_s, self.white, self.gm_sigma, self.gm_corr_time_s,
                               self.rrw)


def _nnls_small(A: FloatArray, b: FloatArray) -> tuple[float, tuple[int, ...], FloatArray]:
    """Non-negative least squares for a few columns: the best non-negative subset fit."""
    best: tuple[float, tuple[int, ...], FloatArray] | None = None
    for r in range(1, A.shape[1] + 1):
        for cols in itertools.combinations(range(A.shape[1]), r):
            c, *_ = np.linalg.lstsq(A[:, cols], b, rcond=None)
            if np.any(c < 0.0):
                continue
            chi2 = float(np.sum((A[:, cols] @ c - b) ** 2))
            if best is None or chi2 < best[0]:
                best = (chi2, cols, c)
    assert best is not None  # a single column always gives a non-negative fit
    return best


def _best_fit(tau: FloatArray, w: FloatArray, bw: FloatArray, allowed: tuple[int, ...],
              t_grid: FloatArray) -> tuple[float, tuple[int, ...], FloatArray, FloatArray, float]:
    """The best non-negative fit using only the ``allowed`` columns.

    Columns: 0 white, 1 Gauss-Markov, 2 rate random walk; over the correlation times
    ``t_grid`` when the Gauss-Markov column is allowed.
    """
    best = None
    for T in (t_grid if 1 in allowed else t_grid[:1]):
        A = np.stack([1.0 / tau, gauss_markov_avar(tau, 1.0, float(T)), tau / 3.0], axis=1)
        Aw = (A * w[:, None])[:, list(allowed)]
        chi2, cols, c = _nnls_small(Aw, bw)
        cols = tuple(allowed[i] for i in cols)
        full = np.zeros((Aw.shape[0], 3))
        full[:, list(allowed)] = Aw
        if best is None or chi2 < best[0]:
            best = (chi2, cols, c, full, float(T))
    assert best is not None
    return best


def fit_noise_terms(curve: AllanCurve) -> NoiseTerms:
    """Fit white noise, a Gauss-Markov bias and a rate random walk to an Allan curve.

    For each correlation time ``T`` of a log grid over the curve's span, the three
    variances ``N^2``, ``sigma^2``, ``K^2`` enter linearly: a weighted non-negative least
    squares on the ``avar`` points (weights: inverse standard deviation of each point,
    ``avar sqrt(2 / dof)``); the ``T`` with the smallest chi-square wins. Uncertainties are
    the linear fit's covariance at that ``T``, scaled by the reduced chi-square when above 1.

    What the record cannot support is not fitted but reported (``unresolved``): a
    Gauss-Markov ``T`` outside :data:`GM_RESOLVED_SPAN` of the curve, and any term whose
    share of the curve does not stand out of its scatter (:data:`SUPPORT_SIGMAS`). The
    goodness of fit is ``fit_ratio`` (and ``poor_fit``) and ``reduced_chi2``.
    """
    tau, av = curve.tau_s, curve.adev**2
    w = np.sqrt(curve.dof / 2.0) / np.maximum(av, 1e-300)
    bw = av * w
    lo, hi = tau[0] * GM_RESOLVED_SPAN[0], tau[-1] / GM_RESOLVED_SPAN[1]
    unresolved: dict[str, str] = {}
    span = f"{tau[0]:.3g}-{tau[-1]:.3g} s"
    if hi > lo:
        t_grid = np.logspace(math.log10(lo), math.log10(hi),
                             max(2, int(round(20 * math.log10(hi / lo))) + 1))
    else:
        t_grid = np.array([tau[0]])
    allowed: tuple[int, ...] = (0, 1, 2)
    if hi <= lo:
        allowed = (0, 2)
        need = GM_RESOLVED_SPAN[0] * GM_RESOLVED_SPAN[1]
        unresolved["gm"] = (f"the curve ({span}) is too short to resolve any correlation "
                            f"time (it needs tau_end >= {need:g} tau_0)")
    best = _best_fit(tau, w, bw, allowed, t_grid)
    # a term is kept only while the data show it: its share of the model's Allan variance
    # must stand out of the points' scatter (SUPPORT_SIGMAS times a point's relative 1-sigma,
    # sqrt(2 / dof)) at SUPPORT_POINTS points at least
    rel_sigma = np.sqrt(2.0 / curve.dof)
    changed = True
    while changed:  # until every term left stands out (a refit can bring another in)
        changed = False
        for term, col in (("gm", 1), ("rrw", 2), ("white", 0)):
            if col not in best[1] or len(best[1]) == 1:
                continue
            chi2, cols, c, Aw, T = best
            parts = Aw[:, list(cols)] * c[None, :] / w[:, None]  # each term's avar, each tau
            share = parts[:, cols.index(col)] / np.maximum(parts.sum(axis=1), 1e-300)
            if int(np.sum(share > SUPPORT_SIGMAS * rel_sigma)) >= SUPPORT_POINTS:
                continue
            what = {"gm": "a Gauss-Markov bias", "rrw": "a rate random walk",
                    "white": "white noise"}[term]
            at_edge = T <= t_grid[0] * 1.0001 or T >= t_grid[-1] / 1.0001
            if term == "gm" and at_edge:
                unresolved[term] = (f"its correlation time is not resolved by the record "
                                    f"({span}: resolvable {lo:.3g}-{hi:.3g} s)")
            else:
                unresolved[term] = (f"the record ({span}) does not show {what} above the "
                                    f"scatter of its Allan deviation")
            allowed = tuple(x for x in allowed if x != col)
            best = _best_fit(tau, w, bw, allowed, t_grid)
            changed = True
            break
    chi2, cols, c, Aw, T = best
    if 1 not in cols and "gm" not in unresolved:
        unresolved["gm"] = (f"no Gauss-Markov bias stands out with a correlation time of "
                            f"{lo:.3g}-{hi:.3g} s, the record's span ({span}); longer ones "
                            "need a longer record")
    if 2 not in cols and "rrw" not in unresolved:
        unresolved["rrw"] = (f"no rate random walk stands out up to tau = {tau[-1]:.3g} s; "
                             "a weaker one needs a longer record")
    coef = np.zeros(3)
    coef[list(cols)] = c
    var = np.zeros(3)
    sub = np.linalg.pinv(Aw[:, cols].T @ Aw[:, cols])
    dof_fit = max(1, tau.shape[0] - len(cols) - (1 if 1 in cols else 0))
    sub = sub * max(1.0, chi2 / dof_fit)
    for i, a in enumerate(cols):
        var[a] = sub[i, i]
    vals = np.sqrt(coef)
    sigs = np.where(vals > 0.0, np.sqrt(var) / (2.0 * np.where(vals > 0.0, vals, 1.0)),
                    np.sqrt(np.sqrt(var)))
    k = int(np.argmin(curve.adev))
    floor = float(curve.adev[k])
    model = configured_avar(tau, float(vals[0]), float(vals[1]), T if vals[1] > 0.0 else 0.0,
                            float(vals[2]))
    ratio = np.sqrt(np.maximum(model, 1e-300) / np.maximum(av, 1e-300))
    sure = curve.dof >= FIT_DOF  # the points whose own scatter is below ~15 %
    if int(sure.sum()) >= 3:
        ratio = ratio[sure]
    return NoiseTerms(white=float(vals[0]), white_sigma=float(sigs[0]),
                      gm_sigma=float(vals[1]), gm_sigma_sigma=float(sigs[1]),
                      gm_corr_time_s=T if vals[1] > 0.0 else 0.0,
                      rrw=float(vals[2]), rrw_sigma=float(sigs[2]),
                      bias_instability=floor / math.sqrt(FLICKER),
                      bias_instability_sigma=floor / math.sqrt(FLICKER)
                      / math.sqrt(2.0 * float(curve.dof[k])),
                      tau_min_s=float(curve.tau_s[k]), unresolved=unresolved,
                      gm_resolvable_s=(float(lo), float(hi)) if hi > lo else (0.0, 0.0),
                      fit_ratio=float(max(ratio.max(), (1.0 / ratio).max())),
                      reduced_chi2=float(chi2 / dof_fit))


def gauss_markov_avar(tau_s: FloatArray, sigma: float, corr_time_s: float) -> FloatArray:
    """Allan variance of a stationary first-order Gauss-Markov process (std ``sigma``)."""
    t = np.asarray(tau_s, dtype=float)
    if sigma <= 0.0 or corr_time_s <= 0.0:
        return np.zeros_like(t)
    r = t / corr_time_s
    return (2.0 * sigma**2 / r**2) * (r - 1.5 + 2.0 * np.exp(-r) - 0.5 * np.exp(-2.0 * r))


def configured_avar(tau_s: FloatArray, white: float, gm_sigma: float, gm_tau_s: float,
                    rrw: float) -> FloatArray:
    """Allan variance of the simulator's noise: white + Gauss-Markov + rate random walk."""
    t = np.asarray(tau_s, dtype=float)
    return white**2 / t + gauss_markov_avar(t, gm_sigma, gm_tau_s) + rrw**2 * t / 3.0


def configured_terms(white: float, gm_sigma: float, gm_tau_s: float, rrw: float,
                     tau_s: FloatArray) -> dict[str, float]:
    """What a fit of the configured noise should give, over the curve's ``tau_s``.

    ``white``, ``gm_sigma``, ``gm_corr_time_s``, ``rrw`` as configured, and
    ``bias_instability`` = the configured curve's minimum over ``tau_s`` / 0.664.
    """
    floor = float(np.sqrt(np.min(configured_avar(tau_s, white, gm_sigma, gm_tau_s, rrw))))
    return {"white": white, "gm_sigma": gm_sigma, "gm_corr_time_s": gm_tau_s, "rrw": rrw,
            "bias_instability": floor / math.sqrt(FLICKER)}


def gauss_markov_floor(sigma: float, corr_time_s: float) -> float:
    """Peak Allan deviation of a Gauss-Markov process (about 0.62 sigma at 1.89 T)."""
    if sigma <= 0.0 or corr_time_s <= 0.0:
        return 0.0
    t = corr_time_s * np.logspace(-1.0, 2.0, 2001)
    return float(np.sqrt(np.max(gauss_markov_avar(t, sigma, corr_time_s))))
