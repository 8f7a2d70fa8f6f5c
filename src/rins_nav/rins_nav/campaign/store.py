"""The campaign store: a Zarr group that xarray opens, written run by run by the workers.

Layout (Zarr format 2, consolidated metadata; ``xarray.open_zarr(DIR / "campaign.zarr")``):

``error`` (cell, run, time, channel) float64
    Full-mechanization error of every run at every output stamp (:data:`CHANNELS`; rad,
    m/s, m; and the filter's ``nees_nav``, NaN without a filter), one chunk per (cell, run),
    so workers never share a chunk. NaN until written.
``done`` (run,) uint8
    1 once every cell of the run is written (written after its errors): ``--resume``
    computes the runs still at 0.
``mean``, ``std``, ``rms``, ``p50_abs``, ``p95_abs`` (cell, time, channel)
    Ensemble statistics per stamp: mean, standard deviation (ddof 1), root mean square,
    50 % and 95 % of |error|.
``cep50_m``, ``cep95_m`` (cell, time)
    50 % and 95 % of the horizontal radial position error ``hypot(pos_n, pos_e)``.
``fan`` (cell, quantity, quantile, time)
    Percentiles :data:`FAN_QUANTILES` of the three magnitudes :data:`FAN_QUANTITIES`
    (|attitude error| [rad], horizontal velocity error [m/s], horizontal position error
    [m]) for the fan charts.
coordinates ``cell`` (names), ``run``, ``time`` (s since the start), ``channel``,
``quantity``, ``quantile``; attributes ``scenario`` (the base scenario file), ``seed``,
``versions``, ``settings`` (JSON).

The statistics of one cell are computed from the store (by a worker, one task per cell) in
blocks of stamps, so no process holds more than :data:`BLOCK_BYTES` of the ensemble.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.campaign.plan import CHANNELS, CampaignPlan

STORE_NAME = "campaign.zarr"
STAT_NAMES: tuple[str, ...] = ("mean", "std", "rms", "p50_abs", "p95_abs")
FAN_QUANTITIES: tuple[str, ...] = ("attitude_rad", "horizontal_velocity_mps",
                                   "horizontal_position_m")
FAN_QUANTILES: tuple[float, ...] = (2.5, 16.0, 50.0, 84.0, 97.5)
"""Median and the 68 % / 95 % bands."""
BLOCK_BYTES = 256 * 2**20
"""Largest part of one cell's ensemble read at once by the statistics."""


def versions() -> dict[str, str]:
    """Versions of the packages that made the store."""
    import dask
    import distributed
    import xarray
    import zarr

    import rins_nav
    return {"rins": rins_nav.__version__, "numpy": np.__version__, "dask": dask.__version__,
            "distributed": distributed.__version__, "xarray": xarray.__version__,
            "zarr": zarr.__version__}


def create(path: Path, plan: CampaignPlan, scenario_yaml: str) -> None:
    """Write the empty store (metadata, coordinates; nothing computed)."""
    import dask.array as da
    import xarray as xr

    C, R, T, K = len(plan.cells), plan.runs, plan.t_rel_s.shape[0], len(CHANNELS)
    Q, P = len(FAN_QUANTITIES), len(FAN_QUANTILES)
    nan = np.nan
    data: dict[str, Any] = {
        "error": (("cell", "run", "time", "channel"),
                  da.full((C, R, T, K), nan, chunks=(1, 1, T, K))),
        "done": (("run",), da.zeros((R,), dtype="u1", chunks=(1,))),
        "cep50_m": (("cell", "time"), da.full((C, T), nan, chunks=(1, T))),
        "cep95_m": (("cell", "time"), da.full((C, T), nan, chunks=(1, T))),
        "fan": (("cell", "quantity", "quantile", "time"),
                da.full((C, Q, P, T), nan, chunks=(1, Q, P, T))),
    }
    for name in STAT_NAMES:
        data[name] = (("cell", "time", "channel"), da.full((C, T, K), nan, chunks=(1, T, K)))
    ds = xr.Dataset(
        data, coords={"cell": [c.name for c in plan.cells], "run": np.arange(R),
                      "time": plan.t_rel_s, "channel": list(CHANNELS),
                      "quantity": list(FAN_QUANTITIES), "quantile": list(FAN_QUANTILES)},
        attrs={"scenario": scenario_yaml, "seed": plan.seed, "versions": versions(),
               "settings": json.dumps(plan.settings(), sort_keys=True)})
    ds["time"].attrs["units"] = "s"
    ds.to_zarr(path, mode="w-", compute=False, zarr_format=2, consolidated=True)


def settings_of(path: Path) -> dict[str, Any]:
    """The settings a store was created with."""
    import zarr

    return json.loads(zarr.open_group(str(path), mode="r", zarr_format=2).attrs["settings"])


def done_runs(path: Path) -> np.ndarray:
    """``done`` flags, shape (runs,) bool."""
    import zarr

    return np.asarray(zarr.open_group(str(path), mode="r", zarr_format=2)["done"][:]) == 1


class DamagedStore(Exception):
    """The store's own metadata cannot be read: it cannot be resumed."""


def damaged_runs(path: Path) -> dict[int, str]:
    """Runs marked done whose stored errors cannot be read back, with why.

    Each chunk of a done run must exist (a deleted chunk reads as NaN, silently) and decode
    (a garbage chunk raised blosc's RuntimeError from the statistics); a ``done`` flag that
    does not decode counts its run as not done. ``--resume`` computes these runs again.

    Raises
    ------
    DamagedStore
        If the group, its metadata or its arrays cannot be opened.
    """
    import zarr

    try:
        g = zarr.open_group(str(path), mode="r", zarr_format=2)
        err, done_arr = g["error"], g["done"]
        C, R = int(err.shape[0]), int(err.shape[1])
    except Exception as exc:  # noqa: BLE001  (JSON, KeyError, codec errors: all one answer)
        raise DamagedStore(f"{path}: its metadata cannot be read ({type(exc).__name__}: "
                           f"{exc})") from None
    bad: dict[int, str] = {}
    for r in range(R):
        try:
            if int(done_arr[r]) != 1:
                continue
        except Exception as exc:  # noqa: BLE001
            bad[r] = f"done/{r} is unreadable ({type(exc).__name__})"
            continue
        for c in range(C):
            key = f"error/{c}.{r}.0.0"
            if not (Path(path) / key).exists():
                bad[r] = f"{key} is missing"
                break
            try:
                x = np.asarray(err[c, r])
            except Exception as exc:  # noqa: BLE001  (blosc RuntimeError, ValueError, ...)
                bad[r] = f"{key} is unreadable ({type(exc).__name__}: {exc})"
                break
            if np.isnan(x[..., :9]).all():
                bad[r] = f"{key} holds no errors"
                break
    return bad


def mark_not_done(path: Path, runs: list[int]) -> None:
    """Clear the ``done`` flags of ``runs`` (their chunks are written again)."""
    import zarr

    done = zarr.open_group(str(path), mode="r+", zarr_format=2)["done"]
    for r in runs:
        done[r] = 0


_WRITERS: dict[tuple[str, int, int], tuple[Any, Any]] = {}
"""This process's open ``error`` and ``done`` arrays by store (path, inode and change time
of its consolidated metadata: a store made again at the same path is opened again)."""


def _writer(path: Path) -> tuple[Any, Any]:
    import zarr

    meta = (Path(path) / ".zmetadata").stat()
    key = (str(path), meta.st_ino, meta.st_mtime_ns)
    if key not in _WRITERS:
        if len(_WRITERS) >= 4:
            _WRITERS.pop(next(iter(_WRITERS)))
        g = zarr.open_group(str(path), mode="r+", zarr_format=2)
        _WRITERS[key] = (g["error"], g["done"])
    return _WRITERS[key]


def write_run(path: Path, run: int, errors: np.ndarray) -> None:
    """Write one run of every cell, ``errors`` shape (cells, T, channels), then its flag.

    The arrays are opened once per process and store (opening the group took more time
    than writing a run: 3.2 of 5.5 ms).
    """
    error, done = _writer(path)
    error[:, run] = errors
    done[run] = 1


def _percentile(x: np.ndarray, q: float | list[float], axis: int = 0) -> np.ndarray:
    return np.percentile(x, q, axis=axis, method="linear")


def cell_statistics(path: Path, cell: int) -> dict[str, Any]:
    """Compute and write the statistics of one cell (one task); returns its final row.

    Returns
    -------
    dict
        The last stamp: ``rms``, ``p95_abs`` per channel, ``cep50_m``, ``cep95_m``.
    """
    import zarr

    g = zarr.open_group(str(path), mode="r+", zarr_format=2)
    err = g["error"]
    _, R, T, K = err.shape
    block = max(1, min(T, int(BLOCK_BYTES // (R * K * 8))))
    out = {n: np.empty((T, K)) for n in STAT_NAMES}
    cep = np.empty((2, T))
    fan = np.empty((len(FAN_QUANTITIES), len(FAN_QUANTILES), T))
    for t0 in range(0, T, block):
        sl = slice(t0, min(T, t0 + block))
        e = np.asarray(err[cell, :, sl, :])  # (R, b, K)
        a = np.abs(e)
        out["mean"][sl] = e.mean(axis=0)
        out["std"][sl] = e.std(axis=0, ddof=1) if R > 1 else np.zeros(e.shape[1:])
        out["rms"][sl] = np.sqrt(np.mean(e * e, axis=0))
        out["p50_abs"][sl] = _percentile(a, 50.0)
        out["p95_abs"][sl] = _percentile(a, 95.0)
        h = np.hypot(e[..., 6], e[..., 7])  # (R, b)
        cep[:, sl] = _percentile(h, [50.0, 95.0])
        mags = (np.linalg.norm(e[..., 0:3], axis=-1), np.hypot(e[..., 3], e[..., 4]), h)
        for q, m in enumerate(mags):
            fan[q, :, sl] = _percentile(m, list(FAN_QUANTILES))
    for n in STAT_NAMES:
        g[n][cell] = out[n]
    g["cep50_m"][cell] = cep[0]
    g["cep95_m"][cell] = cep[1]
    g["fan"][cell] = fan
    return {"rms": out["rms"][-1].tolist(), "p95_abs": out["p95_abs"][-1].tolist(),
            "cep50_m": float(cep[0, -1]), "cep95_m": float(cep[1, -1])}


def open_dataset(path: Path) -> Any:
    """The store as an ``xarray.Dataset`` (lazy)."""
    import xarray as xr

    return xr.open_zarr(path, consolidated=True)


def finite_or_none(x: float) -> float | None:
    """JSON-friendly float (None for NaN / Inf)."""
    return float(x) if math.isfinite(x) else None
