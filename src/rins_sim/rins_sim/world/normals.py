"""NumPy's PCG64 standard normals, drawn inside numba kernels, bit for bit.

Why
---
The IMU noise of a campaign run is about two million standard normals (600 s at 200 Hz, 18 a
sample). numba's ``Generator.standard_normal`` is NumPy's algorithm, but every draw calls the
bit generator through a function pointer that keeps its state in memory. Here the same
PCG64 step and the same ziggurat are compiled into the calling kernel, with the 128-bit
product as one machine multiply: 2.2 times as fast (``benchmarks/bench_normals.py``: 16 ms
against 35 ms for one run's normals on a 2.0 GHz core), and the same numbers in the same
order as ``numpy.random.default_rng(seed).standard_normal()`` (a test compares millions of
them, the rare tail and wedge branches included).

The stream
----------
A stream is the state of NumPy's ``PCG64`` as a ``uint64`` array of four words: state high,
state low, increment high, increment low (:func:`pcg64_state`). :func:`standard_normal`
advances the first two in place. Each step is ``state = state * M + inc (mod 2^128)``, then
the output ``rotr64(hi ^ lo, hi >> 58)`` of the new state (NumPy's ``PCG64``, XSL-RR).
A normal takes one 64-bit output: the low 8 bits pick a ziggurat layer, the next bit the
sign, the next 52 bits the magnitude; outside the layer's rectangle it takes one more output
for the wedge test, or pairs of outputs for the tail (NumPy's ``random_standard_normal``).
The layer tables are NumPy's, read at import from numba's copy of them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic
from numba.np.random import _constants as _zig
from numpy.typing import NDArray

_U = np.uint64
_M_HI = _U(0x2360ED051FC65DA4)
_M_LO = _U(0x4385DF649FCCF645)
"""PCG64's 128-bit multiplier, high and low words."""

_KI = np.asarray(_zig.ki_double, dtype=np.uint64).astype(np.int64)
"""Ziggurat rectangle bounds of the 256 layers (52-bit integers)."""
_WI = np.asarray(_zig.wi_double, dtype=np.float64).copy()
"""Ziggurat layer widths (a 52-bit magnitude times this is the candidate normal)."""
_FI = np.asarray(_zig.fi_double, dtype=np.float64).copy()
"""The normal density (unnormalized) at the layer edges."""
_R = float(_zig.ziggurat_nor_r)
"""Start of the tail."""
_INV_R = float(_zig.ziggurat_nor_inv_r)
_TO_UNIT = 1.0 / 9007199254740992.0
"""``2^-53``: 53 high bits of an output to a double in ``[0, 1)``."""

if not (_KI.shape == _WI.shape == _FI.shape == (256,) and int(_KI.max()) < 2**52):
    raise ImportError("numba's ziggurat tables are not NumPy's 256-layer double tables")


@intrinsic
def _mulhi(typingctx, a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """High 64 bits of the 128-bit product of two ``uint64`` (one machine multiply)."""
    sig = types.uint64(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        i128 = ir.IntType(128)
        p = builder.mul(builder.zext(args[0], i128), builder.zext(args[1], i128))
        return builder.trunc(builder.lshr(p, ir.Constant(i128, 64)), ir.IntType(64))

    return sig, codegen


@numba.njit(inline="always")
def _next_uint64(s: NDArray[np.uint64]) -> np.uint64:  # pragma: no cover - compiled
    """One PCG64 output; advances ``s[0:2]``."""
    sh = s[0]
    sl = s[1]
    lo = sl * _M_LO
    hi = _mulhi(sl, _M_LO) + sl * _M_HI + sh * _M_LO
    nl = lo + s[3]
    nh = hi + s[2] + (_U(1) if nl < lo else _U(0))
    s[0] = nh
    s[1] = nl
    x = nh ^ nl
    rot = nh >> _U(58)
    return (x >> rot) | (x << ((_U(64) - rot) & _U(63)))


@numba.njit(inline="always")
def _next_unit(s: NDArray[np.uint64]) -> float:  # pragma: no cover - compiled
    """A double in ``[0, 1)`` from one output (NumPy's ``next_double``)."""
    return float(np.int64(_next_uint64(s) >> _U(11))) * _TO_UNIT


@numba.njit(inline="always")
def standard_normal(s: NDArray[np.uint64]) -> float:  # pragma: no cover - compiled
    """The next standard normal of the stream ``s`` (advanced in place).

    Parameters
    ----------
    s : ndarray of uint64, shape (4,)
        The stream (:func:`pcg64_state`).

    Returns
    -------
    float
        What NumPy's ``Generator(PCG64).standard_normal()`` returns from the same state.
    """
    while True:
        r = _next_uint64(s)
        idx = np.int64(r & _U(0xFF))
        r >>= _U(8)
        rabs = np.int64((r >> _U(1)) & _U(0x000FFFFFFFFFFFFF))
        # the sign as a factor: a multiply by -1.0 is an exact negation, and a 50 % branch
        # would be mispredicted half the time
        x = float(rabs) * _WI[idx] * (1.0 - 2.0 * float(np.int64(r & _U(1))))
        if rabs < _KI[idx]:
            return x
        if idx == 0:  # the tail, beyond _R
            while True:
                xx = -_INV_R * math.log1p(-_next_unit(s))
                yy = -math.log1p(-_next_unit(s))
                if yy + yy > xx * xx:
                    return -(_R + xx) if (rabs >> 8) & 1 else _R + xx
        elif (_FI[idx - 1] - _FI[idx]) * _next_unit(s) + _FI[idx] < math.exp(-0.5 * x * x):
            return x


@numba.njit(cache=True)
def draw(s: NDArray[np.uint64], n: int) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``n`` standard normals of the stream ``s`` (advanced in place), shape (n,)."""
    out = np.empty(n)
    for k in range(n):
        out[k] = standard_normal(s)
    return out


_MASK64 = (1 << 64) - 1


def pcg64_state(g: np.random.Generator) -> NDArray[np.uint64]:
    """The stream of a NumPy generator: its PCG64 state as four ``uint64`` words.

    Parameters
    ----------
    g : numpy.random.Generator
        A generator on ``PCG64`` (what ``numpy.random.default_rng`` makes).

    Returns
    -------
    ndarray of uint64, shape (4,)
        State high, state low, increment high, increment low. Drawing from it does not
        advance ``g``.
    """
    st = g.bit_generator.state
    if st.get("bit_generator") != "PCG64":
        raise ValueError(f"a PCG64 generator is needed, not {st.get('bit_generator')!r}")
    state, inc = int(st["state"]["state"]), int(st["state"]["inc"])
    return np.array([state >> 64, state & _MASK64, inc >> 64, inc & _MASK64], dtype=np.uint64)


def generator(s: NDArray[np.uint64]) -> np.random.Generator:
    """A NumPy generator at the point of the stream ``s`` (the inverse of :func:`pcg64_state`)."""
    bg = np.random.PCG64()
    bg.state = {"bit_generator": "PCG64",
                "state": {"state": (int(s[0]) << 64) | int(s[1]),
                          "inc": (int(s[2]) << 64) | int(s[3])},
                "has_uint32": 0, "uinteger": 0}
    return np.random.Generator(bg)
