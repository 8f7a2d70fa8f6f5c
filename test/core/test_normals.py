"""The standard normals drawn inside the kernels are NumPy's PCG64 stream, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from rins_sim.world import normals


@pytest.mark.parametrize("seed", [0, 7, np.random.SeedSequence(5, spawn_key=(123, 0))])
def test_draws_equal_numpys_and_leave_the_same_state(seed):
    g = np.random.default_rng(seed)
    s = normals.pcg64_state(g)
    mine = normals.draw(s, 1_000_000)
    ref = g.standard_normal(1_000_000)
    assert np.array_equal(mine, ref)
    assert np.array_equal(s, normals.pcg64_state(g))
    # the three branches of the ziggurat were taken: the rectangles, the wedges (one extra
    # output: the stream would shift) and the tail beyond r (pairs of extra outputs)
    a = np.abs(ref)
    assert np.count_nonzero(a > normals._R) > 100
    assert normals.generator(s).bit_generator.state == g.bit_generator.state


def test_chunks_continue_the_stream():
    g = np.random.default_rng(11)
    s = normals.pcg64_state(g)
    parts = [normals.draw(s, n) for n in (1, 2, 997, 0, 5000)]
    assert np.array_equal(np.concatenate(parts), g.standard_normal(6000))


def test_an_other_bit_generator_is_refused():
    with pytest.raises(ValueError, match="PCG64"):
        normals.pcg64_state(np.random.Generator(np.random.SFC64(1)))
