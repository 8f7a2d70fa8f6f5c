"""Benchmark of the IMU noise draws: one campaign run's standard normals, three ways.

A 600 s run at 200 Hz with white noise, bias instability and rate random walk draws
18 standard normals a sample, 2.16 million in all. Prints the seconds, best of
``--repeat``, of drawing them

* with NumPy in one call (``Generator.standard_normal(n)``: fast, but the whole block in
  memory),
* one at a time inside a numba kernel with numba's ``Generator.standard_normal()`` (what the
  IMU kernel did before :mod:`rins_sim.world.normals`),
* one at a time with :func:`rins_sim.world.normals.draw` (the kernel's way now),

their ratios, and whether the three give the same numbers (they must: one PCG64 stream).

Run from the repository root inside ``. tools/env.sh``::

    python benchmarks/bench_normals.py
"""

from __future__ import annotations

import argparse
import sys
import time


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures; returns 0."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=2_160_000, help="standard normals drawn")
    p.add_argument("--repeat", type=int, default=7, help="best of N")
    args = p.parse_args(argv)

    import numba
    import numpy as np

    from rins_sim.world import normals

    @numba.njit
    def numba_generator(g: np.random.Generator, n: int) -> np.ndarray:
        out = np.empty(n)
        for k in range(n):
            out[k] = g.standard_normal()
        return out

    seed = 20230101
    a = np.random.default_rng(seed).standard_normal(args.n)
    b = numba_generator(np.random.default_rng(seed), args.n)
    c = normals.draw(normals.pcg64_state(np.random.default_rng(seed)), args.n)
    same = np.array_equal(a, b) and np.array_equal(a, c)

    def best(fn) -> float:
        ts = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return min(ts)

    g1, g2 = np.random.default_rng(seed), np.random.default_rng(seed)
    s = normals.pcg64_state(np.random.default_rng(seed))
    t_np = best(lambda: g1.standard_normal(args.n))
    t_nb = best(lambda: numba_generator(g2, args.n))
    t_in = best(lambda: normals.draw(s, args.n))
    print(f"{args.n} standard normals (best of {args.repeat}):")
    print(f"  NumPy, one call (block in memory)     {t_np * 1e3:7.1f} ms")
    print(f"  numba Generator, one at a time        {t_nb * 1e3:7.1f} ms")
    print(f"  rins normals, one at a time           {t_in * 1e3:7.1f} ms  "
          f"({t_nb / t_in:.2f}x numba's, {t_np / t_in:.2f}x NumPy's)")
    print(f"  the same numbers all three ways: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
