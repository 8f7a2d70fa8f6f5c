"""What a campaign runs: its grid cells and the scenario of run ``i`` of each cell.

A campaign is a base scenario (parameter files plus ``--set`` overrides), ``N`` runs and a
grid of ``--vary SECTION.NAME=V1,V2,...`` values (the cartesian product of every ``--vary``,
in the order given). Every cell runs the same ``N`` units and noise realizations (common
random numbers): run ``i`` of every cell is the base scenario with ``imu.run = i``, so its
unit and noise come from ``SeedSequence(imu.seed, spawn_key=(i, ...))``
(:func:`rins_sim.world.imu_model.run_seed_sequences`) whatever the cell, the worker or the
order. A cell with ``turntable.scheme: none`` navigates as a CINS, every other as a RINS; a
CINS reference cell (``cins``) comes first unless a cell already is one.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from rins_nav.core.offline import check_scenario, output_indices
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import Scenario, param

CINS_OVERRIDES: tuple[str, ...] = ("turntable.scheme=none", "turntable.start_angle_deg=0.0",
                                   "nav.mode=cins")
"""What makes any scenario the CINS reference: the IMU fixed to the body."""

CHANNELS: tuple[str, ...] = ("att_n", "att_e", "att_d", "vel_n", "vel_e", "vel_d",
                             "pos_n", "pos_e", "pos_d", "nees_nav")
"""Channels of the store: the errors, attitude [rad], velocity [m/s], position [m], NED;
then ``nees_nav``, the normalized estimation error squared of the navigation states per
degree of freedom, ``e^T P^-1 e / dof`` with the filter's covariance ``P`` (``nav.filter:
ekf``; NaN without a filter): its ensemble mean is 1 for a consistent filter."""

CHANNEL_UNITS: tuple[str, ...] = ("rad",) * 3 + ("m/s",) * 3 + ("m",) * 3 + ("1",)
"""SI unit of each channel."""


@dataclass(frozen=True)
class Cell:
    """One grid cell.

    Attributes
    ----------
    name : str
        ``cins``, or the varied values, e.g. ``scheme=reversing``.
    overrides : tuple of str
        ``section.name=value`` items applied to the base scenario.
    scenario : Scenario
        The cell's scenario for a single run (``imu.run`` as in the base).
    """

    name: str
    overrides: tuple[str, ...]
    scenario: Scenario

    @property
    def mode(self) -> str:
        """``cins`` or ``rins``."""
        return self.scenario.nav.mode

    def run_scenario(self, run: int) -> Scenario:
        """The scenario of run ``run`` of this cell (``imu.run = run``)."""
        return self.scenario.with_overrides([f"imu.run={run}"])


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` on the commas outside brackets (``[1.0, 2.0],[3.0, 4.0]``)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    return out


def parse_vary(item: str) -> tuple[str, tuple[str, ...]]:
    """Parse one ``--vary SECTION.NAME=V1,V2,...``.

    Returns
    -------
    key, values : str, tuple of str
        ``section.name`` and the values as YAML text.

    Raises
    ------
    ConfigError
        Naming the item: no ``=``, no section, an unknown parameter, a parameter the
        campaign owns (``imu.run``, ``imu.seed``), an empty or repeated value.
    """
    key, eq, text = item.partition("=")
    key = key.strip()
    where = f"--vary {item!r}"
    if not eq or "." not in key:
        raise ConfigError(f"{where}: expected SECTION.NAME=V1,V2,... (e.g. "
                          "turntable.scheme=none,continuous,reversing)")
    section, _, name = key.partition(".")
    try:
        param(section, name)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if key in ("imu.run", "imu.seed"):
        raise ConfigError(f"{where}: {key} is set by the campaign (run i of seed imu.seed); "
                          "vary something else")
    values = split_values(text)
    if any(not v for v in values):
        raise ConfigError(f"{where}: empty value in the list")
    if len(set(values)) != len(values):
        raise ConfigError(f"{where}: a value is repeated")
    return key, tuple(values)


def _cell_name(items: list[tuple[str, str]]) -> str:
    return ",".join(f"{k.partition('.')[2]}={v}" for k, v in items)


def _mode_overrides(sc: Scenario) -> tuple[str, ...]:
    """Navigation mode that fits the cell's table: CINS for no rotation, else RINS."""
    if sc.turntable.scheme == "none" and sc.turntable.start_angle_deg % 360.0 == 0.0:
        return ("nav.mode=cins",)
    return ("nav.mode=rins",)


@dataclass(frozen=True)
class CampaignPlan:
    """A campaign: base scenario, cells, runs.

    Attributes
    ----------
    base : Scenario
        The scenario of the files and ``--set`` overrides.
    params : tuple of str
        The parameter files.
    overrides : tuple of str
        The ``--set`` items.
    vary : tuple of (str, tuple of str)
        The grid axes.
    runs : int
        ``N``.
    cells : tuple of Cell
    t_rel_s : ndarray, shape (T,)
        Output stamps, time since the start [s] (the same in every cell).
    """

    base: Scenario
    params: tuple[str, ...]
    overrides: tuple[str, ...]
    vary: tuple[tuple[str, tuple[str, ...]], ...]
    runs: int
    cells: tuple[Cell, ...]
    t_rel_s: np.ndarray

    @property
    def seed(self) -> int:
        """The campaign seed, ``imu.seed``."""
        return int(self.base.imu.seed)

    def settings(self) -> dict[str, Any]:
        """The plain-JSON settings that define the campaign (compared on ``--resume``)."""
        return {
            "params": list(self.params), "overrides": list(self.overrides),
            "vary": [[k, list(v)] for k, v in self.vary], "runs": self.runs,
            "seed": self.seed, "cells": [{"name": c.name, "overrides": list(c.overrides),
                                          "mode": c.mode} for c in self.cells],
        }


def make_plan(base: Scenario, runs: int, vary: list[str] | tuple[str, ...] = (), *,
              params: tuple[str, ...] = (), overrides: tuple[str, ...] = (),
              cins_reference: bool = True) -> CampaignPlan:
    """Build and check a campaign.

    Parameters
    ----------
    base : Scenario
    runs : int
        Number of runs ``N`` (>= 1).
    vary : sequence of str
        ``SECTION.NAME=V1,V2,...`` items.
    params, overrides
        Recorded in the settings.
    cins_reference : bool
        Put a CINS cell first when no cell is one.

    Raises
    ------
    ConfigError
        For a bad ``--vary`` (see :func:`parse_vary`), a value a cell refuses (naming the
        ``--vary`` key and value), ``imu.run`` set in the base, too few runs, or cells whose
        output stamps differ.
    """
    if runs < 1:
        raise ConfigError(f"--runs: expected at least 1 run, got {runs}")
    if base.imu.run != -1:
        raise ConfigError(f"imu.run: the campaign sets it (run i of the campaign); got "
                          f"{base.imu.run} in the scenario, leave it at -1")
    axes = [parse_vary(v) for v in vary]
    keys = [k for k, _ in axes]
    if len(set(keys)) != len(keys):
        raise ConfigError(f"--vary: {keys} names a parameter twice")
    cells: list[Cell] = []
    for combo in itertools.product(*[[(k, v) for v in vals] for k, vals in axes]):
        items = [f"{k}={v}" for k, v in combo]
        try:
            sc = base.with_overrides(items)
            ov = tuple(items) + _mode_overrides(sc)
            sc = base.with_overrides(ov)
            check_scenario(sc)
        except ConfigError as exc:
            raise ConfigError(f"--vary {', '.join(items)}: {exc}") from None
        cells.append(Cell(_cell_name(list(combo)) or sc.nav.mode, ov, sc))
    if not axes:  # no grid: the base scenario, in the mode its table fits
        ov = _mode_overrides(base)
        cells = [Cell(base.with_overrides(ov).nav.mode, ov, base.with_overrides(ov))]
    if cins_reference and not any(c.mode == "cins" for c in cells):
        sc = base.with_overrides(CINS_OVERRIDES)
        cells.insert(0, Cell("cins", CINS_OVERRIDES, sc))
    names = [c.name for c in cells]
    if len(set(names)) != len(names):  # pragma: no cover - values are distinct
        raise ConfigError(f"--vary: cell names collide: {names}")
    t0 = _stamps(cells[0].scenario)
    for c in cells[1:]:
        if not np.array_equal(_stamps(c.scenario), t0):
            raise ConfigError(f"--vary {c.name}: changes the output stamps (duration, "
                              "imu.rate_hz or nav.output_rate_hz); every cell must share them")
    return CampaignPlan(base=base, params=tuple(params), overrides=tuple(overrides),
                        vary=tuple(axes), runs=int(runs), cells=tuple(cells), t_rel_s=t0)


def _stamps(sc: Scenario) -> np.ndarray:
    return output_indices(sc) * (1.0 / sc.imu.rate_hz)
