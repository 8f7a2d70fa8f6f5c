"""Compile every numba kernel of rins once, ahead of any run, into numba's on-disk cache.

The kernels (``@njit(cache=True)`` in :mod:`rins_nav.core.mechanization`,
:mod:`rins_sim.world.imu_model` and :mod:`rins_nav.core.kalman`) are compiled on their first
call and cached in the
``__pycache__`` folder beside their module. On a fresh clone nothing is cached: the first
``rins run`` used to start four processes (two navigators, two IMU simulators) that each
compiled the same kernels at once on a two-core machine, taking tens of seconds while the
simulators were already publishing. :func:`compile_kernels` runs once, in one process, before
any node starts (``tools/bootstrap.sh`` calls it, ``python -m rins_nav.core.warmup``), so
every later process only loads the compiled code (a fraction of a second).

It calls the kernels through the same public functions, with the same argument types, as the
offline path (:func:`rins_nav.core.offline.run_offline`: generation with and without noise,
both sample kinds, CINS, one- and two-axis RINS, the open-loop view) and the live path (the
navigation node's batches: :meth:`~rins_nav.core.mechanization.Navigator.update_rates` with
and without the encoder, :func:`~rins_nav.core.mechanization.interpolate_encoder`). Numba
compiles one machine-code version per argument-type signature; a signature not seen here
would still be compiled (and cached) on first use, so :func:`kernel_report` lists every
kernel with the signatures it has (a test checks that the live and offline paths add none).
Kernels called only from other kernels are compiled into their callers and list none.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import ModuleType

import numpy as np

KERNEL_MODULES = ("rins_nav.core.mechanization", "rins_sim.world.imu_model",
                  "rins_nav.core.kalman")
"""Modules whose ``@njit`` functions are compiled here."""

DURATION_S = 1.0
"""Length of each small scenario run through the offline path [s]."""

SCENARIOS: tuple[tuple[str, ...], ...] = (
    ("nav.mode=cins", "turntable.scheme=none"),
    ("nav.mode=rins",),
    ("nav.mode=rins", "imu.output=rate"),
    ("nav.mode=rins", "turntable.scheme=two_axis", "turntable.inner_rate_dps=9.0",
     "shared.trajectory=straight_and_turn", "shared.straight_s=0.5"),
    ("nav.mode=rins", "imu.gyro_arw_dpsh=0.1", "imu.accel_vrw_mpsph=0.05",
     "imu.gyro_bias_instability_dph=1.0", "imu.accel_bias_instability_mps2=0.001"),
    ("nav.mode=rins", "nav.filter=ekf", "nav.fix_rate_hz=1.0"),
    ("nav.mode=cins", "turntable.scheme=none", "nav.filter=ekf", "nav.filter_states=21"),
)
"""Overrides of the default scenario that, together, reach every kernel signature."""


def _kernel_modules() -> list[ModuleType]:
    import importlib

    return [importlib.import_module(m) for m in KERNEL_MODULES]


def kernels() -> dict[str, object]:
    """Every numba dispatcher of :data:`KERNEL_MODULES`, by ``module.name``."""
    from numba.core.registry import CPUDispatcher

    out: dict[str, object] = {}
    for mod in _kernel_modules():
        for name, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher):
                out[f"{mod.__name__}.{name}"] = obj
    return out


def kernel_report() -> dict[str, list[str]]:
    """``module.name -> [signature, ...]`` of the versions compiled or loaded so far."""
    return {name: [str(s) for s in d.signatures]  # type: ignore[attr-defined]
            for name, d in kernels().items()}


def warm_live_path() -> None:
    """The navigation node's calls: batches of rates, with and without the encoder.

    Loads (or compiles) what a navigation node needs; a node that calls it should do so
    before it subscribes, so that no sample waits for it.
    """
    from rins_nav.core.mechanization import Navigator, interpolate_encoder

    t = np.array([0.005, 0.01])
    f = np.tile([0.0, 0.0, -9.8], (2, 1))
    for axes in (("x",), ("x", "z")):
        m = len(axes)
        nav = Navigator(0.0, np.eye(3), np.zeros(3), 0.6, 0.9, 0.0, axes=axes,
                        angles0_rad=[0.0] * m, rates0_rps=[0.0] * m)
        ang, rat = interpolate_encoder(np.array([0.0, 0.02]), np.zeros((2, m)),
                                       np.zeros((2, m)), t, unwrap=False)
        nav.update_rates(t, np.zeros((2, 3)), f, ang, rat)
        nav.update_rates(t[:1] + 0.01, np.zeros((1, 3)), f[:1], ang[:1], rat[:1])
    Navigator(0.0, np.eye(3), np.zeros(3), 0.6, 0.9, 0.0).update_rates(t, np.zeros((2, 3)), f)


def _offline_runs(progress: Callable[[str], None]) -> None:
    from rins_nav.core.offline import run_offline
    from rins_sim.world.scenario import load_scenario

    for extra in SCENARIOS:
        sc = load_scenario(None, [f"shared.duration_s={DURATION_S!r}", *extra])
        progress(" ".join(extra))
        run_offline(sc)


def compile_kernels(progress: Callable[[str], None] | None = None) -> dict[str, list[str]]:
    """Compile (or load from the cache) every kernel with the signatures rins uses.

    Parameters
    ----------
    progress : callable, optional
        Called with a short description of each step.

    Returns
    -------
    dict
        :func:`kernel_report` after the calls.
    """
    say = progress or (lambda _s: None)
    say("live batches")
    warm_live_path()
    _offline_runs(say)
    return kernel_report()


def main(argv: list[str] | None = None) -> int:
    """``python -m rins_nav.core.warmup [--quiet]``: compile, print what and how long."""
    args = sys.argv[1:] if argv is None else argv
    quiet = "--quiet" in args
    t0 = time.monotonic()
    report = {k: v for k, v in compile_kernels().items() if v}
    if not quiet:
        sigs = sum(len(v) for v in report.values())
        print(f"numba kernels: {len(report)} entry kernels, {sigs} signatures ready in "
              f"{time.monotonic() - t0:.1f} s ({', '.join(k.rpartition('.')[2] for k in report)})",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
