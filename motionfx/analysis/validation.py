"""Numerical validation of a synthesized motion: the paper's appendix, Tables 1–6, redone.

A frame is rendered from the input, the affine flow from (input, frame) is estimated
(:func:`motionfx.analysis.estimate.estimate_affine`) and set beside the flow that made the frame.
:func:`validation_report` does this for the paper's six cases, with the Green's filter and
with the exact warp, beside the paper's own published estimates, and checks the project's
estimator against two measures that share no code with it: OpenCV's ECC alignment
(:func:`ecc_affine`, ``cv2.findTransformECC`` with ``MOTION_AFFINE``) and, for the two
figures on a black background, the displacement of the silhouette's edges
(:func:`edge_shifts`), which assumes no motion model at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..engine.flow import Flow1D
from ..presets import DATA_DIR, FrameFlow
from .estimate import PAPER_TABLES, AffineParams, estimate_affine, paper_estimate, validation_table


def given_parameters(frame: FrameFlow) -> dict[str, float]:
    """The six parameters of eq. (16) of a separable frame: u2 = v1 = 0 (eq. 22)."""
    x, y = frame.x, frame.y
    return {
        "u0": x.u0 if x else 0.0,
        "u1": x.u1 if x else 0.0,
        "u2": 0.0,
        "v0": y.u0 if y else 0.0,
        "v1": 0.0,
        "v2": y.u1 if y else 0.0,
    }


def validate_frame(
    image: np.ndarray,
    frame: FrameFlow,
    method: str = "green",
    options: dict | None = None,
    centre=None,
    *,
    n_frames: int = 1,
    paper: dict | None = None,
) -> tuple[AffineParams, list[dict]]:
    """Render ``frame`` (of a schedule of ``n_frames``) of ``image`` with ``method``, estimate
    its flow, compare with the frame's flows (and ``paper``'s estimate, if given).

    Returns the estimate and the rows of :func:`motionfx.analysis.estimate.validation_table`.
    """
    from ..rendering.pipeline import render_frame

    rendered = render_frame(image, frame, method, n_frames, options)
    estimate = estimate_affine(image, rendered, centre=centre)
    return estimate, validation_table(estimate, given_parameters(frame), paper)


@dataclass(frozen=True)
class Case:
    """One of the paper's validation cases: a sample and the flows of the frame it checked."""

    key: str  # key of PAPER_TABLES
    title: str
    sample: str  # relative to the package's data folder (DATA_DIR)
    x: Flow1D | None
    y: Flow1D | None


#: The paper's six cases (Tables 1–6) with the flows the bundled presets use for that frame.
#: Where the paper's printed u1 disagrees with u0 and x_U by more than 5 % (zoom-out's
#: frame 3), u0 and x_U, its independent parameters, are used, as in the presets.
CASES = (
    Case(
        "zoom-out",
        "Zoom-out, Fig. 13 frame 3 (Table 1)",
        "samples/zoom.png",
        Flow1D.from_fixed_point(3, 64),
        Flow1D.from_fixed_point(3, 64),
    ),
    Case(
        "zoom-in",
        "Zoom-in, Fig. 14 frame 2 (Table 2)",
        "samples/zoom.png",
        Flow1D.from_fixed_point(-2, 64),
        Flow1D.from_fixed_point(-2, 64),
    ),
    Case(
        "funny-eye",
        "Funny eye, Fig. 16 frame 2 (Table 3)",
        "samples/eye.png",
        Flow1D.from_fixed_point(-2, 92),
        Flow1D.from_fixed_point(2, 78),
    ),
    Case(
        "heart",
        "Pulsating heart, Fig. 12 frame 3 (Table 4)",
        "samples/heart.png",
        Flow1D.from_fixed_point(2, 137),
        None,
    ),
    Case(
        "ball",
        "Deforming ball, Fig. 15 frame 2 (Table 5)",
        "samples/ball.png",
        Flow1D.from_fixed_point(-16, 56),
        None,
    ),
    Case(
        "extra",
        "Additional test, Fig. 17 (Table 6)",
        "samples/zoom.png",
        Flow1D.from_fixed_point(2, 64),
        None,
    ),
)


# --------------------------------------------------------------------------------------
# Independent measures (OpenCV's ECC; silhouette edges): no code shared with estimate.py


def _gray(image: np.ndarray) -> np.ndarray:
    """float32 gray in [0, 1] (integers scaled by their full range, floats as they are)."""
    image = np.asarray(image)
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(image.dtype, 1.0)
    gray = image.astype(np.float32) / np.float32(scale)
    if gray.ndim == 3:
        gray = np.asarray(cv2.cvtColor(np.ascontiguousarray(gray[..., :3]), cv2.COLOR_BGR2GRAY))
    return gray


def _paper_parameters(forward: np.ndarray, height: int) -> dict[str, float]:
    """The six parameters of eq. (16) of a 3×3 pixel map (col, row) -> (col', row').

    The paper's frame is x = col, y = H − 1 − row (y up); P below is that change of
    coordinates and its own inverse, so the map in the paper's frame is P·A·P and
    U = x' − x, V = y' − y: the vertical terms change sign (v0 > 0 is up the screen).
    """
    p = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, height - 1.0], [0.0, 0.0, 1.0]])
    m = p @ forward @ p
    return {
        "u0": m[0, 2],
        "u1": m[0, 0] - 1.0,
        "u2": m[0, 1],
        "v0": m[1, 2],
        "v1": m[1, 0],
        "v2": m[1, 1] - 1.0,
    }


def ecc_affine(
    f1: np.ndarray,
    f2: np.ndarray,
    *,
    template: str = "frame",
    levels: int = 3,
    iterations: int = 200,
    eps: float = 1e-8,
    masked: bool = False,
) -> dict[str, float]:
    """The affine flow taking ``f1`` to ``f2`` by OpenCV's ECC (``cv2.findTransformECC``).

    ECC finds the warp W maximising the correlation of template(X) with input(W·X). With
    ``template="frame"`` the template is f2 and W maps the frame's pixels to the input's (the
    inverse of X -> X + U, inverted here); with ``template="input"`` the template is f1 and
    W is the forward map itself. Both give the same flow for an affine warp; for a frame
    that is not one (a Green's frame, blurred and ringing) they differ, which is a measure of
    how far from affine it is. Coarse to fine over ``levels`` ``cv2.pyrDown`` levels (the
    offset doubles at each finer level), no pre-blur (``gaussFiltSize=1``). With ``masked``
    only the template's textured pixels count (:func:`textured_mask`, ECC's ``inputMask``).

    Returns
    -------
    dict
        u0, u1, u2, v0, v1, v2 of eq. (16) in the paper's frame (origin bottom-left, y up).
    """
    if template not in ("frame", "input"):
        raise ValueError(f"template must be 'frame' or 'input', got {template!r}")
    a, b = _gray(f1), _gray(f2)
    ref, moving = (b, a) if template == "frame" else (a, b)
    refs, movings = [ref], [moving]
    for _ in range(levels - 1):
        refs.append(cv2.pyrDown(refs[-1]))
        movings.append(cv2.pyrDown(movings[-1]))
    masks: list[Any] = [textured_mask(r) if masked else None for r in refs]
    warp = np.eye(2, 3, dtype=np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, iterations, eps)
    for level in range(levels - 1, -1, -1):
        if level < levels - 1:
            warp[:, 2] *= 2.0
        # OpenCV's stubs want a mask array beside gaussFiltSize; the function takes None.
        _, found = cv2.findTransformECC(
            refs[level], movings[level], warp, cv2.MOTION_AFFINE, criteria, masks[level], 1
        )
        warp = np.asarray(found, np.float32)
    w = np.vstack([warp.astype(np.float64), [0.0, 0.0, 1.0]])
    return _paper_parameters(np.linalg.inv(w) if template == "frame" else w, a.shape[0])


def textured_mask(gray: np.ndarray, *, radius: int = 2, level: float = 2 / 255) -> np.ndarray:
    """uint8 mask (255) of the pixels of ``gray`` ([0, 1]) whose (2·radius + 1)² neighbourhood
    has a standard deviation above ``level``: texture, not flat background."""
    size = (2 * radius + 1, 2 * radius + 1)
    mean = cv2.blur(gray, size)
    var = cv2.blur(gray * gray, size) - mean * mean
    return np.where(var > level * level, 255, 0).astype(np.uint8)


def dis_affine(f1: np.ndarray, f2: np.ndarray, *, border: int = 8) -> dict[str, float]:
    """The affine flow taking ``f1`` to ``f2``: OpenCV's DIS optical flow (``PRESET_MEDIUM``)
    from f1 to f2, fitted by least squares on f1's textured pixels (:func:`textured_mask`)
    ``border`` pixels or more inside the image.

    DIS assumes no motion model; the fit adds the affine one. Returns u0 … v2 of eq. (16) in
    the paper's frame.
    """
    a, b = _gray(f1), _gray(f2)
    to8 = lambda g: np.clip(np.rint(g * 255.0), 0, 255).astype(np.uint8)  # noqa: E731
    dis: Any = cv2.DISOpticalFlow.create(cv2.DISOpticalFlow_PRESET_MEDIUM)  # stubs want a flow
    # a(p) ≈ b(p + flow(p)), pixels (col, row)
    flow = np.asarray(dis.calc(to8(a), to8(b), None), np.float64)
    grid = np.indices(a.shape, dtype=np.float64)
    rows, cols = grid[0], grid[1]
    keep: np.ndarray = textured_mask(a) > 0
    keep[:border] = keep[-border:] = False
    keep[:, :border] = keep[:, -border:] = False
    design = np.stack([cols[keep], rows[keep], np.ones(int(keep.sum()))], axis=1)
    fx: np.ndarray = np.linalg.lstsq(design, flow[..., 0][keep], rcond=None)[0]
    fy: np.ndarray = np.linalg.lstsq(design, flow[..., 1][keep], rcond=None)[0]
    forward = np.array([[1.0 + fx[0], fx[1], fx[2]], [fy[0], 1.0 + fy[1], fy[2]], [0.0, 0.0, 1.0]])
    return _paper_parameters(forward, a.shape[0])


def _crossings(row: np.ndarray, level: float) -> tuple[float, float]:
    """Outermost positions where ``row`` crosses ``level``, linearly interpolated."""
    above = np.flatnonzero(row >= level)
    i, j = above[0], above[-1]
    return (
        i - 1 + (level - row[i - 1]) / (row[i] - row[i - 1]),
        j + (row[j] - level) / (row[j] - row[j + 1]),
    )


def edge_shifts(
    f1: np.ndarray, f2: np.ndarray, *, level: float = 0.1, half_rows: int = 8
) -> dict[str, float]:
    """How far the left and right edges of a figure on a black background move, f1 -> f2.

    On the 2·``half_rows`` + 1 rows around the figure's widest row in f1, the outermost
    crossings of ``level`` × f1's maximum (gray) are found in both frames; no motion model is
    assumed. Returns the edges' mean x in f1 (``x_left``, ``x_right``, paper's frame) and
    the min and max of their shifts (``left_min``, ``left_max``, ``right_min``,
    ``right_max``, pixels, + = rightwards).
    """
    a, b = _gray(f1), _gray(f2)
    threshold = level * float(a.max())
    widest = int(np.argmax((a >= threshold).sum(axis=1)))
    rows = range(max(widest - half_rows, 0), min(widest + half_rows + 1, a.shape[0]))
    e = np.array([_crossings(a[r], threshold) + _crossings(b[r], threshold) for r in rows])
    left, right = e[:, 2] - e[:, 0], e[:, 3] - e[:, 1]
    return {
        "x_left": float(e[:, 0].mean()),
        "x_right": float(e[:, 1].mean()),
        "left_min": float(left.min()),
        "left_max": float(left.max()),
        "right_min": float(right.min()),
        "right_max": float(right.max()),
    }


# --------------------------------------------------------------------------------------
# The report


def _fmt(value: float | None, digits: int = 6) -> str:
    return "–" if value is None else f"{value:.{digits}g}"


def _err(error: float, kind: str) -> str:
    return f"{100 * error:.1f} %" if kind == "relative" else f"{error:.3g} (abs.)"


def _signed(value: float, reference: float) -> str:
    """Relative error with its sign (+ = larger magnitude than the input), or absolute."""
    if reference == 0:
        return f"{abs(value):.3g} (abs.)"
    return f"{100 * (abs(value) - abs(reference)) / abs(reference):+.1f} %"


#: How far OpenCV's code path (``cv2.setUseOptimized``) moves an estimate: relative, absolute
#: (tests/test_reproducible.py).
_DISPATCH_RELATIVE = 1e-3
_DISPATCH_ABSOLUTE = 1e-5

#: The estimators of the report: column label -> function (input, frame) -> parameters.
ESTIMATORS = {
    "motionfx": lambda f1, f2: estimate_affine(f1, f2).as_dict(),
    "ECC (frame as template)": lambda f1, f2: ecc_affine(f1, f2, template="frame"),
    "ECC (input as template)": lambda f1, f2: ecc_affine(f1, f2, template="input"),
    "ECC, textured pixels": lambda f1, f2: ecc_affine(f1, f2, template="frame", masked=True),
    "DIS flow, affine fit": dis_affine,
}


def case_frames(case: Case) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The input image of ``case`` and its frame rendered by the Green's filter and the
    exact warp (uint8, as the product renders it)."""
    from ..io import read_image
    from ..rendering.pipeline import render_frame

    image = read_image(DATA_DIR / case.sample)
    frame = FrameFlow(case.x, case.y, 0)
    return image, {m: render_frame(image, frame, m, 1, None) for m in ("green", "exact")}


def case_estimates(case: Case) -> dict[str, dict[str, dict[str, float]]]:
    """``{method: {estimator: parameters}}`` for ``case`` (methods green and exact)."""
    image, frames = case_frames(case)
    return {
        method: {
            name: {k: float(v) for k, v in fn(image, frame).items()}
            for name, fn in ESTIMATORS.items()
        }
        for method, frame in frames.items()
    }


def case_rows(case: Case) -> dict[str, list[dict]]:
    """Estimates for ``case`` from the Green's filter's frame and the exact warp's frame."""
    image, frames = case_frames(case)
    paper = paper_estimate(case.key)
    return {
        method: validation_table(
            estimate_affine(image, frame), given_parameters(FrameFlow(case.x, case.y, 0)), paper
        )
        for method, frame in frames.items()
    }


@dataclass(frozen=True)
class AffineCase:
    """A 2D affine flow (eq. 16, paper frame) beyond the paper's separable cases (issue 22):
    ``kind`` is ``"rotation"`` (``angle`` degrees counter-clockwise and ``scale`` about
    ``centre``, given in fractions of the frame) or ``"shear"`` (the matrix ``A`` about the
    frame's centre, which stays fixed)."""

    title: str
    kind: str
    angle: float = 0.0
    centre: tuple[float, float] = (0.5, 0.5)
    scale: float = 1.0
    A: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))


#: The sample of the 2D affine cases: a textured photo, every part of it moving.
AFFINE_SAMPLE = "samples/astronaut.png"
AFFINE_CASES = (
    AffineCase("rotation 0.5° about the centre", "rotation", 0.5),
    AffineCase("rotation 2° about the centre", "rotation", 2.0),
    AffineCase("rotation 5° about the centre", "rotation", 5.0),
    AffineCase("rotation 10° about the centre", "rotation", 10.0),
    AffineCase("rotation 20° about the centre", "rotation", 20.0),
    AffineCase("rotation 5° off centre, (0.25, 0.75)", "rotation", 5.0, (0.25, 0.75)),
    AffineCase("rotation 2° about (−0.3, 0.5), outside", "rotation", 2.0, (-0.3, 0.5)),
    AffineCase("spiral: 5° and 1.03× about the centre", "rotation", 5.0, scale=1.03),
    AffineCase("shear u2 = 0.06", "shear", A=((0.0, 0.06), (0.0, 0.0))),
    AffineCase("shear v1 = −0.05", "shear", A=((0.0, 0.0), (-0.05, 0.0))),
    AffineCase("general A", "shear", A=((0.02, 0.04), (-0.03, 0.01))),
)
#: The two estimators of the 2D cases (issue 22: ECC MOTION_AFFINE and a DIS-flow affine fit).
AFFINE_ESTIMATORS = ("ECC (frame as template)", "DIS flow, affine fit")


def affine_flow(case: AffineCase, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of eq. (16) of ``case`` for a frame of ``shape`` (paper frame, y up; the centre's
    fractions are of the width and of the height from the bottom row).

    Examples
    --------
    >>> from motionfx.analysis.validation import AFFINE_CASES, affine_flow
    >>> A, b = affine_flow(AFFINE_CASES[8], (256, 256))   # shear u2 = 0.06 about the centre
    >>> A.tolist(), b.tolist()
    ([[0.0, 0.06], [0.0, 0.0]], [-7.6499999999999995, 0.0])
    """
    from ..engine.affine import rotation_flow

    height, width = shape[:2]
    centre = (case.centre[0] * (width - 1), case.centre[1] * (height - 1))
    if case.kind == "rotation":
        return rotation_flow(case.angle, centre, case.scale)
    A = np.array(case.A, np.float64)
    return A, -A @ np.array(centre) + 0.0  # the centre stays where it is


def _angle_scale(p: dict[str, float]) -> tuple[float, float]:
    """The rotation (degrees, counter-clockwise) and scale of eq. (16)'s I + A: the rotation of
    its polar decomposition, sqrt(det) (exact for a rotation times a zoom)."""
    m = np.array([[1.0 + p["u1"], p["u2"]], [p["v1"], 1.0 + p["v2"]]])
    angle = float(np.degrees(np.arctan2(m[1, 0] - m[0, 1], m[0, 0] + m[1, 1])))
    return angle, float(np.sqrt(max(np.linalg.det(m), 0.0)))


def affine_estimates() -> list[tuple[AffineCase, dict[str, float], dict[str, dict[str, dict]]]]:
    """For each of :data:`AFFINE_CASES`: the case, its requested parameters and ``{method:
    {estimator: parameters}}``, the frames made by the 2D affine Green's filter and the exact
    affine warp (uint8) of :data:`AFFINE_SAMPLE`."""
    from ..engine.affine import affine_green_filter, exact_affine_warp
    from ..io import read_image

    image = read_image(DATA_DIR / AFFINE_SAMPLE)
    out = []
    for case in AFFINE_CASES:
        A, b = affine_flow(case, image.shape)
        given = {
            "u0": b[0], "u1": A[0, 0], "u2": A[0, 1], "v0": b[1], "v1": A[1, 0], "v2": A[1, 1]
        }  # fmt: skip
        frames = {
            "green": affine_green_filter(image, A, b),
            "exact": exact_affine_warp(image, A, b),
        }
        found = {
            method: {
                name: {k: float(v) for k, v in ESTIMATORS[name](image, frame).items()}
                for name in AFFINE_ESTIMATORS
            }
            for method, frame in frames.items()
        }
        out.append((case, {k: float(v) for k, v in given.items()}, found))
    return out


def affine_section() -> list[str]:
    """The lines of ``docs/validation.md``'s section on rotation and shear (issue 22)."""
    results = affine_estimates()
    names = AFFINE_ESTIMATORS
    columns = [f"{n}, {m}" for m in ("green", "exact") for n in names]
    table = [
        "| case | quantity | requested | " + " | ".join(columns) + " |",
        "|---" * (3 + len(columns)) + "|",
    ]
    errors: dict[tuple[str, str], list[float]] = {
        (n, m): [] for n in names for m in ("green", "exact")
    }
    coefficient: dict[tuple[str, str], list[float]] = {k: [] for k in errors}
    for case, given, found in results:
        if case.kind == "rotation":
            angle, scale = _angle_scale(given)
            cells_a, cells_s = [], []
            for m in ("green", "exact"):
                for n in names:
                    a, s = _angle_scale(found[m][n])
                    err = 100.0 * (a - angle) / angle
                    errors[(n, m)].append(err)
                    cells_a.append(f"{a:.4f} ({err:+.1f} %)")
                    cells_s.append(f"{s:.4f}")
            table.append(f"| {case.title} | angle (°) | {angle:g} | " + " | ".join(cells_a) + " |")
            if case.scale != 1.0:
                table.append(f"| | scale | {scale:g} | " + " | ".join(cells_s) + " |")
        else:
            keys = ("u1", "u2", "v1", "v2")
            shown = [k for k in keys if given[k] != 0.0]
            for k in shown:
                cells = [f"{found[m][n][k]:.4f}" for m in ("green", "exact") for n in names]
                table.append(f"| {case.title} | `{k}` | {given[k]:g} | " + " | ".join(cells) + " |")
            cells = []
            for m in ("green", "exact"):
                for n in names:
                    worst = max(abs(found[m][n][k] - given[k]) for k in keys)
                    coefficient[(n, m)].append(worst)
                    cells.append(f"{worst:.4f}")
            table.append("| | max \\|ΔA\\| | 0 | " + " | ".join(cells) + " |")

    def span(values: list[float]) -> str:
        return f"{min(values):+.1f} to {max(values):+.1f} %"

    summary = "; ".join(
        f"{n}: Green's frames {span(errors[(n, 'green')])}, exact warps "
        f"{span(errors[(n, 'exact')])}, worst coefficient of a shear's A "
        f"{max(coefficient[(n, 'green')]):.4f} (exact {max(coefficient[(n, 'exact')]):.4f})"
        for n in names
    )
    return [
        "## Rotation and shear (2D affine flows, issue 22)",
        "",
        f"Beyond the paper's separable cases: the 2D affine flows of eq. (16) applied to "
        f"`motionfx/data/{AFFINE_SAMPLE}` by `affine_green_filter` (three per-line shears and "
        "a separable scale, docs/operator.md section 6) and by `exact_affine_warp` (uint8 both), "
        "and estimated back by OpenCV's ECC (`MOTION_AFFINE`, frame as template) and the "
        "least-squares affine fit of DIS flow, the two estimators above that share no code with "
        "motionfx. The angle is that of the polar decomposition of the estimated I + A, the "
        "scale its √det; centres are fractions of the frame (x, y up). Angle error of the "
        f"rotations and spirals, by estimator: {summary}.",
        "",
        "The Green's frames' error is the 1D operator's own, not the factorisation's: the same "
        "passes with an exact sub-pixel shift of each line in place of the Green's operator "
        "give the exact warp's angle, and with the operator's transfer function "
        "H(ω) = 1/(1 + iuω − (uω)²/2) applied to each line they give the Green's frames' "
        "(docs/operator.md section 6, tests/test_affine_bias.py). DIS fails at 20° per frame "
        "on the exact warp too.",
        "",
        *table,
        "",
    ]


def validation_report() -> str:
    """``docs/validation.md``: the six cases, three estimators, Green's filter and exact warp,
    beside the paper."""
    names = list(ESTIMATORS)
    results = {}
    for case in CASES:
        results[case.key] = (case_estimates(case), given_parameters(FrameFlow(case.x, case.y, 0)))

    # What the numbers say, computed rather than asserted.
    moving = [(c, p) for c in CASES for p in ("u1", "v2") if results[c.key][1][p] != 0.0]
    over = {
        name: [
            100
            * (abs(results[c.key][0]["green"][name][p]) - abs(results[c.key][1][p]))
            / abs(results[c.key][1][p])
            for c, p in moving
        ]
        for name in names
    }
    control = {
        name: [
            100
            * (abs(results[c.key][0]["exact"][name][p]) - abs(results[c.key][1][p]))
            / abs(results[c.key][1][p])
            for c, p in moving
        ]
        for name in names
    }
    spread = {
        c.key: max(
            max(over[n][i] for n in names) - min(over[n][i] for n in names)
            for i, (cc, p) in enumerate(moving)
            if cc is c
        )
        for c in CASES
    }
    worst_case = max(spread, key=lambda key: spread[key])
    above = [n for n in names if all(v > 0 for v in over[n])]
    both = [n for n in names if n not in above]
    # how far an estimator's exact-warp control strays: the noise a Green's bias is read against
    noise = {n: max(abs(v) for v in control[n]) for n in names}
    tight = [n for n in names if noise[n] < 1.0]

    paper_close = max(
        100 * abs(abs(paper_estimate(c.key)[p]) - abs(g[p])) / abs(g[p])
        for c in CASES
        if c.key in ("zoom-out", "zoom-in", "extra")
        for g in [results[c.key][1]]
        for p in ("u1", "v2")
        if g[p] != 0.0
    )
    heart = results["heart"][0]
    u0s = [heart[m][n]["u0"] for m in heart for n in names]
    heart_u0 = f"{min(u0s):.2f} to {max(u0s):.2f}"
    heart_v0 = max(abs(heart[m][n]["v0"]) for m in heart for n in names)

    def span(values: list[float]) -> str:
        return f"{min(values):+.1f} to {max(values):+.1f} %"

    lines = [
        f"# Motion validation: the paper's Tables 1–6, redone with {len(names)} estimators",
        "",
        "Generated by `make validate` (`motionfx validate-all`). For each of the paper's six",
        "validation cases, the frame is synthesized (uint8, as rendered) from the bundled sample",
        "with the Green's filter and with the exact warp (eq. 8), and the 2D affine flow of",
        f"eq. (16) from the input to that frame is estimated {len(names)} ways:",
        "",
        "- **motionfx**: `motionfx.estimate_affine` (robust coarse-to-fine Gauss–Newton with a",
        "  Lorentzian norm, textured pixels only; see its docstring);",
        "- **ECC (frame as template)**: OpenCV's `cv2.findTransformECC`, `MOTION_AFFINE`, three",
        "  pyramid levels, no pre-blur, the frame as template: it finds the map from the frame's",
        "  pixels to the input's, inverted here (`motionfx.analysis.validation.ecc_affine`);",
        "- **ECC (input as template)**: the same with the roles swapped: the forward map itself;",
        "- **ECC, textured pixels**: ECC with the frame as template, counting only its pixels",
        "  whose 5×5 neighbourhood varies (standard deviation above 2/255; `textured_mask`);",
        "- **DIS flow, affine fit**: OpenCV's DIS optical flow (`PRESET_MEDIUM`, no motion",
        "  model) from the input to the frame, fitted by least squares with an affine flow on the",
        "  input's textured pixels 8 px or more inside (`dis_affine`).",
        "",
        "ECC and DIS share no code with motionfx (only the conversion of their pixel maps to the",
        "paper's frame: x = column, y = H − 1 − row, so the vertical terms change sign). The",
        "paper's own estimates (Michael Black's affine regression) are copied from its Tables",
        "1–6 and converted to eq. (16) with eq. (24). Parameters are in the paper's frame (origin",
        "bottom-left, y up); u0 and v0 are the flow at the origin. For the two figures on a black",
        "background a model-free measure is added: how far the silhouette's left and right",
        "edges move on the rows around its widest row",
        "(`motionfx.analysis.validation.edge_shifts`).",
        "",
        "The frames are the same bytes on every x86-64 CPU: the exact warp and the filter are",
        "compiled float loops, and tests/test_reproducible.py compiles them for the baseline",
        "x86-64 and compares (`make test-cpu`). The estimators are OpenCV's and",
        "motionfx's own on OpenCV primitives, whose vectorised and scalar code paths round",
        "differently: with `cv2.setUseOptimized(False)` the estimates below move by at most",
        f"{_DISPATCH_RELATIVE:g} of their value plus {_DISPATCH_ABSOLUTE:g} (the 5th–6th "
        "significant digit; tests/test_reproducible.py checks this bound), so another CPU",
        "may print other last digits.",
        "",
        "## What the numbers say",
        "",
        "- **Controls.** On the exact warp's frames the error of |u1| and |v2| is the "
        "estimators' own noise: "
        + "; ".join(f"{n} {span(control[n])}" for n in names)
        + ". A bias on the Green's frames means something only beside its estimator's control.",
        "- **Green's frames.** "
        + "; ".join(f"{n} {span(over[n])}" for n in names)
        + ". "
        + (
            f"Every estimate exceeds the input for {', '.join(above)}"
            if above
            else "No estimator puts every estimate above the input"
        )
        + (f"; {', '.join(both)} fall on both sides" if both else "")
        + ". That the Green's filter moves texture further than the flow is therefore an "
        "estimator's finding, not the filter's: what the filter does is its transfer function "
        "H(ω) = 1/(1 + iuω − (uω)²/2) (docs/operator.md, tested on sinusoids in "
        "tests/test_transfer.py), a delay −arg H/ω above u and a contrast loss that grow with "
        "uω, which each estimator weighs differently with the texture it sees."
        + (
            f" The estimators whose controls stay within 1 % ({', '.join(tight)}) find the "
            "Green's frames' |u1| and |v2| " + span([v for n in tight for v in over[n]]) + " off."
            if tight
            else ""
        ),
        "- The estimators agree with each other within (spread of the u1/v2 errors, in "
        "points) " + ", ".join(f"{c.key} {spread[c.key]:.1f}" for c in CASES) + ". "
        f"The largest spread is {worst_case}'s: its Green's frame is not an affine warp of the "
        "input (the filter spreads the silhouette's edges over the black background and rings "
        "there), so each estimator's answer depends on which pixels it weighs and which image "
        "it resamples; for an affine warp both ECC directions coincide (exact columns).",
        "- **Table 3 (funny eye): unexplained.** Every estimator here finds the Green's frame's "
        "|u1| and |v2| "
        + span(
            [over[n][i] for n in names for i, (c, p) in enumerate(moving) if c.key == "funny-eye"]
        )
        + " off the input, the paper −24 % and −19 %. The input is the paper's printed one and "
        "the exact warp's frame is recovered (controls above); the paper's Tables 1, 2 and 6 "
        f"lie within {paper_close:.1f} % of their inputs. Why Table 3 does not is not explained "
        "here.",
        "- **Table 4 (pulsating heart): not reproduced.** The paper calls its own estimate "
        "inconsistent (u0 = 16.97 and v0 = 14.34 for an input of u0 = 2, v0 = 0). No estimator "
        f"here comes near it: u0 {heart_u0}, |v0| at most {heart_v0:.2f} px (both frames, "
        "every estimator).",
        "",
    ]
    summary = [
        "| case | param | input | "
        + " | ".join(f"{n}, green" for n in names)
        + " | "
        + " | ".join(f"{n}, exact" for n in names)
        + " | paper |",
        "|---" * (3 + 2 * len(names) + 1) + "|",
    ]
    body: list[str] = []
    for case in CASES:
        estimates, given = results[case.key]
        paper = paper_estimate(case.key)
        table = PAPER_TABLES[case.key]
        for p in ("u1", "v2"):
            if given[p] == 0.0 and p == "v2":
                continue
            summary.append(
                f"| {case.title} | `{p}` | {_fmt(given[p], 4)} | "
                + " | ".join(_signed(estimates["green"][n][p], given[p]) for n in names)
                + " | "
                + " | ".join(_signed(estimates["exact"][n][p], given[p]) for n in names)
                + f" | {_signed(paper[p], given[p])} |"
            )
        body += [
            f"## {case.title}",
            "",
            f"Sample `motionfx/data/{case.sample}`; "
            f"the paper's centre (cx, cy) = {table['centre']}; the "
            f"paper's printed input {table['input']}.",
            "",
            "| parameter | input | "
            + " | ".join(f"{n}, green" for n in names)
            + " | "
            + " | ".join(f"{n}, exact" for n in names)
            + " | paper |",
            "|---" * (2 + 2 * len(names) + 1) + "|",
        ]
        for p in ("u0", "u1", "u2", "v0", "v1", "v2"):
            body.append(
                f"| {p} | {_fmt(given[p])} | "
                + " | ".join(_fmt(estimates["green"][n][p]) for n in names)
                + " | "
                + " | ".join(_fmt(estimates["exact"][n][p]) for n in names)
                + f" | {_fmt(paper[p])} |"
            )
        body.append("")
        if case.y is None and case.x is not None and case.key in ("ball", "heart"):
            flow_x = case.x
            image, frames = case_frames(case)
            body += [
                "Silhouette edges (10 % of the maximum, 17 rows about the widest row), "
                "shift in pixels, + = rightwards:",
                "",
                "| frame | left edge | right edge |",
                "|---|---|---|",
            ]
            shifts = {m: edge_shifts(image, f) for m, f in frames.items()}
            s = shifts["green"]
            body.append(
                f"| U at the edge (input flow) | {flow_x(s['x_left']):.2f} at x = "
                f"{s['x_left']:.1f} | {flow_x(s['x_right']):.2f} "
                f"at x = {s['x_right']:.1f} |"
            )
            for m in ("green", "exact"):
                s = shifts[m]
                body.append(
                    f"| {m} | {s['left_min']:.2f} to {s['left_max']:.2f} | "
                    f"{s['right_min']:.2f} to {s['right_max']:.2f} |"
                )
            s = shifts["exact"]
            off = max(
                abs(s["left_min"] - flow_x(s["x_left"])),
                abs(s["left_max"] - flow_x(s["x_left"])),
                abs(s["right_min"] - flow_x(s["x_right"])),
                abs(s["right_max"] - flow_x(s["x_right"])),
            )
            body += [
                "",
                f"The exact warp's edges move by U at the edge to within {off:.2f} px "
                "(the edges are not vertical on every row). The Green's frame's edges do "
                "not measure a displacement cleanly: the filter spreads the edge (and rings "
                "below black, clipped in uint8), so a fixed level's crossing follows the "
                "blur's tail rather than the bulk of the edge.",
                "",
            ]
    return "\n".join(
        lines
        + ["## Summary: error of |u1|, |v2| (+ = larger than the input)", ""]
        + summary
        + [""]
        + body
        + affine_section()
    )


def write_report(path: Path) -> Path:
    """Write :func:`validation_report` to ``path`` atomically (temporary file, then rename).

    The destination is checked before the cases are computed, so an unwritable path fails at
    once.

    Raises
    ------
    OutputError
        If ``path`` is a directory or cannot be written.
    """
    from ..io import check_file_output, write_file

    check_file_output(path)
    return write_file(path, (validation_report() + "\n").encode("utf-8"))
