"""The x pass on integer input by transposed bands (engine.green._run_bands) is bit-identical
to the gathered kernel it replaced (engine.green._sweep_outer, still compiled and used for
float input), for every integer dtype pair of KERNEL_DTYPES, 1 to 5 channels, in place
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
SHAPES = [(70, 41, 3), (50, 40, 1), (30, 20, 4), (1, 17, 3), (5, 1, 3), (21, 9, 2), (9, 11, 5)]
PAIRS = [d for d in green.KERNEL_DTYPES if d[0].kind == "u"]


def _data(rng, shape, dtype):
    return rng.integers(0, np.iinfo(dtype).max + 1, shape).astype(dtype)


@pytest.mark.parametrize("src, dst, work", PAIRS, ids=lambda d: str(d))
def test_bands_bit_identical_to_gathered(src, dst, work, monkeypatch):
    monkeypatch.setattr(green, "_BAND_SAMPLES", 0)  # small arrays by bands too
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
    transposes made to do nothing, an integer x pass leaves its output unwritten; so does
    one of a real size (above ``_BAND_SAMPLES``) unpatched, while a small one and float input
    keep the gathered kernel."""
    monkeypatch.setattr(green, "_transpose", lambda src, dst: None)
    tables = green._tables(30, Flow1D(2.0), np.dtype(np.float32))
    for lines, banded in ((400, True), (4, False)):
        image = (np.arange(lines * 30 * 3) % 251).astype(np.uint8).reshape(lines, 30, 3)
        assert (image.size >= green._BAND_SAMPLES) == banded
        out = np.full(image.shape, 7.0, np.float32)
        green._run(image, tables, out)
        assert (out == 7.0).all() == banded
        out[...] = 7.0
        green._run(image.astype(np.float32), tables, out)  # float input: gathered
        assert not (out == 7.0).all()
