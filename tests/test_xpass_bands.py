"""The x pass on integer input by transposed bands (engine.green._run_bands) is bit-identical
to the gathered kernel it replaced (engine.green._sweep_outer, still compiled and used for
float input), for every integer dtype pair of KERNEL_DTYPES, 1, 3 and 4 channels, in place
and not, over flows of every plan shape: uniform both ways, a contraction and an expansion
about a centre inside (between samples and on one), one outside, and one below rounding."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from motionfx import Flow1D
from motionfx.engine import green

FLOWS = [
    Flow1D(2.5),
    Flow1D(-3.0),
    Flow1D(5.0, -5.0 / 30.0),
    Flow1D.from_fixed_point(0.1, 10.5),
    Flow1D.from_fixed_point(-0.2, 10.0),
    Flow1D.from_fixed_point(0.3, -4.0),
    Flow1D(1e-14),
]
# lines a band: a partial last band (70 lines of 3 channels), fewer lines than one band,
# a single line, a single position
SHAPES = [(70, 41, 3), (50, 40, 1), (30, 20, 4), (1, 17, 3), (5, 1, 3)]
PAIRS = [d for d in green.KERNEL_DTYPES if d[0].kind == "u"]


def _data(rng, shape, dtype):
    return rng.integers(0, np.iinfo(dtype).max + 1, shape).astype(dtype)


@pytest.mark.parametrize("src, dst, work", PAIRS, ids=lambda d: str(d))
def test_bands_bit_identical_to_gathered(src, dst, work):
    rng = np.random.default_rng(28)
    for shape, flow in itertools.product(SHAPES, FLOWS):
        tables = green._tables(shape[1], flow, work)
        for in_place in (False, True) if src == dst else (False,):
            a = _data(rng, shape, src)
            ref_in = a.copy()
            ref = ref_in if in_place else np.zeros(shape, dst)
            green._sweep_outer(ref_in, ref, 0, -(-shape[0] // green._BLOCK), 0, *tables)
            new_in = a.copy()
            new = new_in if in_place else np.zeros(shape, dst)
            green._run(new_in, tables, new)
            assert np.array_equal(new, ref), (shape, flow, src, dst, in_place)
            if not in_place:
                assert np.array_equal(new_in, a)  # the input is left alone


def test_integer_x_pass_takes_the_bands(monkeypatch):
    """The comparison above is not of the gathered kernel with itself: with OpenCV's
    transposes made to do nothing, an integer x pass leaves its output unwritten."""
    monkeypatch.setattr(green, "_transpose", lambda src, dst: None)
    image = np.arange(40 * 30 * 3, dtype=np.uint8).reshape(40, 30, 3)
    out = np.full(image.shape, 7.0, np.float32)
    green._run(image, green._tables(30, Flow1D(2.0), np.dtype(np.float32)), out)
    assert (out == 7.0).all()
    floats = image.astype(np.float32)  # float input keeps the gathered kernel
    green._run(floats, green._tables(30, Flow1D(2.0), np.dtype(np.float32)), out)
    assert not (out == 7.0).all()
