"""The separable Green's filter inside a box of the frame, at the cost of what that box depends on.

A pass of :func:`motionfx.engine.green.green_filter` sweeps every line from its start (the fixed
point of an expansion, the upstream border of a contraction or a uniform flow) downstream, and
the damped-sinusoid kernel never reaches zero: an output sample depends on every input sample
between its sweep's start and itself. No finite margin around a box is therefore exact. What is
exact is the box's *dependency box*: along each axis, the box's interval grown to take in the
start (and the two samples a start at the fixed point interpolates) of every sweep that reaches
the box. Filtering that window with the whole line's coefficient tables, restricted to the
window's positions (the same numbers, not tables rebuilt for a shorter line, whose fixed point
would be rounded differently), gives the box bit for bit.

For a region near a zoom's centre the dependency box is little more than the region; for one far
from it, it stretches to the centre (and for a drift, to the upstream border).
"""

from __future__ import annotations

import numpy as np

from .flow import Flow1D
from .green import _kernel_input, _run, _tables
from .imaging import check_image, row_flow, work_dtype

Box = tuple[slice, slice]


def _sweeps_into(tables: tuple, lo: int, hi: int) -> tuple[int, int, list[int]]:
    """The window [a, b) of positions that outputs lo…hi−1 of a pass depend on, and the sweeps
    that reach lo…hi−1 (the others are left out of the window's pass)."""
    order, _, start, ends, _, _ = tables
    a, b, keep = lo, hi, []
    for s in range(len(start) - 1):
        pos = order[start[s] : start[s + 1]]
        if pos.size and ((pos >= lo) & (pos < hi)).any():
            keep.append(s)
            first = int(pos[0])
            a = min(a, first, int(ends[0, s]), int(ends[1, s]))
            b = max(b, first + 1, int(ends[0, s]) + 1, int(ends[1, s]) + 1)
    return a, b, keep


def _restricted(tables: tuple, a: int, b: int, keep: list[int]) -> tuple[np.ndarray, ...]:
    """The tables of a pass over positions a…b−1 only (renumbered from 0): the kept sweeps'
    entries inside the window, which are a prefix of each (every kept sweep starts inside)."""
    order, coef, start, ends, sweep, copy = tables
    idx, lengths = [], []
    for s in keep:
        pos = order[start[s] : start[s + 1]]
        inside = (pos >= a) & (pos < b)
        n_in = int(inside.sum())
        if not inside[:n_in].all():  # cannot happen for an interval holding the start
            raise AssertionError("a sweep's entries inside the window are not a prefix")
        idx.append(np.arange(start[s], start[s] + n_in, dtype=np.int64))
        lengths.append(n_in)
    sel = np.concatenate(idx) if idx else np.zeros(0, np.int64)
    k = np.array(keep, np.int64)
    kept_copy = copy[(copy >= a) & (copy < b)]
    out = tuple(
        np.ascontiguousarray(t)
        for t in (
            order[sel] - a,
            coef[:, sel],
            np.concatenate(([0], np.cumsum(lengths))).astype(np.int64),
            ends[:, k] - a,
            sweep[:, k],
            kept_copy - a,
        )
    )
    # read-only, as green's cached tables are: the kernels then run the specialisations
    # warmup() compiled (a writeable table is another numba type, compiled at first use)
    for t in out:
        t.setflags(write=False)
    return out


def _moves(shape: tuple[int, ...], x: Flow1D | None, y: Flow1D | None) -> list:
    """(flow in array coordinates, axis) of each moving axis, x first, as green_filter has them."""
    moves = []
    if x is not None and not x.is_identity:
        moves.append((x, 1))
    if y is not None and not y.is_identity:
        moves.append((row_flow(y, shape[0]), 0))
    return moves


def dependency_box(shape: tuple[int, ...], x: Flow1D | None, y: Flow1D | None, box: Box) -> Box:
    """The (rows, columns) of the input that ``green_filter(image, x, y)[box]`` depends on.

    Parameters
    ----------
    shape : tuple
        The frame's shape (H, W[, C]).
    x, y : Flow1D or None
        The flows, as :func:`motionfx.engine.green.green_filter` takes them.
    box : (slice, slice)
        Rows and columns (steps of 1, within the frame) of the outputs wanted.

    Returns
    -------
    (slice, slice)
        The box grown along each moving axis to the start of every sweep that reaches it
        (the fixed point of an expansion, the upstream border otherwise; see the module's
        note); the box itself on an axis that does not move.

    Examples
    --------
    A zoom about the centre of a 100-pixel-wide frame: a box right of the centre depends on
    the columns from the centre to it, not on the rest of the line.

    >>> from motionfx import Flow1D
    >>> from motionfx.engine.window import dependency_box
    >>> zoom = Flow1D.from_fixed_point(-5.0, 50.0)
    >>> dependency_box((10, 100), zoom, None, (slice(2, 4), slice(70, 80)))
    (slice(2, 4, None), slice(50, 80, None))
    """
    rows, cols = (slice(*s.indices(shape[i])[:2]) for i, s in enumerate(box))
    span = [rows, cols]
    for flow, axis in _moves(shape, x, y):
        tables = _tables(shape[axis], flow, np.dtype(np.float64))
        a, b, _ = _sweeps_into(tables, span[axis].start, span[axis].stop)
        span[axis] = slice(a, b)
    return span[0], span[1]


def green_filter_box(
    image: np.ndarray, x: Flow1D | None = None, y: Flow1D | None = None, box: Box | None = None
) -> np.ndarray:
    """``green_filter(image, x, y)[box]``, bit for bit, computed on the box's dependency box.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64 (as for green_filter).
    x, y : Flow1D, optional
        The flows of eq. (22), as for :func:`motionfx.engine.green.green_filter`.
    box : (slice, slice), optional
        Rows and columns of the outputs wanted (default: the whole frame).

    Returns
    -------
    ndarray
        The filtered box, of the image's dtype. Each pass runs on the window
        :func:`dependency_box` gives, with the whole line's coefficient tables restricted to
        it, so every output is computed by the same operations in the same order as in the
        whole-frame filter; the cost is that window's area, not the frame's.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import Flow1D, green_filter
    >>> from motionfx.engine.window import green_filter_box
    >>> img = np.random.default_rng(0).integers(0, 256, (60, 80, 3), dtype=np.uint8)
    >>> x, y = Flow1D.from_fixed_point(-3.0, 40.0), Flow1D(2.5)
    >>> box = (slice(10, 20), slice(50, 70))
    >>> bool(np.array_equal(green_filter_box(img, x, y, box), green_filter(img, x, y)[box]))
    True
    """
    image = check_image(image)
    if box is None:
        box = (slice(None), slice(None))
    rows, cols = (slice(*s.indices(image.shape[i])[:2]) for i, s in enumerate(box))
    if rows.stop <= rows.start or cols.stop <= cols.start:
        return image[rows, cols].copy()
    moves = _moves(image.shape, x, y)
    if not moves:
        return image[rows, cols].copy()
    work = np.dtype(np.float64 if image.dtype == np.float64 else np.float32)
    want = [rows, cols]
    plans = []
    for flow, axis in moves:
        tables = _tables(image.shape[axis], flow, work)
        a, b, keep = _sweeps_into(tables, want[axis].start, want[axis].stop)
        plans.append((axis, a, b, _restricted(tables, a, b, keep)))
    # the window each pass reads: the first along its axis's dependency and, across it, what
    # the later pass depends on; the later pass then reads the first's output in the box only
    span = [rows, cols]
    for axis, a, b, _ in plans:
        span[axis] = slice(a, b)
    current = _kernel_input(image[span[0], span[1]])
    for k, (axis, a, _b, tables) in enumerate(plans):
        last = k == len(plans) - 1
        dtype = image.dtype if last or image.dtype.kind == "f" else work_dtype(image.dtype)
        shape = current.shape
        outer = int(np.prod(shape[:axis], dtype=np.int64))
        inner = int(np.prod(shape[axis + 1 :], dtype=np.int64))
        # positions of sweeps that miss the box are not written: zeros, then cut away below
        out = np.zeros(shape, dtype)
        _run(current.reshape(outer, shape[axis], inner), tables, out.reshape(outer, -1, inner))
        # keep only the outputs wanted along this axis (the rest is not the frame's filter)
        lo = want[axis].start - a
        cut: list[slice] = [slice(None), slice(None)]
        cut[axis] = slice(lo, lo + want[axis].stop - want[axis].start)
        current = out[cut[0], cut[1]]
        if not last:
            current = np.ascontiguousarray(current)
    return current if current.base is None else current.copy()
