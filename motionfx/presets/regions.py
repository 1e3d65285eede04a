"""Regions: where a preset's (or a layer's) effect applies, and the mask that says so.

A region is one shape in the preset's reference coordinates and the paper's frame (origin at
the bottom-left pixel's centre, x to the right, y up, pixel centres at integers: pixel
(row r, column c) of an H-row image is (x, y) = (c, H − 1 − r), as in
:mod:`motionfx.engine.imaging`): ``ellipse: [cx, cy, rx, ry]``, ``rect: [x, y, w, h]`` (the pixels
x..x+w−1, y..y+h−1: (x, y) is the bottom-left pixel, w and h pixel counts), ``polygon:
[[x, y], ...]`` (simple, at least 3 points) or ``mask: file.png`` (white = effect, a grey level
a partial effect, black none), with an optional ``feather`` in reference pixels.

On an image of another size every position is scaled as the flows' fixed points are, as a
pixel centre: p' = (p + ½)·s − ½ with s = W/W_ref along x and H/H_ref along y (a rect's edges,
half a pixel outside its first and last pixel centres, the same way), lengths (radii) by s, the
feather by the geometric mean of the two scales, and a mask image (which must be
``reference_size`` exactly: another size is refused when the preset loads) is resized with area
averaging (shrinking) or bilinear interpolation (enlarging), which align pixel centres alike.

:func:`region_mask` rasterises a region at a size: float32 in [0, 1], exactly 1 inside the
shape (or the mask's white), exactly 0 farther than the feather from it.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from yaml.nodes import Node, SequenceNode

from .fields import MAX_REFERENCE_SIDE, _choice, _describe, _is_null, _keys, _number, _string
from .loading import _Doc

if TYPE_CHECKING:  # NumPy is imported where a mask is made: `--version` needs none
    import numpy as np

#: The shapes a region may be, one per region.
SHAPES = ("ellipse", "rect", "polygon", "mask")
#: Most corners of a polygon (the self-intersection check is quadratic in them).
MAX_POLYGON_POINTS = 256
#: A mask is held as float32 at ``reference_size``: at most this many pixels per mask (64 MB;
#: 4096 x 4096) and in sum over a preset's masks (256 MB), checked before any is decoded (one
#: 302 kB PNG of 16384 x 16384 took 3.4 GB; 16 of them ended in a MemoryError).
MAX_MASK_PIXELS = 4096 * 4096
MAX_MASK_PIXELS_TOTAL = 4 * MAX_MASK_PIXELS
_REGION_KEYS = (*SHAPES, "feather", "coords")
#: ``coords``: ``paper`` (default: y up from the bottom pixel's centre) or ``image`` (as image
#: editors and ``camera: center`` give them: (0, 0) the top-left corner, y down).
COORDS = ("paper", "image")
# A coordinate this far beyond the image's edge (rounding of a printed value) still counts as
# inside.
_EDGE_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Region:
    """A validated region (module docstring: coordinates, scaling, feather).

    Attributes
    ----------
    shape : {'ellipse', 'rect', 'polygon', 'mask'}
    values : tuple of float
        ``ellipse``: (cx, cy, rx, ry); ``rect``: (x, y, w, h); ``polygon``: the corners
        flattened, (x0, y0, x1, y1, ...); ``mask``: empty.
    feather : float
        Reference pixels over which the mask falls from 1 to 0 outside the shape.
    path : Path or None
        The mask image (``mask`` only), absolute.
    mask : ndarray or None
        The mask image as float32 in [0, 1], ``reference_size`` (``mask`` only).
    line : int
        The region's line in the preset file.

    Examples
    --------
    >>> from motionfx.presets.regions import Region, region_mask
    >>> eye = Region("ellipse", (4.0, 2.0, 2.0, 1.0))
    >>> mask = region_mask(eye, (9, 5), (9, 5))       # rows top-down: y = 4, 3, 2, 1, 0
    >>> mask.astype(int)
    array([[0, 0, 0, 0, 0, 0, 0, 0, 0],
           [0, 0, 0, 0, 1, 0, 0, 0, 0],
           [0, 0, 1, 1, 1, 1, 1, 0, 0],
           [0, 0, 0, 0, 1, 0, 0, 0, 0],
           [0, 0, 0, 0, 0, 0, 0, 0, 0]])
    """

    shape: str
    values: tuple[float, ...]
    feather: float = 0.0
    path: Path | None = None
    mask: np.ndarray | None = field(default=None, repr=False)
    line: int = 0

    @property
    def points(self) -> list[tuple[float, float]]:
        """A polygon's corners as (x, y) pairs."""
        return list(zip(self.values[0::2], self.values[1::2]))

    def describe(self) -> str:
        """One line for ``motionfx show``: the shape, its values and the feather."""
        if self.shape == "mask":
            what = f"mask {self.path.name if self.path else '?'}"
        elif self.shape == "polygon":
            what = f"polygon of {len(self.values) // 2} points"
        else:
            what = f"{self.shape} [{', '.join(f'{v:g}' for v in self.values)}]"
        return f"{what}, feather {self.feather:g}"


def region_mask(
    region: Region, size: tuple[int, int], reference_size: tuple[int, int]
) -> np.ndarray:
    """The region's mask on an image of ``size`` (W, H): float32 H×W in [0, 1].

    1 inside the shape (a pixel is inside when its centre is), 0 outside it and its feather,
    and between them, over ``feather`` pixels (scaled), a smoothstep of the distance to the
    shape: w = s²(3 − 2s), s = 1 − d/feather, d the Euclidean distance from the pixel's
    centre to the nearest pixel inside (exact, rounded to float32). A mask image gives its
    own grey levels inside, and the feather ramps from its non-black pixels.
    """
    import cv2
    import numpy as np

    width, height = size
    ref_w, ref_h = reference_size
    sx, sy = width / ref_w, height / ref_h
    full = np.zeros((height, width), np.float32)
    # Only a window of the frame is computed, every pixel of it by the same arithmetic as on
    # the whole frame (the same x and y, the same expressions), the rest left 0: the shape's
    # bounding box with a margin, and for a feather that box grown by the feather. Beyond it
    # every pixel is farther than the feather from the shape, so 0; inside it the exact
    # distance transform (motionfx.engine.distance) gives the whole frame's distances, since
    # every pixel of the shape is in the box. 16 feathered 1 % ellipses at 1080p took 2.2 s
    # on the whole frame with OpenCV's transform, whose distances also changed from call to
    # call.
    if region.shape == "mask":
        if region.mask is None:
            raise ValueError("a mask region has no mask image")
        mask = region.mask
        if mask.shape != (height, width):
            shrink = width * height < mask.shape[0] * mask.shape[1]
            mask = cv2.resize(
                mask, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
            )
        full = np.clip(mask, 0.0, 1.0).astype(np.float32)
        rows, cols = np.nonzero(full > 0.0)
        box = (
            (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)
            if rows.size
            else (0, 0, 0, 0)
        )
    else:
        box = _pixel_box(region, width, height, sx, sy)
        c0, r0, c1, r1 = box
        if c1 > c0 and r1 > r0:
            full[r0:r1, c0:c1] = _shape_mask(region, box, width, height, sx, sy)
    feather = region.feather * math.sqrt(sx * sy)
    c0, r0, c1, r1 = box
    if feather > 0.0 and c1 > c0 and r1 > r0:
        from ..engine.distance import distance_to_zero

        grow = math.ceil(feather) + 2 if math.isfinite(feather) else max(width, height)
        c0, r0 = max(0, c0 - grow), max(0, r0 - grow)
        c1, r1 = min(width, c1 + grow), min(height, r1 + grow)
        mask = full[r0:r1, c0:c1]
        outside = (mask <= 0.0).astype(np.uint8)
        if outside.all():
            return full
        # the exact distance rounded to float32, as OpenCV's transform gave it where it was
        # exact (the bundled presets' masks kept), then in float64: a feather too small for
        # float32 (1e-50 px) would divide by zero
        distance = distance_to_zero(outside).astype(np.float32)
        s = np.clip(1.0 - distance.astype(np.float64) / feather, 0.0, 1.0)
        ramp = (s * s * (3.0 - 2.0 * s)).astype(np.float32)
        mask[...] = np.maximum(mask, np.where(outside.astype(bool), ramp, 0.0))
    return full


def _pixel_box(
    region: Region, width: int, height: int, sx: float, sy: float
) -> tuple[int, int, int, int]:
    """(col0, row0, col1, row1): the pixels of a ``width`` × ``height`` image (scales sx, sy
    from the reference) that can be inside the shape, with a 2-pixel margin against rounding;
    the whole image when a bound is not finite."""
    if region.shape == "ellipse":
        cx, cy, rx, ry = region.values
        cx, cy = (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5
        lo_x, hi_x, lo_y, hi_y = cx - rx * sx, cx + rx * sx, cy - ry * sy, cy + ry * sy
    elif region.shape == "rect":
        x, y, w, h = region.values
        lo_x, hi_x, lo_y, hi_y = x * sx - 0.5, (x + w) * sx - 0.5, y * sy - 0.5, (y + h) * sy - 0.5
    else:
        xs = [(px + 0.5) * sx - 0.5 for px in region.values[0::2]]
        ys = [(py + 0.5) * sy - 0.5 for py in region.values[1::2]]
        lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
    bounds = (lo_x, hi_x, lo_y, hi_y)
    if not all(math.isfinite(b) and abs(b) < 1e9 for b in bounds):
        return 0, 0, width, height
    # paper y (up from the bottom row's centre) to rows: row = height - 1 - y
    c0, c1 = math.floor(lo_x) - 2, math.ceil(hi_x) + 3
    r0, r1 = math.floor(height - 1 - hi_y) - 2, math.ceil(height - 1 - lo_y) + 3
    return max(0, c0), max(0, r0), min(width, c1), min(height, r1)


def _shape_mask(
    region: Region, box: tuple[int, int, int, int], width: int, height: int, sx: float, sy: float
) -> np.ndarray:
    """The shape's 0/1 mask over the pixels ``box`` (col0, row0, col1, row1) of the image."""
    import cv2
    import numpy as np

    c0, r0, c1, r1 = box
    x = np.arange(width, dtype=np.float64)[None, c0:c1]
    y = (height - 1 - np.arange(height, dtype=np.float64))[r0:r1, None]  # the paper's y up
    if region.shape == "ellipse":
        cx, cy, rx, ry = region.values
        cx, cy = (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5  # pixel centres, as x_U
        # a radius far below a pixel overflows the quotient to inf: outside, as it should be
        with np.errstate(over="ignore"):
            inside = ((x - cx) / (rx * sx)) ** 2 + ((y - cy) / (ry * sy)) ** 2 <= 1.0
        return inside.astype(np.float32)
    if region.shape == "rect":
        rx0, ry0, rw, rh = region.values
        # the pixels x..x+w-1, y..y+h-1 span [x - 1/2, x + w - 1/2) (and along y), edges
        # scaled as e' = (e + 1/2)·s - 1/2: a pixel centre c is inside when c + 1/2 is in
        # [x·s, (x + w)·s); integers give w x h pixels at s = 1
        inside_x = (x + 0.5 >= rx0 * sx) & (x + 0.5 < (rx0 + rw) * sx)
        inside_y = (y + 0.5 >= ry0 * sy) & (y + 0.5 < (ry0 + rh) * sy)
        return (inside_x & inside_y).astype(np.float32)
    shift = 8  # sub-pixel corners: 1/256 px
    corners = np.array(
        [[(px + 0.5) * sx - 0.5, height - 0.5 - (py + 0.5) * sy] for px, py in region.points],
        dtype=np.float64,
    )
    # fixed point, then moved by whole pixels into the box (the raster moves with them)
    points = np.round(corners * (1 << shift)).astype(np.int64) - np.array([c0, r0]) * (1 << shift)
    canvas = np.zeros((r1 - r0, c1 - c0), np.uint8)
    cv2.fillPoly(canvas, [points.astype(np.int32)], 1, shift=shift)
    return canvas.astype(np.float32)


# --------------------------------------------------------------------------------------------
# Parsing


def parse_region(
    doc: _Doc, node: Node, field: str, reference_size: tuple[int, int], folder: Path
) -> Region:
    """The ``region`` mapping at ``node``: exactly one shape and an optional feather, checked
    to lie inside the reference image (``folder``: where a mask path is relative to)."""
    keys = _keys(doc, node, field, _REGION_KEYS, what="a region: a mapping")
    shapes = [key for key in SHAPES if key in keys]
    if len(shapes) != 1:
        given = f"got {', '.join(shapes)}" if shapes else "got none"
        raise doc.error(node, field, f"give exactly one shape: {', '.join(SHAPES)} ({given})")
    shape = shapes[0]
    shape_node = keys[shape][1]
    shape_field = f"{field}.{shape}"
    feather = 0.0
    if "feather" in keys:
        feather_node = keys["feather"][1]
        feather = _number(doc, feather_node, f"{field}.feather")
        if not 0.0 <= feather <= MAX_REFERENCE_SIDE:
            raise doc.error(
                feather_node,
                f"{field}.feather",
                f"{feather:g} is not a width in pixels (allowed: 0 to {MAX_REFERENCE_SIDE})",
            )
    line = node.start_mark.line + 1
    width, height = reference_size
    if shape == "mask":
        path, mask = _mask(doc, shape_node, shape_field, reference_size, folder)
        return Region("mask", (), feather, path, mask, line)
    if shape == "polygon":
        values = _polygon(doc, shape_node, shape_field)
    else:
        values = _numbers(doc, shape_node, shape_field, 4)
        a, b, c, d = values
        names = ("rx", "ry") if shape == "ellipse" else ("w", "h")
        for name, value, item in zip(names, (c, d), shape_node.value[2:]):
            if value <= 0.0:
                raise doc.error(item, shape_field, f"{name} = {value:g} must be > 0 (pixels)")
    if "coords" in keys and _choice(doc, keys["coords"][1], f"{field}.coords", COORDS) == "image":
        values = from_image_coords(shape, values, height)
    box = _bounds(shape, values)
    low_x, low_y, high_x, high_y = box
    if not (
        low_x >= -0.5 - _EDGE_SLACK
        and low_y >= -0.5 - _EDGE_SLACK
        and high_x <= width - 0.5 + _EDGE_SLACK
        and high_y <= height - 0.5 + _EDGE_SLACK
    ):
        wholly = high_x < -0.5 or high_y < -0.5 or low_x > width - 0.5 or low_y > height - 0.5
        raise doc.error(
            shape_node,
            shape_field,
            f"the {shape} spans x {low_x:g} to {high_x:g}, y {low_y:g} to {high_y:g}: "
            f"{'wholly' if wholly else 'partly'} outside the {width}x{height} reference image "
            f"(allowed: x -0.5 to {width - 0.5:g}, y -0.5 to {height - 0.5:g}, the pixels' "
            "edges, y up from the bottom row)",
        )
    region = Region(shape, values, feather, None, None, line)
    if not _covers_a_pixel(region, box, reference_size):
        raise doc.error(
            shape_node,
            shape_field,
            f"the {shape} covers no pixel of the {width}x{height} reference image (a pixel is "
            "inside when its centre, at integer x and y, is; allowed: a shape around at least "
            "one pixel centre)",
        )
    return region


#: Largest window rasterised at load time to check that a shape covers a pixel (about 20 ms;
#: 16 layers stay well within the loader's second); a larger shape (its bounding box over a
#: megapixel, so at least 16 px on its shorter side) is taken to cover one.
_CHECKED_PIXELS = 1024 * 1024


def _covers_a_pixel(
    region: Region, box: tuple[float, float, float, float], reference_size: tuple[int, int]
) -> bool:
    """Whether the shape holds at least one pixel centre at the reference size, rasterised
    over its bounding box only."""
    low_x, low_y, high_x, high_y = box
    width, height = reference_size
    x0, y0 = max(0, math.floor(low_x)), max(0, math.floor(low_y))
    x1, y1 = min(width - 1, math.ceil(high_x)), min(height - 1, math.ceil(high_y))
    w, h = x1 - x0 + 1, y1 - y0 + 1
    if w <= 0 or h <= 0:
        return False
    if w * h > _CHECKED_PIXELS:
        return True
    shift = [-x0, -y0, 0.0, 0.0] if region.shape in ("ellipse", "rect") else [-x0, -y0]
    values = tuple(v + shift[i % len(shift)] for i, v in enumerate(region.values))
    window = Region(region.shape, values)
    return bool(region_mask(window, (w, h), (w, h)).any())


def from_image_coords(shape: str, values: tuple[float, ...], height: int) -> tuple[float, ...]:
    """A shape given in image coordinates (x right, y down, (0, 0) the top-left corner of the
    image, a pixel covering [c, c + 1) × [r, r + 1)) in the paper's frame (y up, pixel centres
    on integers): a point (x, y) is (x − ½, H − ½ − y); a rect [x, y, w, h] names its top-left
    pixel, so its bottom-left one is (x, H − y − h).

    Examples
    --------
    >>> from_image_coords("ellipse", (50.0, 10.0, 5.0, 3.0), 100)
    (49.5, 89.5, 5.0, 3.0)
    >>> from_image_coords("rect", (0.0, 0.0, 10.0, 20.0), 100)   # the top-left 10x20 pixels
    (0.0, 80.0, 10.0, 20.0)
    """
    if shape == "ellipse":
        cx, cy, rx, ry = values
        return cx - 0.5, height - 0.5 - cy, rx, ry
    if shape == "rect":
        x, y, w, h = values
        return x, height - y - h, w, h
    return tuple(v - 0.5 if i % 2 == 0 else height - 0.5 - v for i, v in enumerate(values))


def _bounds(shape: str, values: tuple[float, ...]) -> tuple[float, float, float, float]:
    """(x min, y min, x max, y max) of a shape in reference coordinates (the pixels' edges
    for a rect)."""
    if shape == "ellipse":
        cx, cy, rx, ry = values
        return cx - rx, cy - ry, cx + rx, cy + ry
    if shape == "rect":
        x, y, w, h = values
        return x - 0.5, y - 0.5, x + w - 0.5, y + h - 0.5
    xs, ys = values[0::2], values[1::2]
    return min(xs), min(ys), max(xs), max(ys)


def _numbers(doc: _Doc, node: Node, field: str, count: int) -> tuple[float, ...]:
    if not (isinstance(node, SequenceNode) and len(node.value) == count):
        raise doc.error(node, field, f"must be a list of {count} numbers, got {_describe(node)}")
    return tuple(_number(doc, item, f"{field}[{i}]") for i, item in enumerate(node.value))


def _polygon(doc: _Doc, node: Node, field: str) -> tuple[float, ...]:
    if not isinstance(node, SequenceNode) or len(node.value) < 3:
        got = f"{len(node.value)} points" if isinstance(node, SequenceNode) else _describe(node)
        raise doc.error(node, field, f"must be a list of at least 3 points [x, y], got {got}")
    if len(node.value) > MAX_POLYGON_POINTS:
        raise doc.error(
            node,
            field,
            f"{len(node.value)} points is more than {MAX_POLYGON_POINTS} (allowed: 3 to "
            f"{MAX_POLYGON_POINTS}; use a mask image for a finer outline)",
        )
    points = [_numbers(doc, item, f"{field}[{i}]", 2) for i, item in enumerate(node.value)]
    area = 0.5 * sum(
        x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1])
    )
    if not abs(area) > 0.0:
        raise doc.error(node, field, "the polygon is empty (zero area: its points are on one line)")
    crossing = _self_intersection(points)
    if crossing is not None:
        i, j = crossing
        raise doc.error(
            node.value[i],
            field,
            f"the polygon intersects itself: edge {i}-{(i + 1) % len(points)} crosses edge "
            f"{j}-{(j + 1) % len(points)} (allowed: a simple polygon, its edges meeting only "
            "at shared corners)",
        )
    return tuple(v for point in points for v in point)


def _self_intersection(points: list[tuple[float, ...]]) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges that touch or cross, as edge indices; None for a
    simple polygon. Adjacent edges may not fold back onto each other either."""
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            adjacent = j == i + 1 or (i == 0 and j == n - 1)
            (a, b), (c, d) = edges[i], edges[j]
            if adjacent:
                shared, p, q = (b, a, d) if j == i + 1 else (a, b, c)
                # folding back: the two edges are collinear and overlap beyond the corner
                if _cross(shared, p, q) == 0.0 and _dot(shared, p, q) > 0.0:
                    return i, j
                continue
            if (  # bounding boxes apart: they cannot touch (most pairs, checked fast)
                max(a[0], b[0]) < min(c[0], d[0])
                or max(c[0], d[0]) < min(a[0], b[0])
                or max(a[1], b[1]) < min(c[1], d[1])
                or max(c[1], d[1]) < min(a[1], b[1])
            ):
                continue
            if _segments_touch(a, b, c, d):
                return i, j
    return None


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _dot(o, a, b) -> float:
    return (a[0] - o[0]) * (b[0] - o[0]) + (a[1] - o[1]) * (b[1] - o[1])


def _on_segment(p, q, r) -> bool:
    """r, collinear with p and q, lies within their bounding box."""
    return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])


def _segments_touch(a, b, c, d) -> bool:
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return (
        (d1 == 0 and _on_segment(c, d, a))
        or (d2 == 0 and _on_segment(c, d, b))
        or (d3 == 0 and _on_segment(a, b, c))
        or (d4 == 0 and _on_segment(a, b, d))
    )


def _mask(
    doc: _Doc, node: Node, field: str, reference_size: tuple[int, int], folder: Path
) -> tuple[Path, np.ndarray]:
    """The mask image: a regular, readable image file of ``reference_size`` (another size is
    refused), relative to the preset's folder; its grey levels (BGR to grey by OpenCV's
    luma weights, alpha ignored) scaled to [0, 1]."""
    import cv2
    import numpy as np

    from ..engine.imaging import full_scale
    from ..errors import InputError
    from ..io.images import read_image

    text = _string(doc, node, field)
    try:
        path = (folder / text).resolve()
        st = os.stat(path)
    except FileNotFoundError:
        raise doc.error(
            node,
            field,
            f"no such image file: {folder / text} (the path is relative to the preset's folder)",
        ) from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise doc.error(node, field, f"not a usable path ({reason})") from None
    if not stat.S_ISREG(st.st_mode):
        raise doc.error(
            node, field, f"{path}: is not a regular file (a folder, device or FIFO); give an image"
        )
    width, height = reference_size
    if width * height > MAX_MASK_PIXELS:
        raise doc.error(
            node,
            field,
            f"a mask at reference_size {width}x{height} is {width * height} pixels, more than "
            f"{MAX_MASK_PIXELS} (a mask is scaled to the input: draw it smaller, with a "
            "reference_size to match)",
        )
    total = doc.mask_pixels + width * height
    if total > MAX_MASK_PIXELS_TOTAL:
        raise doc.error(
            node,
            field,
            f"the preset's masks are {total} pixels in sum, more than {MAX_MASK_PIXELS_TOTAL}",
        )
    doc.mask_pixels = total
    try:
        image = read_image(path, max_pixels=width * height)
    except InputError as exc:
        raise doc.error(node, field, f"not a usable mask image: {exc}") from None
    if (image.shape[1], image.shape[0]) != (width, height):
        raise doc.error(
            node,
            field,
            f"{path.name} is {image.shape[1]}x{image.shape[0]}, not the preset's "
            f"reference_size {width}x{height} (a mask is never resized when loaded: make it "
            "that size)",
        )
    scale = full_scale(image.dtype)
    if image.ndim == 3:
        colour = image[..., :3] if image.shape[2] >= 3 else image[..., :1]
        if colour.shape[2] == 3:
            gray = cv2.cvtColor(colour.astype(np.float32), cv2.COLOR_BGR2GRAY)
        else:
            gray = colour[..., 0].astype(np.float32)
    else:
        gray = image.astype(np.float32)
    mask = np.clip(gray / scale, 0.0, 1.0).astype(np.float32)
    if not (mask > 0.0).any():
        raise doc.error(node, field, f"{path.name} is black everywhere: the region is empty")
    return path, mask


def optional_region(
    doc: _Doc, node: Node | None, field: str, reference_size: tuple[int, int], folder: Path
) -> Region | None:
    """``parse_region`` for a ``region`` key that may be absent or null."""
    if node is None or _is_null(node):
        return None
    return parse_region(doc, node, field, reference_size, folder)
