"""The one matplotlib style of rins's figures: backend, sizes, colours, units, the writer.

Every figure of rins (the report's, the campaign's, ``rins allan``'s and the single runs' of
:mod:`rins_nav.report.run_plots`) is drawn with these: the Agg backend (no display needed),
:data:`DPI`, CINS in :data:`CINS_COLOR` and RINS in :data:`RINS_COLOR`, the closed form in
:data:`CLOSED_STYLE`, each quantity in a unit where its values read between about 0.5 and
500 (:func:`display_unit`), written by :func:`save`.

Importing this module imports matplotlib (about half a second): a verb imports it when it
draws, or in the background while its run goes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["ATTITUDE_NAMES", "CINS_COLOR", "CLOSED_STYLE", "DPI", "FULL_ALPHA", "RINS_COLOR",
           "display_unit", "plt", "quantity_label", "save"]

DPI = 100
CINS_COLOR = "tab:blue"
RINS_COLOR = "tab:red"
FULL_ALPHA = 0.55
CLOSED_STYLE: dict[str, Any] = {"color": "black", "linestyle": (0, (4, 3)), "linewidth": 1.1}

ATTITUDE_NAMES = {"N": "roll (N)", "E": "pitch (E)", "D": "yaw (D)"}
"""The paper calls the attitude channels roll, pitch, yaw."""

_UNITS: dict[str, tuple[tuple[str, float], ...]] = {
    # (unit, SI value of one unit), largest first; the first whose value fits is used
    "attitude": (("deg", math.pi / 180.0), ("arcmin", math.pi / 180.0 / 60.0),
                 ("arcsec", math.pi / 180.0 / 3600.0)),
    "velocity": (("m/s", 1.0), ("mm/s", 1e-3), ("um/s", 1e-6)),
    "position": (("km", 1e3), ("m", 1.0), ("mm", 1e-3), ("um", 1e-6)),
}


def save(fig: Any, path: Path, **kwargs: Any) -> None:
    """Write a figure to ``path`` (creating its folder) and free it.

    ``kwargs`` go to ``Figure.savefig`` (e.g. ``metadata``).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, **kwargs)
    plt.close(fig)


def save_rgba(rgba: Any, path: Path, dpi: float, **kwargs: Any) -> None:
    """Write a rendered figure (an RGB(A) array, shape (h, w, 3 or 4)) as a PNG.

    Its folder is created.

    ``kwargs`` go to ``matplotlib.image.imsave`` (e.g. ``metadata``, ``pil_kwargs``): the
    writer ``Figure.savefig`` uses for a PNG.
    """
    import matplotlib.image

    path.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(path, rgba, format="png", dpi=dpi, **kwargs)


def display_unit(quantity: str, largest_si: float) -> tuple[str, float]:
    """A unit in which ``largest_si`` reads between about 0.5 and 500.

    Parameters
    ----------
    quantity : str
        ``attitude`` (SI: rad), ``velocity`` (m/s) or ``position`` (m).
    largest_si : float
        The largest magnitude to show, SI.

    Returns
    -------
    unit : str
    scale : float
        SI value of one unit (divide by it).
    """
    options = _UNITS[quantity]
    for unit, scale in options:
        if largest_si >= 0.5 * scale:
            return unit, scale
    return options[-1]


def quantity_label(quantity: str, channel: str) -> str:
    """Axis label of a channel, e.g. ``pitch (E) error``."""
    name = ATTITUDE_NAMES[channel] if quantity == "attitude" else channel
    return f"{name} {quantity} error"
